"""Speed benchmark: single-env steps/s of VisionAvoid-v0 against Pendulum-v1, measured in one run.

Actions are drawn before the timed loop (``Box.sample()`` alone costs about 17 us, more than half of
Pendulum's step), episodes reset inside the loop as a training loop would, and each figure is the
median of ``--repeats`` timed runs after a warm-up. Absolute numbers drift on shared machines; the
ratio measured in the same run is the figure to quote.

    python scripts/benchmark_speed.py [--steps 20000] [--repeats 5] [--out results/bench.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import vision_avoid_env  # noqa: F401  (registers the ids)


def steps_per_second(env_id: str, steps: int, repeats: int, seed: int = 0) -> float:
    """Median steps/s of ``gym.make(env_id)`` (default wrappers) under pre-drawn random actions."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    rates = []
    for rep in range(repeats + 1):  # the first run is the warm-up
        t0 = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        elapsed = time.perf_counter() - t0
        if rep:
            rates.append(steps / elapsed)
    env.close()
    return statistics.median(rates)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per timed run")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs (median reported)")
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON here")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be positive")
    ours = steps_per_second("VisionAvoid-v0", args.steps, args.repeats)
    pendulum = steps_per_second("Pendulum-v1", args.steps, args.repeats)
    result = {
        "single_env": {
            "VisionAvoid-v0_steps_per_s": ours,
            "Pendulum-v1_steps_per_s": pendulum,
            "ratio": ours / pendulum,
            "us_per_step": 1e6 / ours,
        },
        "steps": args.steps,
        "repeats": args.repeats,
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
    }
    print("| env | steps/s | us/step |\n|---|---:|---:|")
    print(f"| VisionAvoid-v0 | {ours:,.0f} | {1e6 / ours:.1f} |")
    print(f"| Pendulum-v1 | {pendulum:,.0f} | {1e6 / pendulum:.1f} |")
    print(f"\nratio VisionAvoid-v0 / Pendulum-v1 = {ours / pendulum:.3f}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.out.with_suffix(args.out.suffix + ".tmp")
        tmp.write_text(json.dumps(result, indent=2))
        tmp.replace(args.out)
    return result


if __name__ == "__main__":
    main()
