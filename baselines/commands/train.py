"""``vision-avoid train``: train a learned baseline (SB3) with a hyperparameter file of ``configs/train``.

Examples::

    vision-avoid train --algo ppo --out runs/ppo
    vision-avoid train --algo ppo --config configs/train/ppo-hybrid.yaml --out runs/ppo-hybrid
    vision-avoid train --algo sac --timesteps 100000 --seed 1 --out runs/sac
    vision-avoid train --algo sac --timesteps 100000 --seed 1 --out runs/sac --resume

The hybrid agent (PPO on the paper's fast-estimator estimates) is a hyperparameter file,
``configs/train/ppo-hybrid.yaml``, not a flag, so rl-zoo3 runs it too. Ctrl-C (SIGINT) or SIGTERM
stop a run cleanly (exit code 130 or 143, the session recorded in ``run.json``); ``--resume``
continues the run in ``--out`` from its newest checkpoint: repeat the run's other flags unchanged.
One run at a time writes into ``--out``; a second one fails in one line naming the first's pid. See
:mod:`baselines.training.training` for what the folder holds. Model files are pickles: load only
trusted ones.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``train``."""
    from ..training.training import TrainSettings

    add_run_arguments(parser)
    parser.add_argument(
        "--seed",
        type=int,
        default=TrainSettings("ppo").seed,
        help="seed of the model and the envs (default 0)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue the run in --out from its newest checkpoint"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (default 0)")
    parser.add_argument("--out", required=True, help="output folder of the run")


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags that define a run besides its seed (shared with ``sweep``)."""
    from ..training.training import ALGOS, MAX_EVAL_FREQ, MIN_EVALUATIONS, VEC_ENVS, TrainSettings

    d = TrainSettings("ppo")
    parser.add_argument("--algo", required=True, choices=list(ALGOS), help="the algorithm")
    parser.add_argument(
        "--config",
        default=None,
        help="hyperparameter file, rl-zoo3 format (default: configs/train/<algo>.yaml)",
    )
    parser.add_argument("--env", default=d.env_id, help=f"env id (default {d.env_id})")
    parser.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="total env steps (default: the file's n_timesteps)",
    )
    parser.add_argument(
        "--n-envs", type=int, default=None, help="parallel envs (default: the file's n_envs)"
    )
    parser.add_argument(
        "--vec-env", choices=VEC_ENVS, default=d.vec_env, help="vectorisation (default dummy)"
    )
    parser.add_argument(
        "--eval-freq",
        type=int,
        default=None,
        help=f"timesteps between validation evaluations (default: {MAX_EVAL_FREQ}, or less so "
        f"that a run evaluates at least {MIN_EVALUATIONS} times; 0: none)",
    )
    parser.add_argument(
        "--eval-episodes",
        type=int,
        default=d.eval_episodes,
        help=f"episodes per evaluation (default {d.eval_episodes})",
    )
    parser.add_argument(
        "--checkpoint-freq",
        type=int,
        default=d.checkpoint_freq,
        help=f"timesteps between checkpoints (default {d.checkpoint_freq}; 0: none)",
    )
    parser.add_argument(
        "--keep-checkpoints",
        type=int,
        default=d.keep_checkpoints,
        help=f"newest checkpoints kept (default {d.keep_checkpoints})",
    )
    parser.add_argument(
        "--torch-threads",
        type=int,
        default=d.torch_threads,
        help=f"torch threads (default {d.torch_threads})",
    )


def settings_from_args(args: argparse.Namespace, seed: int | None = None):
    """The :class:`~baselines.training.training.TrainSettings` of parsed flags (``seed``: instead
    of ``--seed``)."""
    from ..training.training import TrainSettings

    return TrainSettings(
        algo=args.algo,
        config=args.config,
        env_id=args.env,
        timesteps=args.timesteps,
        seed=args.seed if seed is None else seed,
        n_envs=args.n_envs,
        vec_env=args.vec_env,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        keep_checkpoints=args.keep_checkpoints,
        torch_threads=args.torch_threads,
    )


def run(args: argparse.Namespace) -> int:
    """Train; print where the model went and its validation result."""
    from ..errors import Terminated
    from ..training.checkpoints import latest_checkpoint
    from ..training.training import train

    settings = settings_from_args(args)
    try:
        record = train(
            settings,
            args.out,
            resume=args.resume,
            progress_bar=not args.no_progress,
            verbose=args.verbose,
        )
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (Terminated, see baselines.commands.cli)
        from pathlib import Path

        steps = latest_checkpoint(Path(args.out) / "checkpoints")
        where = f"the newest checkpoint is at {steps} timesteps" if steps else "no checkpoint yet"
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        print(
            f"vision-avoid train: {how}; {where}; continue with the same command plus --resume",
            file=sys.stderr,
        )
        return 143 if isinstance(exc, Terminated) else 130
    steps, wall = record["final_timesteps"], record["wall_time_s"]
    line = f"trained {steps} timesteps in {wall:.0f} s: {args.out}/model.zip"
    best = record.get("validation")
    if best:
        success = best.get("best_success_rate", float("nan"))
        line += (
            f"; best validation return {best['best_mean_return']:.1f} at "
            f"{best['best_timesteps']} timesteps (success {success:.2f}): {args.out}/best/"
        )
    print(line)
    return 0
