"""The episode runner, the pool (identical results for any worker count), summaries and result files."""

import json
import math
import os

import numpy as np
import pytest

from baselines.agents.protocol import BaseAgent
from baselines.agents.registry import AGENTS, AgentEntry, register_agent
from baselines.agents.trivial import NaiveAgent
from baselines.harness import io as results_io
from baselines.harness import metrics
from baselines.harness.episode import EpisodeResult, check_agent, run_episode, slot_estimates
from baselines.harness.evaluation import (
    EPISODE_COLUMNS,
    SUMMARY_KEYS,
    TIMING_COLUMNS,
    EpisodeTask,
    Evaluation,
    evaluate,
    evaluate_grid,
    run_task,
    summarize,
    write_evaluation,
)
from baselines.harness.stats import wilson_interval
from baselines.harness.suites import Suite, get_suite

#: A short procedural suite for fast tests.
TINY = Suite(
    "tiny",
    "short paths, 1-2 obstacles",
    3,
    90_000_000,
    {"scenario": {"n_obstacles_min": 1, "n_obstacles_max": 2, "lead_in": 4.0, "lead_out": 3.0}},
)
SIZE_FACTOR, RANGE_FACTOR = 1.1, 0.8


class TruthEstimator(NaiveAgent):
    """Privileged test agent: follows the path and reports estimates with known relative errors.

    Its estimates are built from the latest ``info`` (reset info, then each step's), i.e. the one that
    came with the observation it acts on: ``l_hat = 1.1 L``, ``z_hat = 0.8 z``.
    """

    def reset(self, observation, info):
        super().reset(observation, info)
        self.info = info

    def observe_info(self, info):
        self.info = info

    def diagnostics(self):
        priv = self.info["privileged"]
        slot = priv["slot_obstacle"]
        k = np.where(slot >= 0, slot, 0)
        return {
            "estimates": {
                "l_hat": SIZE_FACTOR * priv["radii"][k],
                "z_hat": RANGE_FACTOR * priv["range"][k],
                "r_d_hat": SIZE_FACTOR * priv["radii"][k] + 1.0,
                "centre_hat": priv["centres"][k],
                "valid": slot >= 0,
            },
            "events": [{"t": 1.0, "kind": "deform"}, {"t": 2.0, "kind": "deform_failed"}],
            "trace": {"range_min": float(np.min(priv["range"])), "l_true": priv["radii"][k]},
        }


BUILT_WITH = []


def config_spy(config, seed=0):
    """Factory that records the config an agent is built with."""
    BUILT_WITH.append(config)
    return NaiveAgent(config, seed=seed)


class BrokenAgent(BaseAgent):
    """Raises on the first action (for the error-wrapping test)."""

    def __init__(self, config, seed=0):
        pass

    def act(self, observation):
        raise ArithmeticError("boom")


for _name, _factory, _privileged in (
    ("test-truth-estimator", TruthEstimator, True),
    ("test-broken", BrokenAgent, False),
    ("test-config-spy", config_spy, False),
):
    if _name not in AGENTS:
        register_agent(_name, AgentEntry(_factory, "test only", "trivial", _privileged))


def timing_free(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def same(a, b):
    """Rows equal, NaN equal to NaN."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            va, vb = ra[k], rb[k]
            both_nan = (
                isinstance(va, float)
                and isinstance(vb, float)
                and math.isnan(va)
                and math.isnan(vb)
            )
            assert both_nan or va == vb, (k, va, vb)


def test_episode_metrics_agree_with_the_env(tmp_path):
    cfg = TINY.env_config()
    result = run_episode("naive", cfg, TINY.seeds(1)[0], keep_trajectory=True)
    row, tr = result.metrics, result.trajectory
    assert row["steps"] == tr["action"].shape[0] == tr["pose"].shape[0] - 1
    assert row["sim_time"] == pytest.approx(tr["t"][-1])
    # Danger time equals the env's own per-step cost indicator times dt.
    assert row["cost"] == pytest.approx(cfg.dt * tr["cost"].sum())
    # The segment-based clearance is at most the sampled one, and close to it (one step apart).
    d = np.hypot(
        tr["pose"][:, None, 0] - tr["centres"][None, :, 0],
        tr["pose"][:, None, 1] - tr["centres"][None, :, 1],
    )
    sampled = float(np.min(d - tr["radii"][None, :]))
    assert sampled - cfg.robot.v_max * cfg.dt <= row["min_clearance"] <= sampled + 1e-12
    assert row["collision"] == (row["outcome"] == "collision")
    assert row["success"] + row["collision"] + row["timeout"] == 1
    assert row["path_length_ratio"] == pytest.approx(
        metrics.path_length(tr["pose"][:, :2]) / metrics.path_length(tr["path_original"][:, :2]),
        rel=1e-3,
    )
    travelled = metrics.path_length(tr["pose"][:, :2])
    prescribed = metrics.path_length(tr["path_original"][:, :2])
    assert row["spl"] == pytest.approx(metrics.spl(row["success"], travelled, prescribed), rel=1e-3)
    assert row["safe_spl"] == (row["spl"] if row["success"] and row["cost"] == 0.0 else 0.0)
    assert math.isnan(row["size_error"]) and math.isnan(row["deformations"])
    assert result.estimation is None


def test_estimates_are_paired_with_the_truth_of_the_same_frame():
    cfg = get_suite("paper").env_config()
    result = run_episode("test-truth-estimator", cfg, 10_000_000, keep_trajectory=True)
    row, est, tr = result.metrics, result.estimation, result.trajectory
    # Exactly the known relative errors: an off-by-one pairing would see the range change.
    assert row["size_error"] == pytest.approx(SIZE_FACTOR - 1.0, rel=1e-12)
    assert row["range_error"] == pytest.approx(1.0 - RANGE_FACTOR, rel=1e-12)
    assert est["size_error"].size > 50
    np.testing.assert_allclose(est["size_error"], SIZE_FACTOR - 1.0, rtol=1e-12)
    np.testing.assert_allclose(est["range_error"], 1.0 - RANGE_FACTOR, rtol=1e-12)
    assert est["track_age"].min() >= 0.0 and est["track_age"].max() > 1.0
    assert (row["deformations"], row["deformation_failures"]) == (1, 1)
    # Per-obstacle estimate series in the trajectory: 1.1 L where the obstacle is tracked, else NaN.
    l_hat = tr["l_hat"]
    assert l_hat.shape == (tr["t"].size, tr["radii"].size)
    tracked = np.isfinite(l_hat)
    assert tracked[:, 0].any()  # obstacle 1 (naive driving hits it before tracking obstacle 2)
    np.testing.assert_allclose(
        l_hat[tracked], (SIZE_FACTOR * tr["radii"][None, :].repeat(l_hat.shape[0], 0))[tracked]
    )
    assert np.isnan(l_hat[-1]).all()  # the last observation is never acted on
    assert tr["switch_kinds"].tolist() == ["deform", "deform_failed"]
    # Trace entries: a number per step, a per-slot array re-indexed by obstacle.
    np.testing.assert_array_equal(tr["trace_range_min"], tr["range_true"][:-1].min(axis=1))
    l_true = tr["trace_l_true"]
    assert l_true.shape == (tr["t"].size - 1, tr["radii"].size)
    np.testing.assert_array_equal(np.isfinite(l_true), tracked[:-1])
    np.testing.assert_array_equal(l_true[:, 0][tracked[:-1, 0]], tr["radii"][0])


def test_slot_estimates_formats():
    per_slot = [
        None,
        {"l_hat": 1.5, "z_hat": 4.0, "r_d_hat": 3.0, "centre_hat": (1.0, 2.0)},
        {"l_hat": 2.0},
    ]
    out = slot_estimates(per_slot, 3)
    assert np.isnan(out[0]).all()
    np.testing.assert_array_equal(out[1], [1.5, 4.0, 3.0, 1.0, 2.0])
    assert out[2, 0] == 2.0 and np.isnan(out[2, 1:]).all()
    arrays = {
        "l_hat": [1.0, 2.0],
        "z_hat": [3.0, 4.0],
        "centre_hat": [[0, 1], [2, 3]],
        "valid": [True, False],
    }
    out = slot_estimates(arrays, 2)
    np.testing.assert_array_equal(out[0, [0, 1, 3, 4]], [1.0, 3.0, 0.0, 1.0])
    assert np.isnan(out[0, 2]) and np.isnan(out[1]).all()


def test_random_policy_is_reproducible_per_episode():
    cfg = TINY.env_config()
    a = run_episode("random", cfg, 90_000_001).metrics
    b = run_episode("random", cfg, 90_000_001).metrics
    c = run_episode("random", cfg, 90_000_002).metrics
    same(timing_free([a]), timing_free([b]))
    assert a["return"] != c["return"]


def test_any_worker_count_gives_identical_rows():
    policies = ["naive", "random", "reference"]
    one = evaluate_grid(policies, [TINY], episodes=2, workers=1)
    two = evaluate_grid(policies, [TINY], episodes=2, workers=2)
    for a, b in zip(one, two):
        assert (a.agent, a.suite.name) == (b.agent, b.suite.name)
        assert [r["episode"] for r in a.rows] == [0, 1]
        same(timing_free(a.rows), timing_free(b.rows))
    assert np.isfinite(one[2].rows[0]["size_error"])  # the reference reports estimates


def test_failures_name_the_episode():
    task = EpisodeTask("test-broken", "tiny", TINY.env, {}, 90_000_000, 0)
    with pytest.raises(
        RuntimeError, match="agent 'test-broken' on suite 'tiny', seed 90000000.*boom"
    ):
        run_task(task)


def test_check_policy(tmp_path):
    from baselines.agents.learned.loading import MODELS_DIR

    assert check_agent("naive") == "naive"
    with pytest.raises(ValueError, match="unknown agent 'nope'.*naive"):
        check_agent("nope")
    model = tmp_path / "model.zip"
    model.write_bytes(b"x")
    with pytest.raises(ValueError, match="no run.json next to"):
        check_agent(str(model))
    shipped = str(MODELS_DIR / "ppo-hybrid")
    assert check_agent(shipped) == shipped


def hand_rows():
    base = dict.fromkeys(EPISODE_COLUMNS, 0.0)
    rows = []
    # SPL = 1 / max(ratio, 1) for a success, 0 otherwise; safe SPL also 0 with danger time.
    for outcome, ret, cost, clearance, ratio, t_goal, ms, spl, safe_spl in (
        ("success", 10.0, 0.0, 1.0, 1.2, 30.0, 0.5, 1 / 1.2, 1 / 1.2),
        ("success", 20.0, 1.0, 0.5, 1.4, 40.0, 0.7, 1 / 1.4, 0.0),
        ("collision", -30.0, 2.0, 0.1, 0.3, math.nan, 0.6, 0.0, 0.0),
        ("timeout", 0.0, 0.0, 2.0, 0.9, math.nan, 0.6, 0.0, 0.0),
    ):
        rows.append(
            {
                **base,
                "outcome": outcome,
                "success": outcome == "success",
                "collision": outcome == "collision",
                "timeout": outcome == "timeout",
                "return": ret,
                "cost": cost,
                "min_clearance": clearance,
                "path_length_ratio": ratio,
                "spl": spl,
                "safe_spl": safe_spl,
                "time_to_goal": t_goal,
                "policy_ms_per_step": ms,
            }
        )
    return rows


def test_summary_on_hand_built_rows():
    s = summarize(hand_rows(), "p", "tiny", 7)
    assert list(s) == [*SUMMARY_KEYS, "ci"]
    assert (s["policy"], s["suite"], s["episodes"], s["seed"]) == ("p", "tiny", 4, 7)
    assert (s["success_rate"], s["collision_rate"], s["timeout_rate"]) == (0.5, 0.25, 0.25)
    assert s["ci"]["success_rate"] == list(wilson_interval(2, 4))
    assert s["mean_return"] == pytest.approx(0.0)
    assert s["mean_cost"] == pytest.approx(0.75)
    assert s["mean_min_clearance"] == pytest.approx(0.9)
    assert s["worst_min_clearance"] == pytest.approx(0.1)
    # Path-length ratio and time to goal over the successful episodes only.
    assert s["mean_path_length_ratio"] == pytest.approx(1.3)
    assert s["mean_time_to_goal"] == pytest.approx(35.0)
    assert s["policy_ms_per_step"] == pytest.approx(0.6)
    # SPL and safe SPL over all episodes (failures count 0).
    assert s["mean_spl"] == pytest.approx((1 / 1.2 + 1 / 1.4) / 4)
    assert s["mean_safe_spl"] == pytest.approx((1 / 1.2) / 4)
    assert set(s["ci"]) == set(SUMMARY_KEYS[4:]) - {"worst_min_clearance"}
    for key, (low, high) in s["ci"].items():
        assert low <= s[key] <= high, key
    assert s["ci"]["mean_path_length_ratio"] == [pytest.approx(1.2), pytest.approx(1.4)]
    none = summarize([r for r in hand_rows() if not r["success"]], "p", "tiny", 0)
    assert math.isnan(none["mean_time_to_goal"]) and none["success_rate"] == 0.0


def test_write_evaluation_files(tmp_path):
    evaluation = evaluate("naive", TINY, episodes=2, keep_trajectories=True)
    summary = write_evaluation(tmp_path / "out", evaluation)
    out = tmp_path / "out"
    names = ["episodes.csv", "manifest.json", "summary.json", "trajectories"]
    assert sorted(p.name for p in out.iterdir()) == names
    lines = (out / "episodes.csv").read_text().splitlines()
    assert lines[0].split(",") == list(EPISODE_COLUMNS)
    assert len(lines) == 3
    loaded = json.loads((out / "summary.json").read_text())
    assert list(loaded) == [*SUMMARY_KEYS, "ci"]
    assert loaded["episodes"] == 2 and loaded["success_rate"] == summary["success_rate"]
    npz = sorted((out / "trajectories").iterdir())
    assert [p.name for p in npz] == [
        "episode_00000_seed_90000000.npz",
        "episode_00001_seed_90000001.npz",
    ]
    with np.load(npz[0]) as data:
        for key in (
            "t",
            "pose",
            "action",
            "camera",
            "slot_obstacle",
            "range_true",
            "centres",
            "radii",
            "danger_radii",
            "path_original",
            "policy",
            "suite",
            "seed",
        ):
            assert key in data.files, key
        assert str(data["policy"]) == "naive" and int(data["seed"]) == 90_000_000


def test_atomic_write_leaves_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    results_io.write_json(target, {"a": 1, "b": math.nan})
    assert json.loads(target.read_text()) == {"a": 1, "b": None}

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(results_io.os, "replace", fail)
    with pytest.raises(results_io.OutputError, match="disk full"):
        results_io.write_json(target, {"a": 2})
    assert json.loads(target.read_text()) == {"a": 1, "b": None}
    assert os.listdir(tmp_path) == ["summary.json"]


def test_prepare_out_dir_errors(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        results_io.prepare_out_dir(blocker)
    with pytest.raises(ValueError, match="cannot write to output directory"):
        results_io.prepare_out_dir(blocker / "sub")


def test_evaluation_summary_is_cached():
    e = Evaluation("naive", TINY, 0, [EpisodeResult(r) for r in hand_rows()])
    assert e.summary() is e.summary()


def test_agents_are_built_with_the_suites_agent_config():
    suite = Suite(
        "mm",
        "d",
        1,
        91_000_000,
        TINY.env | {"camera": {"geometry": "circle"}},
        {"camera": {"geometry": "paper"}},
    )
    BUILT_WITH.clear()
    evaluate("test-config-spy", suite, episodes=1)
    assert [c.camera.geometry for c in BUILT_WITH] == ["paper"]
    assert suite.env_config().camera.geometry == "circle"


def agent_package(tmp_path, monkeypatch, name: str, agents_source: str) -> None:
    """An importable package ``name`` whose ``agents`` module is ``agents_source``."""
    package = tmp_path / name
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "agents.py").write_text(agents_source)
    monkeypatch.syspath_prepend(str(tmp_path))


def test_an_agent_of_your_own_by_module_and_factory(tmp_path, monkeypatch):
    """``--agent module:factory`` imports the module and calls ``factory(settings, seed=...)``, as
    the registry calls its factories (CONTRIBUTING.md's how-to)."""
    from baselines.harness.episode import resolve_agent
    from vision_avoid_env import make_config

    agent_package(
        tmp_path,
        monkeypatch,
        "my_pkg",
        "from baselines.agents.trivial import NaiveAgent\n\n"
        "def make(settings, seed=0, **kwargs):\n"
        "    policy = NaiveAgent(settings, seed=seed, **kwargs)\n"
        "    policy.seed_seen = seed\n"
        "    return policy\n"
        "\nnot_callable = 3\n",
    )
    assert check_agent("my_pkg.agents:make") == "my_pkg.agents:make"
    policy = resolve_agent("my_pkg.agents:make", make_config(), seed=7)
    assert type(policy).__name__ == "NaiveAgent" and policy.seed_seen == 7
    with pytest.raises(ValueError, match="cannot import the agent module 'my_pkg.nope'"):
        check_agent("my_pkg.nope:make")
    with pytest.raises(ValueError, match="names no callable agent factory"):
        check_agent("my_pkg.agents:not_callable")
    with pytest.raises(ValueError, match="names no callable agent factory"):
        check_agent("my_pkg.agents:absent")


def test_the_compute_per_step_is_the_agents_cpu_time_not_the_wall_clock(tmp_path, monkeypatch):
    """``policy_ms_per_step`` counts what ``act`` costs, not what the machine's load adds: an agent
    that waits 5 ms a step (as a preempted one does) costs almost nothing."""
    agent_package(
        tmp_path,
        monkeypatch,
        "waiting_pkg",
        "import time\n\n"
        "from baselines.agents.trivial import NaiveAgent\n\n\n"
        "class Waiting(NaiveAgent):\n"
        "    def act(self, observation):\n"
        "        time.sleep(0.005)\n"
        "        return super().act(observation)\n\n\n"
        "def make(settings, seed=0, **kwargs):\n"
        "    return Waiting(settings, seed=seed, **kwargs)\n",
    )
    from vision_avoid_env import make_config

    config = make_config(task={"time_limit_factor": 0.05})
    result = run_episode("waiting_pkg.agents:make", config, seed=3)
    assert result.metrics["steps"] >= 10
    assert result.metrics["policy_ms_per_step"] < 1.0  # wall time: at least 5
