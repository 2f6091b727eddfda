"""The project's Stable-Baselines3 ``VecEnv`` classes: :class:`BatchedVecEnv` over the batched
:class:`VisionAvoidVectorEnv`, and :class:`WorkerVecEnv`, SB3's ``SubprocVecEnv`` that can also end
its workers without their cooperation (why: :mod:`baselines.training.envs`).

SB3's own vectorisation (``DummyVecEnv``) steps ``n`` single envs one after the other in Python;
:class:`BatchedVecEnv` hands SB3 the natively batched
:class:`~vision_avoid_env.vector_env.VisionAvoidVectorEnv` instead, so PPO with 64 envs runs in one
process with one array step per rollout step. It follows ``DummyVecEnv``'s conventions exactly, so
the two are interchangeable (``tests/test_sb3_vec.py`` checks that they give the same
observations, rewards, dones and episodes for the same seeds):

* ``step_wait`` resets finished envs itself (the vector env runs in ``SAME_STEP`` autoreset mode)
  and returns the first observation of the new episode;
* the finished episode's last observation is in ``infos[i]["terminal_observation"]``, its last
  step's info (``is_success`` and the other scalar keys) in ``infos[i]``, and
  ``infos[i]["TimeLimit.truncated"]`` says whether it was cut by a time limit rather than ended;
* ``seed(s)`` and ``set_options`` apply at the next ``reset()``, sub-env ``i`` getting ``s + i``.

Per-env infos carry the vector env's scalar keys (``is_success``, ``collision``, ``cost``,
``clearance``, ``cross_track_error``, ``progress``, ``time``); ``reset_infos`` also ``path``,
``scenario``, ``oversize``. Like the vector env it does not carry ``privileged`` ground truth.
``get_attr`` reads the attribute from the template single env (every sub-env shares its config
and spaces).
"""

from __future__ import annotations

import pickle
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import SubprocVecEnv, VecEnv, VecMonitor

import vision_avoid_env  # noqa: F401  (registers the ids)
from vision_avoid_env.vector_env import RESET_INFO_KEYS, STEP_INFO_KEYS, VisionAvoidVectorEnv

#: The scalar info keys copied into each sub-env's SB3 info dict.
INFO_KEYS = (*STEP_INFO_KEYS, "time")
#: Seconds a :class:`WorkerVecEnv` worker gets to exit on SIGTERM before SIGKILL.
STOP_GRACE_S = 5.0


class BatchedVecEnv(VecEnv):
    """An SB3 ``VecEnv`` stepping ``num_envs`` VisionAvoid envs as one batch (see module doc).

    Parameters
    ----------
    env_id : str
        A registered VisionAvoid id (its vector entry point must be
        :class:`~vision_avoid_env.vector_env.VisionAvoidVectorEnv`).
    num_envs : int
        Number of sub-envs.
    **env_kwargs
        Config overrides, as for ``gym.make(env_id, **env_kwargs)``.
    """

    def __init__(self, env_id: str = "VisionAvoid-v1", num_envs: int = 1, **env_kwargs):
        venv = gym.make_vec(
            env_id, num_envs=num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs
        )
        if not isinstance(venv, VisionAvoidVectorEnv):
            raise ValueError(f"{env_id} is not batched by VisionAvoidVectorEnv")
        self.venv = venv
        self._actions: np.ndarray | None = None
        super().__init__(num_envs, venv.single_observation_space, venv.single_action_space)

    # ------------------------------------------------------------------ stepping
    def reset(self):
        """Reset every sub-env with the pending seeds and options (then forget them)."""
        options = self._options[0]
        if any(o != options for o in self._options):
            raise ValueError("BatchedVecEnv resets every sub-env with the same options")
        seeds = None if all(s is None for s in self._seeds) else self._seeds
        obs, infos = self.venv.reset(seed=seeds, options=options or None)
        self.reset_infos = _split_infos(infos, self.num_envs, (*INFO_KEYS, *RESET_INFO_KEYS))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        step_infos = _split_infos(infos, self.num_envs, INFO_KEYS)
        if dones.any():  # the step's info is the final step's; the main one the reset's
            final = _split_infos(infos["final_info"], self.num_envs, INFO_KEYS)
            reset = _split_infos(infos, self.num_envs, (*INFO_KEYS, *RESET_INFO_KEYS))
            for i in np.flatnonzero(dones):
                step_infos[i] = final[i]
                step_infos[i]["terminal_observation"] = infos["final_obs"][i]
                self.reset_infos[i] = reset[i]
        time_limit = (truncated & ~terminated).tolist()
        for info, cut in zip(step_infos, time_limit):
            info["TimeLimit.truncated"] = cut
        # float32 rewards, as DummyVecEnv returns them
        return obs, rewards.astype(np.float32), dones, step_infos

    def close(self) -> None:
        self.venv.close()

    def snapshot(self) -> bytes:
        """Every sub-env mid-episode, pickled: what a training checkpoint keeps so that a resumed
        run continues bit for bit (:mod:`baselines.training.checkpoints`)."""
        return pickle.dumps(self.venv)

    def restore(self, snapshot: bytes) -> None:
        """Continue from a :meth:`snapshot` (trusted bytes only: it is a pickle)."""
        self.venv = pickle.loads(snapshot)

    # ------------------------------------------------------------------ attributes
    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """The sub-envs' attribute (the same for all), once per requested sub-env."""
        value = self.venv.single_env_attribute(attr_name)
        return [value] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise NotImplementedError("BatchedVecEnv sub-envs share one config: set it at creation")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        raise NotImplementedError("BatchedVecEnv has no per-env objects to call methods on")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def _split_infos(infos: Mapping, n: int, keys: Sequence[str]) -> list[dict]:
    """Per-env dicts from Gymnasium's dict-of-arrays ``infos`` (entries where ``_key`` is set)."""
    out = [{} for _ in range(n)]
    for key in keys:
        if key not in infos or key.startswith("_") or isinstance(infos[key], Mapping):
            continue
        values, mask = infos[key], infos[f"_{key}"]
        values = values.tolist() if values.dtype != object else list(values)
        for info, value, present in zip(out, values, mask.tolist()):
            if present:
                info[key] = value
    return out


def make_batched_vec_env(
    env_id: str, n_envs: int, seed: int | None = None, env_kwargs: Mapping | None = None
) -> VecEnv:
    """A monitored :class:`BatchedVecEnv` (``VecMonitor`` adds the ``episode`` infos SB3 logs),
    seeded ``seed + i`` at its first reset: what ``envs.make_vec_env`` returns for
    ``--vec-env batched``."""
    env = VecMonitor(BatchedVecEnv(env_id, n_envs, **dict(env_kwargs or {})))
    if seed is not None:
        env.seed(seed)
    return env


class WorkerVecEnv(SubprocVecEnv):
    """SB3's ``SubprocVecEnv`` (one worker process per env) that can also end its workers without
    their cooperation: :meth:`stop`, for a run interrupted while its pipes may be mid-message."""

    def stop(self) -> None:
        """End the workers by SIGTERM (SIGKILL after :data:`STOP_GRACE_S`) and close the pipes,
        without reading or writing them."""
        if self.closed:
            return
        for process in self.processes:
            process.terminate()
        for process in self.processes:
            process.join(STOP_GRACE_S)
            if process.is_alive():
                process.kill()
                process.join()
        for remote in self.remotes:
            remote.close()
        self.closed = True
