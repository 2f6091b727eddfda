"""Train a learned baseline on VisionAvoid, in the spirit of CleanRL: all settings in one dataclass.

The work is done by :func:`baselines.learned.training.train`, the same function behind
``vision-avoid train``; this script shows the steps in order. Examples::

    python scripts/train.py --algo ppo --out runs/ppo
    python scripts/train.py --algo ppo --config configs/train/ppo-hybrid.yaml --out runs/ppo-hybrid
    python scripts/train.py --algo sac --timesteps 100000 --out runs/sac --resume

Then ``tensorboard --logdir runs/ppo/tb`` and ``vision-avoid evaluate --policy runs/ppo --suite
standard --out results/ppo``.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass

from baselines.learned.training import TrainSettings, train


@dataclass
class Args:
    algo: str = "ppo"
    """algorithm: ppo, sac, td3 or recurrent-ppo"""
    config: str | None = None
    """hyperparameter file in rl-zoo3 format (default: configs/train/<algo>.yaml)"""
    env_id: str = "VisionAvoid-v0"
    """env id, and the entry of the hyperparameter file"""
    timesteps: int | None = None
    """total env steps (default: the file's n_timesteps)"""
    seed: int = 0
    """seed of the model; training env i is seeded seed + i"""
    n_envs: int | None = None
    """parallel envs (default: the file's n_envs)"""
    vec_env: str = "dummy"
    """dummy (one process), subproc (a process per env) or batched"""
    eval_freq: int = 50_000
    """timesteps between evaluations on the validation episodes (0: none)"""
    eval_episodes: int = 20
    """validation episodes per evaluation"""
    checkpoint_freq: int = 50_000
    """timesteps between checkpoints (model, replay buffer, normalisation statistics)"""
    out: str = "runs/ppo"
    """output folder: model.zip, vecnormalize.pkl, best/, checkpoints/, eval/, tb/, run.json"""
    resume: bool = False
    """continue the run in `out` from its newest checkpoint (same settings)"""


def parse_args() -> Args:
    """The dataclass filled from the command line (``--field-name value``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in dataclasses.fields(Args):
        flag = "--" + f.name.replace("_", "-")
        if f.type == "bool":
            parser.add_argument(flag, action="store_true")
        else:
            kind = int if "int" in f.type else str
            parser.add_argument(flag, type=kind, default=f.default)
    return Args(**vars(parser.parse_args()))


def main() -> None:
    args = parse_args()
    # 1. The run's settings; the hyperparameters come from the rl-zoo3 file.
    settings = TrainSettings(
        algo=args.algo,
        config=args.config,
        env_id=args.env_id,
        timesteps=args.timesteps,
        seed=args.seed,
        n_envs=args.n_envs,
        vec_env=args.vec_env,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
    )
    # 2. Envs (seeded, wrapped, normalised), model, callbacks (validation, checkpoints), TensorBoard,
    #    learning and saving: one library call.
    record = train(settings, args.out, resume=args.resume, progress_bar=True)
    # 3. What came out.
    print(f"{record['final_timesteps']} timesteps in {record['wall_time_s']:.0f} s -> {args.out}")
    print(f"validation: {record.get('validation')}")
    print(f"reproduce: {record['command']}")


if __name__ == "__main__":
    main()
