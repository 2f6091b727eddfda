"""Difficulty levels: one definition for suites and env ids, the bisection of the hardness factor, the
committed calibration and validation agreeing with the suites file, and the headline blocks of the
README and the report equal to what the report script makes from the committed table."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import vision_avoid_env
from baselines.harness.suites import level_suites
from baselines.studies import level_calibration as lc

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"


def load_script(name: str = "make_report"):
    """The module of ``scripts/<name>.py`` (``make_report``: the measurements; ``report_blocks``:
    the generated blocks)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_levels_are_suites_and_env_ids_from_one_definition():
    levels = level_suites()
    assert [s.name for s in levels] == ["level-0", "level-1", "level-2", "level-3"]
    assert set(lc.TARGETS) == {s.name for s in levels}
    for suite in levels:
        env_id = vision_avoid_env.level_env_id(suite.name)
        assert env_id == f"VisionAvoid-Level{suite.name[-1]}-v1"
        assert gym.spec(env_id).kwargs == suite.env
        env = gym.make(env_id)
        assert env.unwrapped.config == suite.env_config()
        env.close()


def test_env_package_does_not_import_baselines():
    code = "import sys, vision_avoid_env; print(any(m.split('.')[0] == 'baselines' for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_hardness_factor_sets_reads_and_halves():
    factor = lc.HardnessFactor("camera.fov_deg", easy=130.0, hard=70.0)
    env = {"camera": {"fov_deg": 90.0, "noise": {"level": 0.02}}, "scenario": {"gap": 2.0}}
    changed = factor.set_in(env, 111.0)
    assert factor.value_in(changed) == 111.0 and factor.value_in(env) == 90.0  # a copy
    assert changed["camera"]["noise"] == {"level": 0.02} and changed["scenario"] == {"gap": 2.0}
    assert factor.midpoint(130.0, 70.0) == 100.0 and factor.midpoint(100.0, 70.0) == 85.0
    assert lc.HardnessFactor("a.b", 1.0, 0.0, resolution=0.25).set_in({}, 0.5) == {"a": {"b": 0.5}}


def test_bisection_moves_towards_the_target_and_keeps_the_closest(monkeypatch):
    # A stand-in for the measured success: linear in the field of view, 0.9 at 97 degrees.
    def fake_measure(agent, suite, env, episodes, seed, workers, progress=True):
        fov = env["camera"]["fov_deg"]
        success = 1.0 if agent == "oracle" else min(1.0, max(0.0, 0.9 + (fov - 97.0) / 100.0))
        return {"agent": agent, "episodes": episodes, "seed": seed, "success_rate": success}

    monkeypatch.setattr(lc, "measure", fake_measure)
    suite = next(s for s in level_suites() if s.name == "level-1")
    record = lc.calibrate_level(suite, episodes=10, iterations=3, workers=1)
    values = [step["value"] for step in record["steps"]]
    # 100 (0.93: too easy) -> 85 (0.78: too hard) -> 92 (0.85: still more than 0.02 off).
    assert values == [100.0, 85.0, 92.0]
    assert record["chosen"] == 100.0 and record["reference"]["success_rate"] == pytest.approx(0.93)
    assert record["reference_within_tolerance"] and record["oracle_at_floor"]
    # Stops as soon as a step is within the stop tolerance.
    record = lc.calibrate_level(suite, episodes=10, iterations=5, workers=1)
    assert len(record["steps"]) == 4 and record["chosen"] == 96.0


def test_committed_calibration_and_validation_match_the_suites_file():
    calibration = json.loads((RESULTS / "levels_calibration.json").read_text())
    validation = json.loads((RESULTS / "levels_validation.json").read_text())
    # Validation seeds never used in calibration (which used the first `episodes` of each block).
    assert validation["seed"] >= calibration["seed"] + calibration["episodes"]
    assert list(validation["levels"]) == list(calibration["levels"]) == list(lc.TARGETS)
    assert lc.validation_summary(
        validation["levels"], validation["episodes"], validation["seed"]
    ) == (validation)
    for suite in level_suites():
        record = calibration["levels"][suite.name]
        factor = lc.HARDNESS.get(suite.name)
        if factor is not None:
            assert factor.value_in(suite.env) == record["chosen"], suite.name
            assert validation["levels"][suite.name]["value"] == record["chosen"], suite.name
        assert record["reference"]["episodes"] == 200
        assert record["reference_within_tolerance"], suite.name


def test_headline_blocks_equal_the_generator_output():
    measure, report = load_script(), load_script("report_blocks")
    table = json.loads(report.LEVELS_TABLE.read_text())
    assert table["suites"] == [s.name for s in level_suites()]
    assert table["policies"] == list(measure.LEVELS_TABLE_AGENTS)
    assert table["seed"] == measure.LEVELS_TABLE_SEED
    block = report.headline_table(table)
    for path in (report.README, report.REPORT):
        text = path.read_text()
        assert text.count(report.HEADLINE_BEGIN) == 1, path.name
        assert (
            report.replace_between(
                text, block, report.HEADLINE_BEGIN, report.HEADLINE_END, path.name
            )
            == text
        ), path.name


def test_headline_table_cells_and_checks():
    report = load_script("report_blocks")
    cell = {
        "episodes": 4,
        "mean_safe_spl": 0.5,
        "success_rate": 0.75,
        "ci": {"mean_safe_spl": [0.4, 0.6], "success_rate": [0.3, 0.95]},
    }
    better = {**cell, "mean_safe_spl": 0.8, "ci": {**cell["ci"], "mean_safe_spl": [0.7, 0.9]}}
    summary = {
        "policies": ["reference", "oracle", "ppo"],
        "suites": ["level-0"],
        "seed": 7,
        "results": {"level-0": {"reference": cell, "oracle": cell, "ppo": better}},
    }
    block = report.headline_table(summary)
    assert block.startswith(report.HEADLINE_BEGIN) and block.endswith(report.HEADLINE_END)
    assert "| reference | 0.50 [0.40, 0.60] | 0.75 [0.30, 0.95] |" in block
    assert "| oracle (privileged) |" in block
    assert (
        "best learned `ppo` safe SPL 0.80 [0.70, 0.90], reference 0.50 [0.40, 0.60]: apart" in block
    )
    seeds = {
        "policies": ["reference", "ppo", "ppo@seed-0", "ppo@seed-2"],
        "suites": ["level-0"],
        "seed": 7,
        "results": {
            "level-0": {
                "reference": cell,
                "ppo": better,
                "ppo@seed-0": {**better, "mean_safe_spl": 0.6, "success_rate": 0.5},
                "ppo@seed-2": {**better, "mean_safe_spl": 0.1, "success_rate": 0.0},
            }
        },
    }
    rows = report.headline_rows(seeds)
    assert list(rows) == ["reference", "ppo (IQM of 3 training seeds)"]
    value, (low, high) = rows["ppo (IQM of 3 training seeds)"]["level-0"]["mean_safe_spl"]
    assert value == pytest.approx(0.5)  # rliable's IQM of 3 runs trims none: their mean
    assert low < value < high and low >= 0.1 - 1e-9 and high <= 0.8 + 1e-9  # the seeds' spread
    assert "ppo (IQM of 3 training seeds)" in report.headline_table(seeds)
    with pytest.raises(ValueError, match="X.md has no markers"):
        report.replace_between(
            "no markers", block, report.HEADLINE_BEGIN, report.HEADLINE_END, "X.md"
        )
