"""The Stable-Baselines3 callbacks of a training run (:func:`baselines.training.training.train`):
evaluation on the held-out validation episodes (:class:`HeldOutEval`, with the normalisation
statistics saved next to each new best model by :class:`SaveVecNormalize`), summarised in
``run.json`` by :func:`validation_summary`, and the checkpoints (:class:`Checkpoint`, whose files
:mod:`baselines.training.checkpoints` writes and reads).

This module imports SB3 (the ``rl`` extra); the training module imports it when a run starts.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from .checkpoints import save_checkpoint


class HeldOutEval(EvalCallback):
    """``EvalCallback`` every ``every`` timesteps (absolute, so a resumed run keeps the grid) on
    the same validation episodes each time (the eval env is reseeded with ``eval_seed``)."""

    def __init__(self, eval_env, every: int, eval_seed: int, **kwargs):
        super().__init__(eval_env, eval_freq=1, **kwargs)
        self.every, self.eval_seed = every, eval_seed

    def _init_callback(self) -> None:
        super()._init_callback()
        self._next = (self.model.num_timesteps // self.every + 1) * self.every

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next = (self.num_timesteps // self.every + 1) * self.every
        self.eval_env.seed(self.eval_seed)
        return super()._on_step()

    #: The evaluation log and the best mean return so far (EvalCallback's attributes).
    STATE = ("evaluations_timesteps", "evaluations_results", "evaluations_length",
             "evaluations_successes", "best_mean_reward", "last_mean_reward")  # fmt: skip

    def state(self) -> dict:
        """What a checkpoint keeps of the evaluations so far."""
        return {name: copy.deepcopy(getattr(self, name)) for name in self.STATE}

    def load_state(self, state: dict) -> None:
        """Continue from a checkpoint's :meth:`state`."""
        for name in self.STATE:
            setattr(self, name, state[name])

    def restore(self, log_file: Path, up_to: int) -> None:
        """Continue the log of an interrupted run: its evaluations up to the checkpoint at
        ``up_to`` timesteps (later ones are redone) and their best mean return."""
        with np.load(log_file) as log:
            keep = log["timesteps"] <= up_to
            self.evaluations_timesteps = log["timesteps"][keep].tolist()
            self.evaluations_results = log["results"][keep].tolist()
            self.evaluations_length = log["ep_lengths"][keep].tolist()
            if "successes" in log:
                self.evaluations_successes = log["successes"][keep].tolist()
        if self.evaluations_results:
            self.best_mean_reward = float(np.max(np.mean(self.evaluations_results, axis=1)))


class SaveVecNormalize(BaseCallback):
    """Save the training env's normalisation statistics next to a new best model."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            vec_normalize.save(str(self.path))
        return True


class Checkpoint(BaseCallback):
    """At the first rollout start at least ``every`` timesteps after the last checkpoint: model,
    replay buffer, normalisation statistics, the training state with the ``evaluation``
    callback's (when given), then ``latest.json``."""

    def __init__(self, folder: Path, every: int, keep: int, evaluation=None):
        super().__init__()
        self.folder, self.every, self.keep = folder, every, keep
        self.evaluation = evaluation

    def _init_callback(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        self._next = (self.model.num_timesteps // self.every + 1) * self.every

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps >= self._next:
            self._next = (self.model.num_timesteps // self.every + 1) * self.every
            callbacks = {} if self.evaluation is None else {"evaluation": self.evaluation.state()}
            save_checkpoint(self.model, self.folder, self.keep, callbacks)

    def _on_step(self) -> bool:
        return True


def validation_summary(evaluation) -> dict:
    """Where the best validation return was reached, its success rate, and the validation curve
    (every evaluation's timesteps, mean return and success rate)."""
    means = np.mean(evaluation.evaluations_results, axis=1)
    best = int(np.argmax(means))
    summary = {
        "episodes": len(evaluation.evaluations_results[best]),
        "best_timesteps": int(evaluation.evaluations_timesteps[best]),
        "best_mean_return": float(means[best]),
    }
    successes = len(evaluation.evaluations_successes) == len(means)
    if successes:
        summary["best_success_rate"] = float(np.mean(evaluation.evaluations_successes[best]))
    summary["curve"] = [
        {"timesteps": int(t), "mean_return": float(m)}
        | (
            {"success_rate": float(np.mean(evaluation.evaluations_successes[i]))}
            if successes
            else {}
        )
        for i, (t, m) in enumerate(zip(evaluation.evaluations_timesteps, means))
    ]
    return summary
