"""``vision-avoid sweep`` (baselines.training.sweep, baselines.commands.sweep): one run per seed in
``seed-<k>/``, finished runs kept, a killed sweep finishing only the missing runs, the aggregate over
the seeds; on Ray in the slow tests."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("rliable")

from test_backends import CLI, PORT, in_loopback_namespace, needs_ray_here, ray_cluster  # noqa: E402

from baselines.commands.cli import main  # noqa: E402
from baselines.errors import UsageError  # noqa: E402
from baselines.training.sweep import parse_seeds  # noqa: E402

TINY = {
    "policy": "MultiInputPolicy",
    "n_envs": 2,
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 2,
    "policy_kwargs": "dict(net_arch=[16])",
    "normalize": True,
    "env_kwargs": {"task": {"time_limit_factor": 0.05}},
}


def tiny_sweep_args(tmp_path: Path, timesteps: int, checkpoint: int, seeds: str) -> list[str]:
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump({"VisionAvoid-v1": {"n_timesteps": timesteps, **TINY}}))
    return ["sweep", "--algo", "ppo", "--config", str(config), "--seeds", seeds,
            "--eval-freq", str(checkpoint), "--eval-episodes", "2",
            "--checkpoint-freq", str(checkpoint), "--episodes", "2",
            "--out", str(tmp_path / "sweep")]  # fmt: skip


def test_seeds_are_ranges_and_lists():
    assert parse_seeds("0-2,5, 2") == [0, 1, 2, 5]
    for bad in ("", "2-0", "a", "1;2"):
        with pytest.raises(UsageError, match="--seeds"):
            parse_seeds(bad)


def test_a_sweep_trains_each_seed_once_keeps_finished_runs_and_aggregates(tmp_path, capsys):
    args = tiny_sweep_args(tmp_path, 256, 128, "0-1")
    assert main(args) == 0
    sweep = tmp_path / "sweep"
    first = {k: (sweep / f"seed-{k}" / "model.zip").stat().st_mtime_ns for k in (0, 1)}
    for k in (0, 1):
        record = json.loads((sweep / f"seed-{k}" / "run.json").read_text())
        assert record["seed"] == k and record["status"] == "complete"
        assert f"--seed {k}" in record["command"]  # exactly a `train --seed k` folder
    result = json.loads((sweep / "aggregate.json").read_text())
    standard = result["suites"]["standard"]
    assert sorted(standard["runs"]) == ["0", "1"]
    success = [standard["runs"][k]["success_rate"] for k in ("0", "1")]
    assert standard["aggregate"]["success"]["runs"] == 2
    assert standard["aggregate"]["success"]["mean"] == pytest.approx(sum(success) / 2)
    assert (sweep / "performance_profile.png").is_file() and (sweep / "manifest.json").is_file()
    capsys.readouterr()

    assert main(args) == 0  # again: nothing left to train
    err = capsys.readouterr().err
    assert "seed 0: finished: kept" in err and "seed 1: finished: kept" in err
    assert {k: (sweep / f"seed-{k}" / "model.zip").stat().st_mtime_ns for k in (0, 1)} == first

    other = tiny_sweep_args(tmp_path, 256, 128, "0-1")
    other[other.index("--eval-episodes") + 1] = "3"  # not the settings the runs were trained with
    assert main(other) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "eval_episodes" in err and "seed-0" in err


@pytest.mark.slow
def test_a_sigkilled_sweep_finishes_only_the_missing_runs(tmp_path):
    args = tiny_sweep_args(tmp_path, 4096, 512, "0-2")
    cmd = [sys.executable, "-m", "baselines.commands.cli", *args]
    sweep = tmp_path / "sweep"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 600
    while (
        time.time() < deadline and not (sweep / "seed-1" / "checkpoints" / "latest.json").exists()
    ):
        time.sleep(0.1)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (sweep / "seed-0" / "manifest.json").is_file()  # seed 0 finished before the kill
    assert not (sweep / "seed-1" / "manifest.json").exists()  # seed 1 was cut off
    assert not (sweep / "seed-2").exists()
    kept = (sweep / "seed-0" / "model.zip").stat().st_mtime_ns
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "seed 0: finished: kept" in done.stderr and "seed 1: resuming" in done.stderr
    assert "seed 2: training" in done.stderr
    assert (sweep / "seed-0" / "model.zip").stat().st_mtime_ns == kept
    resumed = json.loads((sweep / "seed-1" / "run.json").read_text())
    assert resumed["status"] == "complete" and resumed["sessions"][-1]["resumed_from_checkpoint"]
    assert (sweep / "seed-2" / "manifest.json").is_file() and (sweep / "manifest.json").is_file()


@pytest.mark.slow
@needs_ray_here
def test_a_ppo_sweep_on_a_ray_cluster_end_to_end(tmp_path):
    in_loopback_namespace(
        ray_cluster(
            f"{CLI} sweep --algo ppo --seeds 0-2 --timesteps 20000 --eval-episodes 5 "
            f"--episodes 5 --backend ray --address 127.0.0.1:{PORT} --out sweep"
        ),
        tmp_path,
        timeout=1800,
    )
    result = json.loads((tmp_path / "sweep" / "aggregate.json").read_text())
    assert result["seeds"] == [0, 1, 2]
    assert result["suites"]["standard"]["aggregate"]["success"]["runs"] == 3
    for k in range(3):
        record = json.loads((tmp_path / "sweep" / f"seed-{k}" / "run.json").read_text())
        assert record["status"] == "complete" and record["final_timesteps"] >= 20000
