"""``vision-avoid bench``: the runs take turns and ratios pair the same round; the CLI writes JSON.

No timing is asserted (the benchmark is a script); these check its bookkeeping.
"""

import json

import pytest

from baselines.commands import bench as bench_cmd
from baselines.studies import benchmark
from baselines.studies.bench_rates import interleaved_rates, paired_ratio


def test_runs_take_turns_after_one_warm_up_round():
    calls = []

    def run(key, rates):
        values = iter(rates)

        def call():
            calls.append(key)
            return next(values)

        return call

    runs = {"ours": run("ours", [0.0, 1.0, 3.0]), "peer": run("peer", [0.0, 2.0, 2.0])}
    rates = interleaved_rates(runs, repeats=2)
    assert calls == ["ours", "peer"] * 3
    assert rates == {"ours": [1.0, 3.0], "peer": [2.0, 2.0]}
    # Paired by round: the median of 0.5 and 1.5, not the ratio of medians (2 / 2).
    assert paired_ratio([1.0, 3.0, 5.0], [2.0, 2.0, 1.0]) == pytest.approx(1.5)


def test_quick_single_env_section_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    result = bench_cmd.main(["--quick", "--repeats", "1", "--sections", "1", "--out", str(out)])
    saved = json.loads(out.read_text())
    assert saved["single_env"]["ratio"] == result["single_env"]["ratio"] > 0.0
    for env_id in ("VisionAvoid-v1", "Pendulum-v1"):
        assert saved["single_env"][env_id]["steps_per_s"] > 0.0
    assert "ratio VisionAvoid-v1 / Pendulum-v1" in capsys.readouterr().out


def test_bad_repeats_is_a_one_line_error(capsys):
    with pytest.raises(SystemExit):
        bench_cmd.main(["--repeats", "0"])
    assert "--repeats must be positive" in capsys.readouterr().err


def test_quick_vector_section_counts_autoresets(capsys):
    result = bench_cmd.main(["--quick", "--repeats", "1", "--sections", "2"])["vector_env"]
    assert set(result) == {"1", "8", "64", "1024", "wall_s"}
    assert result["8"]["VisionAvoid-v1_sync_env_steps_per_s"] > 0.0  # SyncVectorEnv beside it
    assert "VisionAvoid-v1_sync_env_steps_per_s" not in result["1024"]
    big = result["1024"]
    assert big["VisionAvoid-v1_resets_per_step"] > 0.0  # episodes end after the warm-up
    assert 0.0 < big["VisionAvoid-v1_reset_share"] < 1.0 and big["VisionAvoid-v1_us_per_reset"] > 0
    assert big["x_pendulum_single"] > 0.0 and big["Pendulum-v1_single_steps_per_s"] > 0.0
    assert result["1"]["x_single_env"] > 0.0  # N = 1 against the single env, same rounds
    printed = capsys.readouterr().out
    assert "| 1024 |" in printed and "its autoresets alone take" in printed


def test_quick_reference_section_prices_a_frame_in_pendulum_steps(capsys):
    result = bench_cmd.main(["--quick", "--repeats", "1", "--sections", "3"])["reference_agent"]
    assert result["success"] and result["pendulum_steps_per_frame"] > 1.0  # an agent and an env
    # Both express one round's ratio: a frame is dt = 0.05 s of simulated time.
    assert result["sim_s_per_wall_s_at_issue_speed"] == pytest.approx(
        0.05 / (result["pendulum_steps_per_frame"] * 10.5e-6)
    )
    assert "Pendulum-v1 steps" in capsys.readouterr().out


def test_compile_section_times_cold_and_warm_starts(monkeypatch, capsys):
    calls = []

    def first_step_s(cache_dir):
        calls.append(cache_dir)
        return (9.0 if len(calls) == 1 else 1.0), 0.25

    monkeypatch.setattr(benchmark, "_first_step_s", first_step_s)
    result = benchmark.compile_cost(quick=True, repeats=2)
    assert calls[0] is not None and calls[0] == calls[1] == calls[2]  # one fresh cache dir
    assert calls[3:] == [None, None]  # then numba's default location
    assert result["cold_s"] == 9.0 and result["warm_s"] == 1.0
    benchmark._print_compile(result)
    assert "cold numba cache 9.0 s; warm 1.00 s" in capsys.readouterr().out


@pytest.mark.slow
def test_a_fresh_numba_cache_dir_compiles_then_loads():
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        cold, _ = benchmark._first_step_s(cache)
        warm, _ = benchmark._first_step_s(cache)
    assert warm < cold


def test_ppo_phases_pair_the_64_env_runs_by_round():
    def calls(*rounds):  # (learn, collect_rollouts, train) per call, the warm-up's first
        return [dict(zip(("learn", "collect_rollouts", "train"), r, strict=True)) for r in rounds]

    phases = {
        "VisionAvoid-v1_dummy_64": calls((9.0, 9.0, 9.0), (0.7, 0.3, 0.4), (1.4, 0.6, 0.8)),
        "VisionAvoid-v1_batched_64": calls((9.0, 9.0, 9.0), (0.5, 0.1, 0.4), (1.2, 0.3, 0.8)),
    }
    result = benchmark.ppo_phases(phases)
    assert result["seconds_per_run"]["VisionAvoid-v1_dummy_64"] == pytest.approx(
        {"learn": 1.05, "collect_rollouts": 0.45, "train": 0.6}  # the warm-up left out
    )
    # Paired by round: the median of 3 and 2 (collection), of 1.75 and 1.75 (the bound).
    assert result["batched_collect_speedup_64"] == pytest.approx(2.5)
    assert result["batched_speedup_bound_64"] == pytest.approx(1.75)


def test_a_ppo_run_times_its_collection_and_update():
    from stable_baselines3.common.env_util import make_vec_env

    phases = []
    run = benchmark._ppo_run(
        lambda: make_vec_env("Pendulum-v1", n_envs=2, seed=0),
        "MlpPolicy",
        256,
        {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        phases,
    )
    assert run() > 0.0
    (spent,) = phases
    assert spent["collect_rollouts"] > 0.0 and spent["train"] > 0.0  # learn called both
    assert spent["collect_rollouts"] + spent["train"] < spent["learn"]
