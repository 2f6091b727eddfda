"""``vision-avoid compare``: a grid of agents x suites; tables, a summary and comparison plots.

Example::

    vision-avoid compare --agents naive,random --suites standard,paper --episodes 20 --out results

Writes, under ``--out``: ``runs/<suite>/<agent>/`` for every cell (the same files as ``evaluate``,
with the trajectory of episode 0 that the gallery draws), ``table.md`` and ``table.csv`` (one row per
cell, rates and means with 95% intervals; the column ``policy`` names the agent), ``summary.json``
(every cell's summary, and under ``table`` the rows of the first table of ``table.md``) and the
plots of :mod:`baselines.harness.plots`: ``rates.png``, ``tradeoff.png`` (when danger-radius
variants are in the grid), ``gallery_<suite>.png`` (first episode of each agent) and
``estimator_error.png`` (when an agent reports estimates). Every cell
and the top level commit as a whole (``manifest.json`` written last, see
:mod:`baselines.harness.io`); one run at a time writes into ``--out``, and its episode cache
``.episodes/`` is removed once everything is committed. It prints the Markdown table. Defaults:
every registered agent (those of family ``learned`` where their model is shipped and the ``rl``
extra is installed, each by its training seeds ``<name>@seed-<k>``), suites ``standard`` and
``paper``, each suite's own episode count. ``--policies`` is an alias of ``--agents``.

Learned agents are shown over their training seeds (:func:`write_comparison`): ``table.md`` adds a
table of their IQM and mean with stratified bootstrap intervals beside the reference agent, and
the grid adds ``aggregate.json`` and ``performance_profile.png``; ``--per-seed`` also lists each
seed in the first table. ``--backend ray --address ...`` runs the episodes on a Ray cluster
(:mod:`baselines.harness.backends`).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path as FilePath

import numpy as np

from ..agents.registry import AGENTS, available_agents, is_privileged, training_runs
from ..errors import UsageError
from ..extras import rl_extra_installed
from ..harness import plots
from ..harness.aggregate import (
    aggregate_grid,
    performance_profile_figure,
    profile_scores,
    seeds_table,
)
from ..harness.episode import check_agent
from ..harness.evaluation import EpisodeCache, evaluate_grid, write_evaluation
from ..harness.io import (
    MANIFEST,
    RunLock,
    atomic_write_text,
    commit_folder,
    prepare_out_dir,
    uncommit_folder,
    write_csv,
    write_json,
    write_png,
)
from ..harness.suites import check_seed_range, get_suite, load_suites
from .evaluate import add_backend_arguments, backend_from_args, check_counts

#: Non-learned agents shown beside the learned aggregates (one run each, per-episode intervals).
BESIDE = ("reference",)
#: Suites of the default grid.
DEFAULT_SUITES = ("standard", "paper")
#: Columns of ``table.csv``: each metric followed by its interval bounds where it has one.
_METRICS = (
    ("success_rate", "success"),
    ("collision_rate", "collision"),
    ("timeout_rate", "timeout"),
    ("mean_cost", "danger s"),
    ("mean_min_clearance", "clearance m"),
    ("worst_min_clearance", "worst clearance m"),
    ("mean_path_length_ratio", "path ratio"),
    ("mean_spl", "SPL"),
    ("mean_safe_spl", "safe SPL"),
    ("mean_time_to_goal", "time to goal s"),
    ("mean_return", "return"),
    ("policy_ms_per_step", "CPU ms/step"),
)


def left_out_agents() -> dict[str, list[str]]:
    """The learned agents (registry family ``learned``) the default grid leaves out, by reason (one
    line each): all of them without the ``rl`` extra (torch, SB3), else those whose model is not
    shipped."""
    from ..agents.learned.loading import MODELS_DIR, shipped_folder

    learned = [name for name in available_agents() if AGENTS[name].family == "learned"]
    if not rl_extra_installed():
        return {"the rl extra is not installed (pip install 'vision-avoid-env[rl]')": learned}
    missing = [
        name
        for name in learned
        if "training_seed" not in AGENTS[name].kwargs
        and not (shipped_folder(name) / "model.zip").is_file()
    ]
    return {f"no model shipped in {MODELS_DIR}": missing} if missing else {}


def default_agents() -> list[str]:
    """Every registered agent but those :func:`left_out_agents` names; a learned model by its
    training seeds (``ppo@seed-<k>``, its default seed included), not by its bare name."""
    left_out = {name for names in left_out_agents().values() for name in names}
    learned_by_name = {
        n for n, e in AGENTS.items() if e.family == "learned" and "training_seed" not in e.kwargs
    }
    return [n for n in available_agents() if n not in left_out and n not in learned_by_name]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``compare``."""
    parser.add_argument(
        "--agents",
        "--policies",
        dest="agents",
        default=None,
        help=(
            "comma-separated agent names (default: every registered one; learned ones if "
            "shipped and the rl extra is installed; alias: --policies)"
        ),
    )
    parser.add_argument(
        "--suites",
        default=",".join(DEFAULT_SUITES),
        help=f"comma-separated suite names (default: {','.join(DEFAULT_SUITES)})",
    )
    parser.add_argument(
        "--episodes", type=int, default=None, help="episodes per cell (default: each suite's)"
    )
    parser.add_argument("--seed", type=int, default=0, help="shift of every suite's seed range")
    add_backend_arguments(parser)
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument(
        "--per-seed",
        action="store_true",
        help="also list each training seed of a learned agent in table.md (always in table.csv)",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes an interrupted run of the same command finished in --out",
    )


def split_names(text: str, what: str) -> list[str]:
    """``"a, b,a"`` -> ``["a", "b"]``; an empty entry is a usage error."""
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise UsageError(f"--{what} must be a comma-separated list of names, got '{text}'")
    return list(dict.fromkeys(names))


def _fmt(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def _with_ci(row: dict, key: str, digits: int = 2) -> str:
    """``row[key]`` with its interval ``row[key_low], row[key_high]`` (a :func:`table_rows` row)."""
    value = row[key]
    if value is None or not math.isfinite(value):
        return "-"
    low, high = row[f"{key}_low"], row[f"{key}_high"]
    return f"{value:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _estimation_errors(evaluation) -> tuple[float, float]:
    """Median over episodes of the per-episode median size and range errors (NaN if not estimating)."""
    out = []
    for key in ("size_error", "range_error"):
        v = np.array([r[key] for r in evaluation.rows], dtype=float)
        v = v[np.isfinite(v)]
        out.append(float(np.median(v)) if v.size else math.nan)
    return out[0], out[1]


def table_rows(evaluations) -> list[dict]:
    """One flat row per cell for ``table.csv``: metrics, interval bounds, estimation errors, and
    whether the agent is handed ground truth (``privileged``, from the registry)."""
    rows = []
    for e in evaluations:
        s = e.summary()
        row = {
            "suite": s["suite"], "policy": s["policy"], "privileged": is_privileged(e.agent),
            "episodes": s["episodes"],
        }  # fmt: skip
        for key, _ in _METRICS:
            row[key] = s[key]
            if key in s["ci"]:
                row[f"{key}_low"], row[f"{key}_high"] = s["ci"][key]
        row["median_size_error"], row["median_range_error"] = _estimation_errors(e)
        rows.append(row)
    return rows


def table_columns() -> list[str]:
    """Header of ``table.csv``."""
    cols = ["suite", "policy", "privileged", "episodes"]
    for key, _ in _METRICS:
        cols.append(key)
        if key != "worst_min_clearance":
            cols += [f"{key}_low", f"{key}_high"]
    return cols + ["median_size_error", "median_range_error"]


def markdown_table(rows: list[dict]) -> str:
    """The comparison as a Markdown table (95% intervals in brackets), from :func:`table_rows`
    rows (``table`` of ``summary.json``, so a committed grid renders the same table)."""
    header = [
        "suite",
        "policy",
        "n",
        "success",
        "collision",
        "timeout",
        "danger s",
        "min clearance m",
        "worst m",
        "path ratio",
        "SPL",
        "safe SPL",
        "time to goal s",
        "CPU ms/step",
        "size err",
        "range err",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = [
            row["suite"],
            row["policy"],
            str(row["episodes"]),
            _with_ci(row, "success_rate"),
            _with_ci(row, "collision_rate"),
            _with_ci(row, "timeout_rate"),
            _with_ci(row, "mean_cost"),
            _with_ci(row, "mean_min_clearance"),
            _fmt(row["worst_min_clearance"], 2),
            _fmt(row["mean_path_length_ratio"]),
            _with_ci(row, "mean_spl"),
            _with_ci(row, "mean_safe_spl"),
            _fmt(row["mean_time_to_goal"], 1),
            _fmt(row["policy_ms_per_step"]),
            _fmt(row["median_size_error"]),
            _fmt(row["median_range_error"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_plots(out, evaluations) -> list:
    """Draw every plot whose agents are present; return the paths written."""
    figures = [("rates.png", plots.rates_figure(evaluations))]
    figures.append(("tradeoff.png", plots.tradeoff_figure(evaluations)))
    for suite in dict.fromkeys(e.suite.name for e in evaluations):
        figures.append((f"gallery_{suite}.png", plots.gallery_figure(evaluations, suite)))
    figures.append(("estimator_error.png", plots.estimator_error_figure(evaluations)))
    return [write_png(out / name, fig) for name, fig in figures if fig is not None]


def run(args: argparse.Namespace) -> int:
    """Validate everything, run the grid, write tables, summary and plots, print the table."""
    check_counts(args.episodes, args.workers, args.seed)
    if args.agents is None:
        agents = default_agents()
        for reason, names in left_out_agents().items():
            print(f"compare: left out {', '.join(names)}: {reason}", file=sys.stderr)
    else:
        agents = split_names(args.agents, "agents")
    for name in agents:
        check_agent(name)
    all_suites = load_suites()
    suites = [get_suite(name, all_suites) for name in split_names(args.suites, "suites")]
    for suite in suites:
        check_seed_range(suite.episodes if args.episodes is None else args.episodes, args.seed)
    backend = backend_from_args(args)
    out = prepare_out_dir(args.out)
    with RunLock(out):
        cache = EpisodeCache(out / ".episodes", resume=args.resume)
        evaluations = evaluate_grid(
            agents,
            suites,
            args.episodes,
            args.seed,
            args.workers,
            trajectories="first",
            progress=True,
            cache=cache,
            backend=backend,
        )
        table, written = write_comparison(
            out, evaluations, agents, suites, args.seed, per_seed=args.per_seed
        )
        cache.remove()
    print(table, end="")
    print(f"wrote {out}/table.md, table.csv, summary.json and {len(written)} plots")
    return 0


def write_comparison(
    out, evaluations, agents, suites, seed: int, per_seed: bool = False
) -> tuple[str, list]:
    """Write every cell (``runs/<suite>/<agent>/``), then the tables, plots and ``summary.json`` of
    the grid, committed with ``manifest.json`` last; return the Markdown table and the plots.

    Learned agents are aggregated over their training seeds
    (:func:`baselines.agents.registry.training_runs`, :mod:`baselines.harness.aggregate`): a
    second table in ``table.md`` (IQM and mean, stratified bootstrap intervals, with the agents of
    :data:`BESIDE` and their per-episode intervals), ``aggregate.json`` and
    ``performance_profile.png``; their per-seed rows are in ``table.md`` with ``per_seed`` only."""
    uncommit_folder(out)
    cells = []
    for e in evaluations:
        cell = FilePath("runs") / e.suite.name / e.agent
        write_evaluation(out / cell, e)
        cells.append((cell / MANIFEST).as_posix())  # the grid's manifest covers the cells' ones
    groups = training_runs(agents)
    learned = {a for runs in groups.values() for a in runs}
    shown = [
        e
        for e in evaluations
        if per_seed or AGENTS.get(e.agent) is None or AGENTS[e.agent].family != "learned"
    ]
    rows = table_rows(evaluations)
    table = markdown_table([row for row, e in zip(rows, evaluations) if e in shown])
    extra = []
    if groups:
        beside = [a for a in BESIDE if a in agents]
        used = [e for e in evaluations if e.agent in learned or e.agent in beside]
        data = aggregate_grid(used, groups, beside)
        table += "\nLearned agents over their training seeds:\n\n" + seeds_table(data)
        write_json(out / "aggregate.json", data)
        scores = profile_scores(used, groups, beside)
        extra = [
            "aggregate.json",
            write_png(out / "performance_profile.png", performance_profile_figure(scores)).name,
        ]
    write_csv(out / "table.csv", rows, table_columns())
    atomic_write_text(out / "table.md", table)
    written = write_plots(out, evaluations)
    write_json(
        out / "summary.json",
        {
            "policies": agents,
            "suites": [s.name for s in suites],
            "seed": seed,
            "results": {
                s.name: {e.agent: e.summary() for e in evaluations if e.suite is s} for s in suites
            },
            "table": [row for row, e in zip(rows, evaluations) if e in shown],
        },
    )
    names = [*cells, "table.csv", "table.md", *(p.name for p in written), *extra, "summary.json"]
    commit_folder(out, names)
    return table, written
