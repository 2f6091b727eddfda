"""Compute per frame of the reference agent, this checkout against another (library: act_time).

    python scripts/compare_act_time.py --base DIR [--new DIR] [--suites standard,paper]
        [--episodes 20] [--rounds 3] [--chunk 5] [--actions] [--out act_time.json]

``DIR`` is a checkout of the commit to compare with, e.g. ``git worktree add --detach
../base <commit>``. The two trees take turns over the same episodes (each suite's first
``--episodes`` seeds) in chunks of ``--chunk``; each of ``--rounds`` rounds gives the CPU time of
``act`` per frame of both and their ratio (new / base). ``--actions`` also compares the two
trees' actions over the first round's episodes (max abs difference; 0: the same decisions).
Prints the rounds and the ratio's median and range, and writes the JSON with ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baselines.errors import UsageError  # noqa: E402
from baselines.harness.io import write_json  # noqa: E402
from baselines.harness.suites import get_suite  # noqa: E402
from baselines.studies.act_time import paired_act_time  # noqa: E402


def _tree(value: str) -> Path:
    root = Path(value)
    if not (root / "baselines" / "agents").is_dir() or not (root / "vision_avoid_env").is_dir():
        raise argparse.ArgumentTypeError(f"{value} is not a checkout of this project")
    return root


def _positive(value: str) -> int:
    if not value.isdigit() or int(value) < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value!r}")
    return int(value)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=_tree, required=True, help="checkout to compare with")
    parser.add_argument("--new", type=_tree, default=ROOT, help="checkout under test (this one)")
    parser.add_argument("--suites", default="standard,paper", help="comma-separated suites")
    parser.add_argument("--episodes", type=_positive, default=20, help="episodes per suite")
    parser.add_argument("--rounds", type=_positive, default=3, help="timed rounds")
    parser.add_argument("--chunk", type=_positive, default=5, help="episodes per turn")
    parser.add_argument("--actions", action="store_true", help="compare the actions too")
    parser.add_argument("--out", type=Path, default=None, help="write the result as JSON here")
    args = parser.parse_args(argv)
    try:
        suites = [get_suite(name) for name in args.suites.split(",")]
    except UsageError as error:
        parser.error(str(error))
    episodes = [(s.name, seed) for s in suites for seed in s.seeds(args.episodes)]
    result = paired_act_time(args.base, args.new, episodes, args.rounds, args.chunk, args.actions)
    for r, (b, n) in enumerate(zip(result["ms_per_frame"]["base"], result["ms_per_frame"]["new"])):
        print(f"round {r}: base {b:.4f} ms/frame, new {n:.4f} ms/frame, ratio {n / b:.3f}")
    ratio = result["ratio"]
    print(
        f"act CPU time per frame, new / base: median {ratio['median']:.3f} "
        f"[{ratio['min']:.3f}, {ratio['max']:.3f}] over {args.rounds} rounds of "
        f"{len(episodes)} episodes per tree; load average {result['load_average_1min']}"
    )
    if args.actions:
        print(f"largest action difference: {result['max_abs_action_difference']:.3g}")
    if args.out is not None:
        write_json(args.out, result)
    return result


if __name__ == "__main__":
    main()
