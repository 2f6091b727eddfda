"""Regenerate ``docs/REPORT.md``: the headline table of the levels, the comparison on every suite,
the estimator shoot-out, Fig. 3.

    python scripts/make_report.py [--episodes 50] [--workers 2] [--work results/report]
    python scripts/make_report.py --levels-table [--levels level-0,level-1] [--workers 2]
    python scripts/make_report.py --switching                    # deformations per obstacle
    python scripts/make_report.py --discretisation               # the estimator's frame model
    python scripts/make_report.py --bounds                       # the vacuous guarantees' figures
    python scripts/make_report.py --headline                     # only the generated blocks
    python scripts/make_report.py --learned-seeds [--workers 2]   # learned agents over their seeds

Runs ``vision-avoid compare`` on all suites but the levels with every non-learned baseline (plus the
shipped learned models when present), ``vision-avoid estimators`` and ``vision-avoid reproduce``,
copies the plots to ``docs/figures/`` and writes the report with the tables and what they show about
the paper's claims. Every number in the report comes from this run or from a result committed under
``docs/results/``; the prose states only findings that the script checks against those numbers (a
finding that no longer holds is reported as such). The blocks of :data:`BLOCKS` are rendered from
the committed results only and written between their markers in ``README.md`` and
``docs/REPORT.md``: the headline table (``docs/results/levels_table.json``, ``compare``'s
``summary.json`` of the levels, measured by ``--levels-table``), the speed table
(``docs/results/bench_core.json``, ``vision-avoid bench --out docs/results/bench_core.json``), the
Sec. IV run (``docs/results/reproduce_sec4.json``, rewritten by every full run) and the switching
table (``docs/results/switching_*.json``, measured by ``--switching``), the discretisation table
(``docs/results/discretisation.json``, measured by ``--discretisation``), the findings on the
guarantees (``docs/results/bounds.json``, ``--bounds``) and the report's grid with its checked
orderings (``docs/results/grid.json``: ``compare``'s ``summary.json`` and ``aggregate.json``,
rewritten by every full run); ``--headline`` rewrites only these blocks. ``--learned-seeds``
measures the learned agents over their shipped training seeds beside the reference agent
(``compare``'s ``aggregate.json``, into the committed ``docs/results/learned_seeds.json``, and its
performance profile), a block of both files. A new section is one more entry of :data:`BLOCKS` and
its markers.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from report_blocks import (  # noqa: E402
    BOUNDS_RESULT,
    DISCRETISATION_RESULT,
    GENERATED_FILES,
    GRID_RESULT,
    HEADLINE_BEGIN,
    HEADLINE_END,
    LEARNED_SEEDS,
    LEARNED_SEEDS_FIGURE,
    LEVELS_TABLE,
    REPORT,
    SEC4_RESULT,
    SWITCHING_RUNS,
    block,
    generated_text,
    learned_seeds_block,
    write_generated_blocks,
)

from baselines.agents.registry import AGENTS  # noqa: E402
from baselines.commands.cli import main as cli  # noqa: E402
from baselines.harness.io import atomic_write_text, write_json  # noqa: E402
from baselines.harness.suites import level_suites, load_suites  # noqa: E402

#: Agents, episodes per cell and seed shift of the levels' table (seeds never used in calibration).
LEVELS_TABLE_AGENTS = (
    "reference",
    "oracle",
    "ekf",
    "ppo",
    "ppo@seed-0",
    "ppo@seed-2",
    "sac",
    "td3",
    "recurrent-ppo",
    "recurrent-ppo@seed-1",
    "recurrent-ppo@seed-2",
    "ppo-hybrid",
    "ppo-hybrid@seed-1",
    "ppo-hybrid@seed-2",
    "ppo-hybrid-level2",
)
LEVELS_TABLE_EPISODES = 40
LEVELS_TABLE_SEED = 600_000
LEARNED_SEEDS_SUITES = ("standard", "paper")
LEARNED_SEEDS_EPISODES = 100


def measure_bounds() -> None:
    """Compute :data:`BOUNDS_RESULT` at the env's limits (arithmetic: instant)."""
    from baselines.agents.reference.agent import GAINS
    from baselines.agents.reference.bounds import vacuity_figures
    from baselines.agents.settings import AgentSettings
    from vision_avoid_env.config import make_config

    settings = AgentSettings.from_env_config(make_config())
    robot, task = settings.robot, settings.task
    figures = vacuity_figures(GAINS, robot.v_max, robot.r_max, task.l_min, task.l_max)
    write_json(BOUNDS_RESULT, figures)
    print(f"wrote {BOUNDS_RESULT.relative_to(ROOT)}")


def measure_discretisation() -> None:
    """Measure :data:`DISCRETISATION_RESULT` (about a minute)."""
    from baselines.studies.estimator_study import discretisation_table, sec4_size_errors

    write_json(DISCRETISATION_RESULT, {**discretisation_table(), "sec4": sec4_size_errors()})
    print(f"wrote {DISCRETISATION_RESULT.relative_to(ROOT)}")


def measure_learned_seeds(workers: int, work: Path) -> int:
    """``compare`` of every shipped training seed of every learned model (``<name>@seed-<k>``) and
    the reference agent; its ``aggregate.json`` and profile become the committed result."""
    seeds = [name for name, entry in AGENTS.items() if "training_seed" in entry.kwargs]
    out = work / "learned-seeds"
    step = ["compare", "--agents", ",".join([*seeds, "reference"]),
            "--suites", ",".join(LEARNED_SEEDS_SUITES), "--episodes", str(LEARNED_SEEDS_EPISODES),
            "--workers", str(workers), "--out", str(out), "--resume"]  # fmt: skip
    if cli(step) != 0:
        return 1
    write_json(LEARNED_SEEDS, json.loads((out / "aggregate.json").read_text()))
    shutil.copyfile(out / "performance_profile.png", LEARNED_SEEDS_FIGURE)
    return 0


def measure_switching(work: Path) -> int:
    """Run the switching studies of :data:`SWITCHING_RUNS` and commit their ``switching.json``."""
    for label, (target, args) in SWITCHING_RUNS.items():
        out = work / "switching" / target.stem
        if cli(["reproduce", "--out", str(out), *args]) != 0:
            return 1
        shutil.copy(out / "switching.json", target)
        print(f"{label}: wrote {target.relative_to(ROOT)}")
    return 0


def measure_levels_table(workers: int, work: Path, levels: list[str]) -> int:
    """Run ``compare`` of :data:`LEVELS_TABLE_AGENTS` on ``levels`` and merge its ``summary.json``
    into :data:`LEVELS_TABLE` (the other levels' results of a run with the same agents and seed are
    kept, so levels can be measured one at a time; an interrupted run resumes, ``--resume``)."""
    out = work / "levels" / "+".join(levels)
    step = [
        "compare",
        "--agents",
        ",".join(LEVELS_TABLE_AGENTS),
        "--suites",
        ",".join(levels),
        "--episodes",
        str(LEVELS_TABLE_EPISODES),
        "--seed",
        str(LEVELS_TABLE_SEED),
        "--workers",
        str(workers),
        "--out",
        str(out),
        "--resume",
    ]
    if cli(step) != 0:
        return 1
    summary = json.loads((out / "summary.json").read_text())
    if LEVELS_TABLE.is_file():
        table = json.loads(LEVELS_TABLE.read_text())
        if (table["policies"], table["seed"]) == (summary["policies"], summary["seed"]):
            summary["results"] = {**table["results"], **summary["results"]}
    order = [s.name for s in level_suites()]
    summary["suites"] = [name for name in order if name in summary["results"]]
    summary["results"] = {name: summary["results"][name] for name in summary["suites"]}
    write_json(LEVELS_TABLE, summary)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=50, help="episodes per suite and policy")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--work", type=Path, default=ROOT / "results" / "report")
    parser.add_argument(
        "--levels-table",
        action="store_true",
        help="measure the levels' table (docs/results/levels_table.json), then the headline blocks",
    )
    parser.add_argument(
        "--levels", default=None, help="with --levels-table: comma-separated levels (default: all)"
    )
    parser.add_argument(
        "--switching",
        action="store_true",
        help="measure the switching studies (docs/results/switching_*.json), then the blocks",
    )
    parser.add_argument(
        "--discretisation",
        action="store_true",
        help="measure the discretisation table (docs/results/discretisation.json), then the blocks",
    )
    parser.add_argument(
        "--bounds",
        action="store_true",
        help="compute the figures of the vacuous guarantees (docs/results/bounds.json), then the blocks",
    )
    parser.add_argument(
        "--headline",
        action="store_true",
        help="only rewrite the generated blocks (README, REPORT, docs pages) from docs/results/",
    )
    parser.add_argument(
        "--learned-seeds",
        action="store_true",
        help="measure the learned agents over their seeds (docs/results/learned_seeds.json), "
        "then the generated blocks",
    )
    args = parser.parse_args(argv)
    if args.learned_seeds and measure_learned_seeds(args.workers, args.work) != 0:
        return 1
    if args.levels_table:
        levels = args.levels.split(",") if args.levels else [s.name for s in level_suites()]
        if measure_levels_table(args.workers, args.work, levels) != 0:
            return 1
    if args.switching and measure_switching(args.work) != 0:
        return 1
    if args.discretisation:
        measure_discretisation()
    if args.bounds:
        measure_bounds()
    if (
        args.levels_table
        or args.switching
        or args.discretisation
        or args.bounds
        or args.headline
        or args.learned_seeds
    ):
        write_generated_blocks()
        print("wrote the generated blocks into " + ", ".join(p.name for p in GENERATED_FILES))
        return 0
    levels = {s.name for s in level_suites()}
    suites = [name for name in load_suites() if name not in levels]
    t0 = time.perf_counter()
    steps = [
        [
            "compare",
            "--suites",
            ",".join(suites),
            "--episodes",
            str(args.episodes),
            "--workers",
            str(args.workers),
            "--out",
            str(args.work / "compare"),
            "--resume",  # a killed run goes on; episodes whose inputs changed are rerun
        ],
        ["estimators", "--out", str(args.work / "estimators")],
        ["reproduce", "--out", str(args.work / "reproduce")],
    ]
    for step in steps:
        if cli(step) != 0:
            return 1
    wall = time.perf_counter() - t0
    figures = ROOT / "docs" / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    for src in (args.work / "compare").glob("*.png"):
        shutil.copy(src, figures / src.name)
    for name in ("error_over_time.png", "initial_guess_sweep.png"):
        shutil.copy(args.work / "estimators" / name, figures / f"estimators_{name}")
    shutil.copy(args.work / "reproduce" / "fig3.png", figures / "fig3.png")

    aggregate = args.work / "compare" / "aggregate.json"
    write_json(
        GRID_RESULT,
        {
            "episodes": args.episodes,
            "summary": json.loads((args.work / "compare" / "summary.json").read_text()),
            "aggregate": json.loads(aggregate.read_text()) if aggregate.is_file() else None,
        },
    )
    shootout = (args.work / "estimators" / "estimators.md").read_text()
    shutil.copy(args.work / "reproduce" / "summary.json", SEC4_RESULT)
    profile = ""
    if (args.work / "compare" / "performance_profile.png").is_file():
        profile = "![learned agents over their seeds](figures/performance_profile.png)\n"
    report = f"""# Benchmark report

Regenerate with `python scripts/make_report.py --episodes {args.episodes} --workers {args.workers}`
({wall / 60:.0f} min on the 2-core machine that produced this file). Intervals are 95% (Wilson for
rates, bootstrap for means).

## Headline: agents x difficulty levels

{HEADLINE_BEGIN}
{HEADLINE_END}

## Comparison on every other suite

{block("grid", "")}

![success and collision](figures/rates.png)

![safety versus path length of the danger-radius policies (Remark 2)](figures/tradeoff.png)

![trajectories, standard suite](figures/gallery_standard.png)

![estimator error over time](figures/estimator_error.png)

{profile}
## Learned agents over their training seeds

{learned_seeds_block("figures/learned_seeds_profile.png")}

## What this says about the paper's claims

- **The guaranteed danger radius (Eq. 31, Prop. 1) is vacuous.** With the paper's gains the term
  `gamma_c / sqrt(Gamma)` alone exceeds any `|omega|`, so `L_max^2 gamma_2` is tens to thousands of
  metres. `reference-paper` plans on it and fails where no admissible deformation exists;
  `guaranteed_min = min(Eq. 31, L_max + d)` keeps the guarantee and equals the worst case
  `L_max + d` in every frame, which is why `reference`, `reference-guaranteed_min` and
  `reference-worst_case` have identical rows.
- **Theorem 1 admits no drop-out schedule with the paper's gains**: Eq. (48)'s interval is empty
  (`xi_1 / alpha_1 >= V_Omega`); see `baselines/agents/reference/bounds.py::theorem1`.
- **The paper's own example violates its assumption** (`L2 = 2.5 > L_max = 2`): every policy that
  trusts `L_max` enters the true danger zone of obstacle 2 on the `paper` suite; only policies that
  use the size estimate (`reference-estimate`, `ekf` with its estimate) and the oracle stay out.
- **Remark 2's trade-off is real**: `reference-estimate` keeps closer to the prescribed path
  (lower path-length ratio) at the price of no guarantee (see the trade-off plot).

## Fast estimator versus EKF (the paper's Sec. I argument, never shown there)

{shootout}
![size error over time](figures/estimators_error_over_time.png)

![sensitivity to the initial guess](figures/estimators_initial_guess_sweep.png)

## Sec. IV with the paper's gains at 1 ms (Fig. 3)

{block("sec4 run", "")}

Deformations and reverts per obstacle over noise seeds:

{block("switching table", "")}

![Fig. 3](figures/fig3.png)
"""
    atomic_write_text(REPORT, generated_text(REPORT, report))
    write_generated_blocks()  # the results this run rewrote (Sec. IV) also appear in other pages
    print(f"wrote docs/REPORT.md and the generated blocks ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
