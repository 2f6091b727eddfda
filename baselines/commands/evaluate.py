"""``vision-avoid evaluate``: one agent on one suite; writes ``episodes.csv`` and ``summary.json``.

Example::

    vision-avoid evaluate --agent naive --suite standard --episodes 20 --workers 2 --out results/naive
    vision-avoid evaluate --agent ppo --suite standard --backend ray --address auto --out results/ppo

Episode ``i`` uses scenario seed ``seed_start + S + i`` of the suite's block (``--seed S``, default 0).
``--save-trajectories`` also writes ``trajectories/episode_<i>_seed_<seed>.npz`` per episode (fields
in :func:`baselines.harness.episode.run_episode`). ``--policy`` is an alias of ``--agent``. Bad
input (unknown agent or suite, bad numbers,
unwritable output folder) ends with a one-line error and exit code 2 before any episode runs.

One run at a time writes into ``--out`` (:class:`baselines.harness.io.RunLock`); the results commit as a whole
(``manifest.json`` last) and the episode cache ``.episodes/`` is removed once they are committed.
Ctrl-C or SIGTERM stop it cleanly (exit code 130 or 143) with the finished episodes kept for
``--resume``.
"""

from __future__ import annotations

import argparse

from ..errors import UsageError
from ..harness.backends import BACKENDS, Backend
from ..harness.episode import check_agent
from ..harness.evaluation import EpisodeCache, evaluate, write_evaluation
from ..harness.io import RunLock, prepare_out_dir
from ..harness.suites import check_seed_range, get_suite


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``evaluate``."""
    parser.add_argument(
        "--agent",
        "--policy",
        dest="agent",
        required=True,
        help="registered agent name (e.g. naive, reference), model path or module:factory (alias: --policy)",
    )
    parser.add_argument("--suite", required=True, help="suite name from configs/suites.yaml")
    parser.add_argument(
        "--episodes", type=int, default=None, help="number of episodes (default: the suite's)"
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="shift of the suite's seed range (default 0)"
    )
    add_backend_arguments(parser)
    parser.add_argument(
        "--save-trajectories", action="store_true", help="write one NPZ per episode"
    )
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes an interrupted run of the same command finished in --out",
    )


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    """``--workers``, ``--backend`` and ``--address``: where the jobs run
    (:mod:`baselines.harness.backends`)."""
    parser.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local (this machine, --workers processes) or ray (a Ray cluster; the ray extra)",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="with --backend ray: 'auto', host:port of the head node, or none for a local "
        "Ray instance started for the run",
    )


def backend_from_args(args: argparse.Namespace) -> Backend:
    """The :class:`~baselines.harness.backends.Backend` of the flags, checked (Ray importable)."""
    if args.backend == "ray" and args.workers != 1:
        raise UsageError("--workers is for --backend local (Ray schedules its own workers)")
    backend = Backend(args.backend, args.workers, args.address)
    backend.check()
    return backend


def check_counts(episodes: int | None, workers: int, seed: int) -> None:
    """Reject non-positive ``--episodes``/``--workers`` and a seed range outside the suite's block."""
    if episodes is not None and episodes <= 0:
        raise UsageError(f"--episodes must be a positive integer, got {episodes}")
    if workers <= 0:
        raise UsageError(f"--workers must be a positive integer, got {workers}")
    if seed < 0:
        raise UsageError(f"--seed must be a non-negative integer, got {seed}")
    if episodes is not None:
        check_seed_range(episodes, seed)


def format_rate(summary: dict, key: str) -> str:
    """``0.950 [0.870, 0.980]``: a summary value with its 95% interval."""
    value, (low, high) = summary[key], summary["ci"][key]
    if value is None or value != value:
        return "n/a"
    return f"{value:.3f} [{low:.3f}, {high:.3f}]"


def run(args: argparse.Namespace) -> int:
    """Validate everything, run the episodes, write the results, print a short summary."""
    check_counts(args.episodes, args.workers, args.seed)
    suite = get_suite(args.suite)
    check_seed_range(suite.episodes if args.episodes is None else args.episodes, args.seed)
    check_agent(args.agent)
    backend = backend_from_args(args)
    out = prepare_out_dir(args.out)
    with RunLock(out):
        cache = EpisodeCache(out / ".episodes", resume=args.resume)
        evaluation = evaluate(
            args.agent,
            suite,
            episodes=args.episodes,
            seed=args.seed,
            workers=args.workers,
            keep_trajectories=args.save_trajectories,
            progress=True,
            cache=cache,
            backend=backend,
        )
        summary = write_evaluation(out, evaluation)
        cache.remove()
    print(
        f"{args.agent} on '{suite.name}' ({summary['episodes']} episodes, seed {args.seed}): "
        f"success {format_rate(summary, 'success_rate')}, "
        f"collision {format_rate(summary, 'collision_rate')}, "
        f"timeout {format_rate(summary, 'timeout_rate')}, "
        f"danger time {format_rate(summary, 'mean_cost')} s, "
        f"{summary['policy_ms_per_step']:.3f} CPU ms/step"
    )
    print(f"wrote {out / 'episodes.csv'} and {out / 'summary.json'}")
    return 0
