"""The env a trained model expects, for plain Stable-Baselines3 users: :func:`make_env_for`.

A model of this project does not act on ``gym.make("VisionAvoid-v1")`` as it is: it was trained
behind the wrappers of its run's ``env_wrapper`` (e.g. ``FrameStack``) and, when its run normalised
observations, behind ``VecNormalize``. :func:`make_env_for` rebuilds both from the model's
``run.json`` with the training code's own env builder, and loads the saved statistics frozen
(``training=False``, ``norm_reward=False``), so that ``PPO.load(...)`` plus ``model.predict`` on
this env behave as in training's evaluation::

    from stable_baselines3 import PPO
    from baselines import make_env_for
    from baselines.agents.learned.loading import MODELS_DIR

    env = make_env_for(MODELS_DIR / "ppo")
    model = PPO.load(MODELS_DIR / "ppo" / "model.zip", device="cpu")
    env.seed(11_000_000)
    obs = env.reset()
    action, _ = model.predict(obs, deterministic=True)

The benchmark's harness drives models another way (:class:`baselines.agents.learned.loading.LearnedAgent`,
through :func:`baselines.load_agent`). Model files are pickles: load only files you trust.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..agents.learned.loading import MODELS_DIR, SHIPPED_MODELS, model_files
from ..errors import FileError


def make_env_for(model: str | Path, n_envs: int = 1, seed: int | None = None, **env_kwargs):
    """A ``VecEnv`` of ``n_envs`` envs as the model at ``model`` was trained on.

    ``model`` is a shipped model's name (``"ppo"``), a training output folder or a model ``.zip``
    in one (:func:`~baselines.agents.learned.loading.model_files`). The envs are ``run.json``'s env id
    (or the id that superseded it, :data:`vision_avoid_env.SUPERSEDED`) with its ``env_kwargs``
    (``env_kwargs`` given here override them), wrapped as in training (``Monitor``, then the
    ``env_wrapper`` entries, innermost first); ``seed`` seeds env ``i`` with ``seed + i`` at the
    first reset. With a normalising run, a frozen ``VecNormalize`` with the saved statistics is on
    top. A missing or malformed file is a one-line :class:`~baselines.errors.FileError`.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    from vision_avoid_env import current_env_id

    from .envs import make_vec_env
    from .hyperparams import resolve_hyperparams

    if isinstance(model, str) and model in SHIPPED_MODELS:
        model = MODELS_DIR / model
    model_file, run_file, stats_file = model_files(model)
    try:
        run = json.loads(run_file.read_text())
        raw, env_id = run["hyperparams"], current_env_id(run["env_id"])
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise FileError(f"'{run_file}' is not a training record ({exc})") from None
    hp = resolve_hyperparams(raw, source=str(run_file))
    hp.env_kwargs = {**hp.env_kwargs, **env_kwargs}
    env = make_vec_env(env_id, hp, n_envs, seed, "dummy")
    if hp.normalize is None:
        return env
    if not stats_file.is_file():
        env.close()
        raise FileError(f"normalisation statistics '{stats_file}' of '{model_file}' are missing")
    env = VecNormalize.load(str(stats_file), env)
    env.training = False
    env.norm_reward = False
    return env
