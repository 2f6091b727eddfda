"""The generated blocks of README.md, docs/REPORT.md and the docs pages equal what
scripts/report_blocks.py renders from the results committed under docs/results/ (no hand-pasted
numbers in them)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_levels import load_script  # (the one loader of scripts/)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def report():
    return load_script("report_blocks")


def test_every_generated_block_equals_the_generator_output(report):
    assert {report.README, report.REPORT} <= set(report.GENERATED_FILES)
    for path in report.GENERATED_FILES:
        text = path.read_text()
        for files, begin, end, _ in report.BLOCKS:
            assert text.count(begin) == (1 if path in files else 0), (path.name, begin)
            assert text.count(end) == text.count(begin), (path.name, end)
        assert report.generated_text(path, text) == text, path.name


def test_sec4_and_switching_blocks_render_the_numbers_they_are_given(report):
    summary = {
        "dt": 0.001,
        "gains": "paper",
        "seed": 3,
        "outcome": "success",
        "min_clearance": 0.987,
        "seconds_in_danger": 1.016,
        "path_length_ratio": 1.1832,
        "final_size_estimates": [0.9626, 2.2381],
        "true_sizes": [1.0, 2.5],
        "deformations_per_obstacle": [1, 2],
        "reverts_per_obstacle": [1, 1],
        "wall_time_s": 28.54,
        "simulated_time_s": 38.857,
    }
    text = report.sec4_block(summary)
    begin, end = report.markers("sec4 run")
    assert text.startswith(begin) and text.endswith(end)
    for piece in ("1 ms", "seed 3", "0.99 m", "1.02 s", "1.183", "0.96, 2.24 m", "1, 2.5 m"):
        assert piece in text, piece
    assert "deformations per obstacle 1, 2, reverts per obstacle 1, 1" in text.replace(";", ",")
    study = {
        "seeds": [0, 19],
        "median_deformations_per_obstacle": 1.5,
        "max_deformations_per_obstacle": 3,
        "min_reverts_per_obstacle": 1,
        "collisions": 0,
    }
    table = report.switching_block({"1 ms": study})
    assert "| 1 ms | 20 | 1.5 / 3 | 1 | 0 |" in table


def test_the_fault_campaign_block_renders_its_counts(report):
    summary = {
        "evaluations": 0,
        "trainings": 20,
        "evaluation_unit": "evaluate --agent reference",
        "training_unit": "train --algo ppo (tiny)",
        "kills": {"SIGKILL": 9, "SIGTERM": 8, "finished_before_kill": 3},
        "trainings_resumed_from_a_checkpoint": 14,
        "identical": {"evaluations": 0, "trainings": 20},
        "orphans": 0,
        "duration_s": 1500,
    }
    text = report.fault_campaign_block({"fault_campaign.json": summary})
    for piece in ("`docs/results/fault_campaign.json` (`FAULT_CAMPAIGN=0,20`, 25 min)",
                  "20 trainings (train --algo ppo (tiny))", "14 of them resumed",
                  "20 ended bit for bit", "9 SIGKILL, 8 SIGTERM", "3 runs finished",
                  "0 processes outlived"):  # fmt: skip
        assert piece in text, piece
    assert "evaluations (" not in text  # none in this campaign


def test_committed_bounds_figures_are_what_the_bounds_module_computes(report):
    """docs/results/bounds.json is arithmetic on the env's limits: it must equal a fresh
    computation (a changed bound or limit fails here until ``--bounds`` is rerun)."""
    from baselines.agents.reference.agent import GAINS
    from baselines.agents.reference.bounds import vacuity_figures
    from baselines.agents.settings import AgentSettings
    from vision_avoid_env.config import make_config

    settings = AgentSettings.from_env_config(make_config())
    robot, task = settings.robot, settings.task
    fresh = vacuity_figures(GAINS, robot.v_max, robot.r_max, task.l_min, task.l_max)
    assert json.loads(json.dumps(fresh)) == report.load(report.BOUNDS_RESULT)
    text = report.bounds_block(fresh)
    for piece in ("is 30 rad/s", "camera-20hz gains: 117", "`|omega| <= 4 rad/s`",
                  "`xi_1 / alpha_1 = 121 >= V_Omega = 64` at `v_max = 2 m/s`",
                  "27 against 16 at 1 m/s", "`Gamma > 11281`"):  # fmt: skip
        assert piece in text, piece


def test_grid_block_renders_compares_table_and_the_checked_orderings(report, tmp_path):
    """A tiny real grid: the block made from the committed form of ``compare``'s output (its
    ``summary.json``) holds exactly the table ``compare`` printed, then the orderings."""
    from baselines.commands import cli

    out = tmp_path / "cmp"
    argv = ["compare", "--agents", "naive,random,oracle", "--suites", "paper",
            "--episodes", "2", "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [row["policy"] for row in summary["table"]] == ["naive", "random", "oracle"]
    text = report.grid_block({"episodes": 2, "summary": summary, "aggregate": None})
    begin, end = report.markers("grid")
    assert text.startswith(begin + "\n" + (out / "table.md").read_text()) and text.endswith(end)
    assert "- `paper`: naive collision rate 1.00 (a lower bound must collide)." in text
    assert "- `paper`: random success 0.00, the lowest;" in text
    missing = report.grid_block(None)
    assert "Not measured yet" in missing and "make_report.py --episodes" in missing


def test_the_compute_per_frame_block_renders_ratios_and_the_action_difference(report):
    def result(ratios, base_ms, new_ms, difference=None):
        return {
            "commits": {"base": "0123456789abcdef", "new": "fedcba9876543210"},
            "episodes": [["paper", 1], ["paper", 2], ["dense", 1]],
            "rounds": len(ratios),
            "ms_per_frame": {"base": base_ms, "new": new_ms},
            "ratio": {
                "median": sorted(ratios)[len(ratios) // 2],
                "min": min(ratios),
                "max": max(ratios),
            },
            "load_average_1min": [1.25, 2.5],
            "max_abs_action_difference": difference,
        }

    paired = result([0.9, 0.8, 1.1], [0.2, 0.3, 0.25], [0.18, 0.24, 0.275])
    text = report.act_time_block(paired, result([0.5], [0.2], [0.1], 0.0))
    begin, end = report.markers("compute per frame")
    assert text.startswith(begin) and text.endswith(end)
    for piece in (
        "0.240 ms per frame against 0.250 ms at `0123456`",
        "**0.90** [0.80, 1.10]",
        "3 round(s) of 3 episodes per tree (paper, dense; load average 1.2 at the start",
        "is 0 (the same decisions).",
    ):
        assert piece in text, piece
    assert "(the same decisions)" not in report.act_time_block(
        paired, result([0.5], [0.2], [0.1], 0.3)
    )


def test_the_speed_table_shows_ppo_collection_and_bound_where_measured(report):
    bench = json.loads(report.BENCH_RESULT.read_text())
    ppo = bench["ppo"]
    for key in ("seconds_per_run", "batched_collect_speedup_64", "batched_speedup_bound_64"):
        ppo.pop(key, None)  # (as a bench of before the phase split wrote it)
    assert "collection alone" not in report.speed_table(bench)
    ppo["seconds_per_run"] = {
        "VisionAvoid-v1_batched_64": {"collect_rollouts": 0.1},
        "VisionAvoid-v1_dummy_64": {"collect_rollouts": 0.4},
    }
    ppo.update(timesteps=8192, batched_collect_speedup_64=3.9, batched_speedup_bound_64=1.71)
    table = report.speed_table(bench)
    assert "| 81,920 / 20,480 timesteps/s | 3.90 |" in table
    assert "(at most 1.71 with the bench's PPO settings)" in table
