"""``vision-avoid sweep``: train one algorithm over several seeds, evaluate every run, aggregate.

Example::

    vision-avoid sweep --algo ppo --seeds 0-4 --out runs/sweep-ppo
    vision-avoid sweep --algo ppo --seeds 0-2 --timesteps 20000 --backend ray --out runs/sweep-ppo

Seed ``k``'s run is ``OUT/seed-<k>/``, exactly a ``vision-avoid train --seed k --out OUT/seed-<k>``
folder (the flags other than ``--seeds``, ``--suites``, ``--episodes`` and the backend's are
``train``'s); finished runs with the same settings are kept, interrupted ones resumed, so re-running a
killed sweep trains only what is missing (:mod:`baselines.training.sweep`). Then every run's model
(its best validation model, ``best/best_model.zip``, the one a shipped model is; the final one without
validation) is evaluated on ``--suites`` (default ``standard``) into ``OUT/evaluation/<suite>/seed-<k>/``
(the files of ``evaluate``; the episode cache ``OUT/.episodes/`` makes it resumable too), and the
runs are aggregated over the seeds (:mod:`baselines.harness.aggregate`: IQM and mean of the success
rate and return with 95% stratified bootstrap intervals): ``OUT/table.md`` (one row per seed, then
the aggregate), ``OUT/aggregate.json`` and ``OUT/performance_profile.png``, committed with
``OUT/manifest.json`` written last. ``--backend ray`` trains and evaluates on a Ray cluster
(:mod:`baselines.harness.backends`), one task per run: the runs write into ``OUT`` from the
cluster's workers and the evaluation loads them there, so on more than one machine ``OUT`` must be
on a file system every node shares.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import UsageError
from ..harness.aggregate import aggregate_summaries, format_estimate, performance_profile_figure
from ..harness.evaluation import EpisodeCache, evaluate_grid, write_evaluation
from ..harness.io import (
    MANIFEST,
    RunLock,
    atomic_write_text,
    commit_folder,
    prepare_out_dir,
    uncommit_folder,
    write_json,
    write_png,
)
from ..harness.suites import check_seed_range, get_suite, load_suites
from .compare import split_names
from .evaluate import add_backend_arguments, backend_from_args, check_counts
from .train import add_run_arguments, settings_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``sweep``: ``train``'s (but ``--seed``), the seeds, suites and backend."""
    add_run_arguments(parser)
    parser.add_argument("--seeds", required=True, help="training seeds, e.g. 0-4 or 0,2,5")
    parser.add_argument(
        "--suites", default="standard", help="comma-separated suites to evaluate on (standard)"
    )
    parser.add_argument(
        "--episodes", type=int, default=None, help="episodes per suite (default: each suite's)"
    )
    add_backend_arguments(parser)
    parser.add_argument("--out", required=True, help="the sweep's folder (seed-<k>/ per run)")


def run_model(folder: Path) -> Path:
    """The model of a run that is evaluated: its best validation model, else its final one."""
    best = folder / "best" / "best_model.zip"
    return best if best.is_file() else folder


def run(args: argparse.Namespace) -> int:
    """Train what is missing, evaluate every run, write the aggregate; print the table."""
    from ..training.sweep import parse_seeds, sweep

    seeds = parse_seeds(args.seeds)
    if args.config is not None:  # the runs may train in other processes' folders (Ray workers)
        args.config = str(Path(args.config).resolve())
    settings = settings_from_args(args, seed=seeds[0])
    check_counts(args.episodes, args.workers, 0)
    all_suites = load_suites()
    suites = [get_suite(name, all_suites) for name in split_names(args.suites, "suites")]
    for suite in suites:
        check_seed_range(suite.episodes if args.episodes is None else args.episodes, 0)
    backend = backend_from_args(args)
    out = prepare_out_dir(args.out).resolve()
    with RunLock(out):
        folders = sweep(settings, seeds, out, backend)
        models = {seed: str(run_model(folder)) for seed, folder in folders.items()}
        cache = EpisodeCache(out / ".episodes", resume=True)
        evaluations = evaluate_grid(
            list(models.values()),
            suites,
            args.episodes,
            progress=True,
            cache=cache,
            backend=backend,
        )
        table = write_sweep(out, args.algo, models, evaluations)
        cache.remove()
    print(table, end="")
    print(f"wrote {out}/table.md, aggregate.json and performance_profile.png")
    return 0


def write_sweep(out: Path, algo: str, models: dict[int, str], evaluations) -> str:
    """Every run's evaluation, the per-seed and aggregate table, ``aggregate.json`` and the
    performance profile, committed by ``manifest.json``; return the Markdown table."""
    if not evaluations:
        raise UsageError("nothing to evaluate")
    import numpy as np

    uncommit_folder(out)
    seed_of = {model: seed for seed, model in models.items()}
    names, lines, result = [], [], {"algo": algo, "seeds": sorted(models), "suites": {}}
    header = "| suite | run | n | success | return |\n|---|---|---|---|---|"
    lines.append(header)
    profile = []
    for suite in dict.fromkeys(e.suite.name for e in evaluations):
        cells = [e for e in evaluations if e.suite.name == suite]
        for e in cells:
            cell = Path("evaluation") / suite / f"seed-{seed_of[e.agent]}"
            write_evaluation(out / cell, e)
            names.append((cell / MANIFEST).as_posix())
            s = e.summary()
            lines.append(
                f"| {suite} | seed {seed_of[e.agent]} | {s['episodes']} | "
                f"{s['success_rate']:.2f} | {s['mean_return']:.1f} |"
            )
        stats = aggregate_summaries({algo: [e.summary() for e in cells]})[algo]
        lines.append(
            f"| {suite} | **{algo}, {len(cells)} seeds: IQM** | | "
            f"{format_estimate(stats['success'], 'iqm')} | "
            f"{format_estimate(stats['return'], 'iqm', 1)} |"
        )
        lines.append(
            f"| {suite} | **mean** | | {format_estimate(stats['success'], 'mean')} | "
            f"{format_estimate(stats['return'], 'mean', 1)} |"
        )
        result["suites"][suite] = {
            "runs": {str(seed_of[e.agent]): e.summary() for e in cells},
            "aggregate": stats,
        }
        profile.append([e.summary()["success_rate"] for e in cells])
    table = "\n".join(lines) + "\n"
    atomic_write_text(out / "table.md", table)
    write_json(out / "aggregate.json", result)
    figure = performance_profile_figure({algo: np.array(profile).T})
    write_png(out / "performance_profile.png", figure)
    commit_folder(out, [*names, "table.md", "aggregate.json", "performance_profile.png"])
    return table
