"""Checkpoints of a training run: SB3's file names, ``checkpoints/latest.json`` (the complete ones,
written last), pruning to the newest ``keep``, and the checkpoint a resumed run continues from
(:func:`resume_point`: the newest complete one left, never a half-written one).

A checkpoint is complete enough for a resumed run to continue bit for bit as if it had never
stopped: besides SB3's model file (parameters and optimiser state), replay buffer and
``VecNormalize`` statistics, ``rl_model_state_<steps>_steps.pkl`` holds what SB3 does not save
(:func:`training_state`): every sub-env with its wrappers mid-episode (through the outermost
:class:`Resumable` wrapper, or the batched env's own snapshot), the vector wrappers' running values
(``VecNormalize``'s discounted returns, ``VecMonitor``'s episode sums), the learner's last
observation, episode-start flags and LSTM states, its counters and episode-info buffers, the
random generators (torch, numpy, Python, the action space's) and the callbacks' state. It is taken
at the start of a rollout (SB3's ``on_rollout_start``), when no rollout is half collected.

Not restored, hence not bit for bit: gSDE (``use_sde``) resamples its noise before the rollout
starts, and SB3 resets the action noise at every ``learn`` (a no-op for the ``normal`` noise the
shipped configs use, not for Ornstein-Uhlenbeck).
"""

from __future__ import annotations

import copy
import json
import pickle
import random
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from ..errors import FileError
from ..harness.io import atomic_write_bytes, write_json

#: What loading a damaged pickle, zip or torch file raises (a truncated checkpoint, say).
LOAD_ERRORS = (OSError, EOFError, pickle.UnpicklingError, ValueError, KeyError, RuntimeError,
               AttributeError, ImportError, TypeError)  # fmt: skip


def checkpoint_files(folder: Path, steps: int) -> dict[str, Path]:
    """The files of the checkpoint at ``steps`` timesteps (SB3's ``CheckpointCallback`` names)."""
    return {
        "model": folder / f"rl_model_{steps}_steps.zip",
        "replay_buffer": folder / f"rl_model_replay_buffer_{steps}_steps.pkl",
        "vecnormalize": folder / f"rl_model_vecnormalize_{steps}_steps.pkl",
        "state": folder / f"rl_model_state_{steps}_steps.pkl",
    }


def save_checkpoint(model, folder: Path, keep: int, callbacks: dict | None = None) -> int:
    """Save a checkpoint of ``model`` (with its :func:`training_state` and the ``callbacks``' state);
    mark it complete in ``latest.json``; prune older ones."""
    steps = int(model.num_timesteps)
    files = checkpoint_files(folder, steps)
    model.save(files["model"])
    if getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(files["replay_buffer"])
    if model.get_vec_normalize_env() is not None:
        model.get_vec_normalize_env().save(str(files["vecnormalize"]))
    atomic_write_bytes(files["state"], pickle.dumps(training_state(model, callbacks or {})))
    done = read_json_object(folder / "latest.json").get("complete", []) + [steps]
    write_json(folder / "latest.json", {"timesteps": steps, "complete": done[-keep:]})
    for old in done[:-keep]:
        for path in checkpoint_files(folder, old).values():
            path.unlink(missing_ok=True)
    return steps


def latest_checkpoint(folder: Path) -> int | None:
    """Timesteps of the newest complete checkpoint in ``folder`` whose model file still exists
    (``latest.json`` lists the complete ones), or None."""
    listed = read_json_object(folder / "latest.json")
    complete = listed.get("complete", [])
    newest = sorted((c for c in complete if isinstance(c, int)), reverse=True)
    for steps in [listed.get("timesteps"), *newest]:
        if isinstance(steps, int) and checkpoint_files(folder, steps)["model"].is_file():
            return steps
    return None


def resume_point(folder: Path) -> int | None:
    """The checkpoint a resumed run continues from: the newest complete one left (a line on stderr
    when it is not the one ``latest.json`` names); None when there is no checkpoint yet; a one-line
    :class:`~baselines.errors.FileError` when checkpoints were made but none is left."""
    listed = read_json_object(folder / "latest.json")
    if not listed:
        return None
    steps = latest_checkpoint(folder)
    if steps is None:
        raise FileError(
            f"the checkpoints '{folder / 'latest.json'}' lists are all missing; nothing to resume "
            "from (start afresh in another --out)"
        )
    if steps != listed.get("timesteps"):
        print(
            f"checkpoint {listed.get('timesteps')} named by latest.json is missing: resuming from "
            f"checkpoint {steps}",
            file=sys.stderr,
        )
    return steps


def read_json_object(path: Path) -> dict:
    """The JSON object in a run folder's ``path`` (``run.json``, ``latest.json``); {} when absent, a
    one-line :class:`~baselines.errors.FileError` when it is not an object."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as exc:
        raise FileError(f"cannot read '{path}': {exc}") from None
    if not isinstance(data, dict):
        raise FileError(f"'{path}' is damaged: it holds a {type(data).__name__}, not an object")
    return data


def load_checkpoint_file(path: Path, load, *args, **kwargs):
    """``load(path, ...)``; a missing or damaged checkpoint file is a one-line
    :class:`~baselines.errors.FileError`."""
    try:
        return load(str(path), *args, **kwargs)
    except LOAD_ERRORS as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        raise FileError(
            f"cannot load checkpoint file '{path}' ({type(exc).__name__}: {message[:200]}); delete "
            "that checkpoint to resume from an older one"
        ) from None


# ---------------------------------------------------------------------------------- training state
#: The learner's attributes of a run in progress that SB3's model file leaves out or that loading
#: resets (SB3 has no public API for them): last observation, episode starts, LSTM states,
#: counters, the episode-info buffers.
LEARNER_STATE = ("_last_obs", "_last_original_obs", "_last_episode_starts", "_last_lstm_states",
                 "num_timesteps", "_episode_num", "_n_updates", "_current_progress_remaining",
                 "ep_info_buffer", "ep_success_buffer")  # fmt: skip
#: The running values of SB3's vector wrappers that their own ``save`` leaves out.
VEC_WRAPPER_STATE = {
    "VecNormalize": ("returns", "old_obs", "old_reward"),
    "VecMonitor": ("episode_returns", "episode_lengths", "episode_count"),
}


class Resumable(gym.Wrapper):
    """The outermost wrapper of a training env: :meth:`snapshot` and :meth:`restore` of the whole
    wrapped stack (the env mid-episode, SB3's ``Monitor``, ``FrameStack``'s history, time limits),
    reachable through ``VecEnv.env_method`` in the same process and in subprocess workers."""

    def snapshot(self) -> bytes:
        """The wrapped env and its wrappers, pickled."""
        return pickle.dumps(self.env)

    def restore(self, snapshot: bytes) -> None:
        """Continue from a :meth:`snapshot` (trusted bytes only: it is a pickle)."""
        self.env = pickle.loads(snapshot)


def training_state(model, callbacks: dict) -> dict:
    """What a resumed run needs beyond SB3's files to continue bit for bit (see the module doc)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    venv, layers = model.get_env(), []
    while isinstance(venv, VecEnvWrapper):  # outermost first
        names = VEC_WRAPPER_STATE.get(type(venv).__name__, ())
        layers.append({name: copy.deepcopy(getattr(venv, name)) for name in names})
        venv = venv.venv
    snapshot = getattr(venv, "snapshot", None)  # the batched env snapshots itself
    return {
        "learner": {
            n: copy.deepcopy(getattr(model, n)) for n in LEARNER_STATE if hasattr(model, n)
        },
        "vec_wrappers": layers,
        "envs": snapshot() if snapshot is not None else venv.env_method("snapshot"),
        "random": {
            "torch": _torch().get_rng_state(),
            "numpy": np.random.get_state(),  # noqa: NPY002 - SB3's buffers draw from it
            "python": random.getstate(),
            "action_space": copy.deepcopy(model.action_space.np_random.bit_generator.state),
        },
        "callbacks": callbacks,
    }


def restore_training_state(model, state: dict) -> dict:
    """Put a :func:`training_state` back into a freshly loaded ``model`` and its envs (after
    ``load``, which reseeds the generators); return the callbacks' state."""
    for name, value in state["learner"].items():
        setattr(model, name, value)
    venv = model.get_env()
    for layer in state["vec_wrappers"]:
        for name, value in layer.items():
            setattr(venv, name, value)
        venv = venv.venv
    if hasattr(venv, "restore"):
        venv.restore(state["envs"])
    else:
        for i, snapshot in enumerate(state["envs"]):
            venv.env_method("restore", snapshot, indices=i)
    rng = state["random"]
    _torch().set_rng_state(rng["torch"])
    np.random.set_state(rng["numpy"])  # noqa: NPY002 - SB3's buffers draw from it
    random.setstate(rng["python"])
    model.action_space.np_random.bit_generator.state = rng["action_space"]
    return state["callbacks"]


def read_training_state(path: Path) -> dict:
    """The :func:`training_state` saved at ``path`` (a pickle: trusted files only)."""
    state = pickle.loads(Path(path).read_bytes())
    if not isinstance(state, dict) or not {"learner", "envs", "random"} <= state.keys():
        raise ValueError("not a training state")
    return state


def _torch():
    import torch

    return torch
