"""The training envs: one env with its ``env_wrapper`` stack (:func:`make_env`), its check in the
learner's process (:func:`check_env`), and their vectorisation (:func:`make_vec_env`: ``dummy``,
``subproc`` or ``batched``), which :func:`close_vec_env` ends.

Stopping subprocess envs. A signal (Ctrl-C, SIGTERM) raises in the learner wherever it is, possibly
halfway through an exchange with ``SubprocVecEnv``'s workers: one env's reply read and the next
one's not, or a command half sent. SB3's ``close`` then follows the pipe protocol and waits for a
reply it has already read, forever. A run that stops on an exception therefore does not speak to
its workers again: :meth:`~baselines.training.sb3_vec.WorkerVecEnv.stop` ends them by signal (their
envs hold nothing that a checkpoint needs) and closes the pipes.
"""

from __future__ import annotations

import importlib

import gymnasium as gym

import vision_avoid_env  # noqa: F401  (registers the env ids in every process)

from ..agents.learned.wrappers import WRAPPERS
from ..errors import ConfigError
from .checkpoints import Resumable
from .hyperparams import Hyperparams

#: Vectorisation of the training envs.
VEC_ENVS = ("dummy", "subproc", "batched")


def make_env(env_id: str, env_wrapper=(), **env_kwargs) -> gym.Env:
    """One env ``env_id`` with the ``env_wrapper`` pairs ``(class path, kwargs)`` applied, innermost first.

    Module level (picklable by reference) so that subprocess workers rebuild it themselves.
    """
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(gym.make(env_id, **env_kwargs))
    for name, kwargs in env_wrapper:
        env = _wrapper_class(name)(env, **kwargs)
    return env


def _wrapper_class(name: str):
    if name in WRAPPERS:
        return WRAPPERS[name]
    module, _, cls = name.rpartition(".")
    try:
        return getattr(importlib.import_module(module), cls)
    except (ImportError, AttributeError, ValueError):
        raise ConfigError(f"env_wrapper '{name}' cannot be imported") from None


def check_env(env_id: str, hp: Hyperparams, seed: int) -> None:
    """Build and reset one training env in this process, so that an unknown env id, a bad
    ``env_kwargs`` or ``env_wrapper`` fails here in one line, not in every subprocess worker."""
    try:
        env = make_env(env_id, hp.env_wrapper, **hp.env_kwargs)
    except gym.error.Error as exc:
        raise ConfigError(f"env '{env_id}': {exc}") from None
    except TypeError as exc:
        raise ConfigError(
            f"env '{env_id}': bad env_kwargs or env_wrapper arguments: {exc}"
        ) from None
    try:
        env.reset(seed=seed)
    finally:
        env.close()


def make_vec_env(env_id: str, hp: Hyperparams, n_envs: int, seed: int, vec_env: str = "dummy"):
    """The vectorised envs (``dummy``, ``subproc`` or ``batched``), seeded ``seed + i``."""
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from .sb3_vec import WorkerVecEnv, make_batched_vec_env

    if vec_env == "batched":
        if hp.env_wrapper:
            raise ConfigError(
                "--vec-env batched does not support env_wrapper entries; use dummy or subproc"
            )

        return make_batched_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=hp.env_kwargs)
    kwargs = {"env_id": env_id, "env_wrapper": hp.env_wrapper, **hp.env_kwargs}
    return sb3_make_vec_env(
        make_env,
        n_envs=n_envs,
        seed=seed,
        env_kwargs=kwargs,
        vec_env_cls=WorkerVecEnv if vec_env == "subproc" else DummyVecEnv,
        wrapper_class=Resumable,
    )


def close_vec_env(env, interrupted: bool) -> None:
    """Close the vectorised ``env`` (with its ``VecNormalize`` or ``VecMonitor``); after an
    ``interrupted`` run, stop subprocess workers without a word over their pipes (module doc)."""
    from .sb3_vec import WorkerVecEnv

    if interrupted and isinstance(env.unwrapped, WorkerVecEnv):
        env.unwrapped.stop()
    else:
        env.close()
