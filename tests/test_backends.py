"""The backends of :mod:`baselines.harness.backends`: the Ray backend gives the same ``episodes.csv``
as one local process (on a local Ray instance, on a started cluster, and with a worker killed mid-run);
without Ray, ``--backend ray`` is one line saying how to install it.

Ray binds to the machine's interface address, and traffic to any address but loopback is blocked
here, so every test that starts Ray runs its whole scenario as one subprocess inside its own network
namespace with only loopback (``unshare -n``, as root); there Ray uses 127.0.0.1. Such a test is
skipped, with the reason, where ``unshare`` is not permitted or Ray is not installed. In that empty
namespace nothing listens, so any port is free: the clusters use :data:`PORT`.
"""

import csv
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.commands.cli import main
from baselines.harness.backends import RAY_EXTRA_HINT, Backend
from baselines.harness.evaluation import TIMING_COLUMNS

ROOT = Path(__file__).resolve().parents[1]
#: The head node's port inside a test's own network namespace.
PORT = 6391
PYTHON = sys.executable
CLI = f"{PYTHON} -m baselines.commands.cli"


def loopback_namespace_available() -> bool:
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return False
    probe = subprocess.run(
        ["unshare", "-n", "sh", "-c", "ip link set lo up"], capture_output=True, timeout=30
    )
    return probe.returncode == 0


needs_ray_here = pytest.mark.skipif(
    not loopback_namespace_available(),
    reason="Ray tests need `unshare -n` (a network namespace with loopback only; run as root)",
)


#: Inside the namespace, after the command: end every process of this network namespace (the Ray
#: cluster the test started) but this one and the shell running it. Unlike ``ray stop``, which ends
#: the Ray processes of the whole machine, it touches no process another test or user started.
STOP_NAMESPACE = """
import os, signal
mine = os.readlink("/proc/self/ns/net")
for pid in filter(str.isdigit, os.listdir("/proc")):
    if int(pid) in (os.getpid(), os.getppid()):
        continue
    try:
        if os.readlink(f"/proc/{pid}/ns/net") == mine:
            os.kill(int(pid), signal.SIGKILL)
    except OSError:
        pass
"""


def in_loopback_namespace(script: str, tmp_path: Path, timeout: int) -> str:
    """Run the shell ``script`` in a new network namespace with loopback up, then end what it left
    running there (:data:`STOP_NAMESPACE`); return its output."""
    pytest.importorskip("ray")
    (tmp_path / "stop_namespace.py").write_text(STOP_NAMESPACE)
    script = f"{script}\nstatus=$?\n{PYTHON} stop_namespace.py\nexit $status"
    # A cluster only this test reaches (loopback of its own namespace): no token needed.
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RAY_USAGE_STATS_ENABLED": "0"}
    env["RAY_AUTH_MODE"] = "disabled"
    proc = subprocess.run(
        ["unshare", "-n", "sh", "-c", f"ip link set lo up\n{script}"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    return out


def episode_rows(folder: Path) -> list[dict]:
    """``episodes.csv`` without the timing columns."""
    with open(folder / "episodes.csv", newline="") as fh:
        return [
            {k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(fh)
        ]


def evaluate_here(out: Path, agent: str, episodes: int) -> list[dict]:
    args = ["evaluate", "--agent", agent, "--suite", "standard", "--episodes", str(episodes)]
    assert main([*args, "--workers", "1", "--out", str(out)]) == 0
    return episode_rows(out)


def ray_cluster(command: str) -> str:
    """``command`` after ``ray start --head`` (two CPUs, port :data:`PORT`); the cluster ends with
    the namespace (:func:`in_loopback_namespace`)."""
    ray = f"{Path(PYTHON).parent}/ray"
    return (
        f"{ray} start --head --port={PORT} --num-cpus=2 --include-dashboard=false "
        f"--disable-usage-stats >/dev/null && {{\n{command}\n}}"
    )


def test_ray_backend_without_the_extra_is_one_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails, as without the extra
    args = ["evaluate", "--agent", "naive", "--suite", "standard", "--episodes", "1"]
    assert main([*args, "--backend", "ray", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"vision-avoid evaluate: error: {RAY_EXTRA_HINT}"
    assert "pip install 'vision-avoid-env[ray]'" in err
    assert not (tmp_path / "r" / "episodes.csv").exists()


def test_backend_flags_are_checked(capsys, tmp_path):
    args = ["evaluate", "--agent", "naive", "--suite", "standard", "--out", str(tmp_path / "r")]
    assert main([*args, "--address", "auto"]) == 2
    assert "--address is for --backend ray" in capsys.readouterr().err
    with pytest.raises(ValueError):
        Backend("local", workers=0)


def test_local_backend_hands_every_result_to_finish():
    got = {}
    Backend("local", workers=1).run(abs, [-3, 4, -5], lambda i, r: got.setdefault(i, r))
    assert got == {0: 3, 1: 4, 2: 5}


@needs_ray_here
def test_evaluate_on_a_local_ray_instance_matches_one_process(tmp_path):
    """The default run's Ray test: a Ray instance the command starts itself (no --address)."""
    expected = evaluate_here(tmp_path / "here", "naive", 6)
    in_loopback_namespace(
        f"{CLI} evaluate --agent naive --suite standard --episodes 6 --backend ray --out ray",
        tmp_path,
        timeout=240,
    )
    assert episode_rows(tmp_path / "ray") == expected
    assert not (tmp_path / "ray" / ".episodes").exists()  # committed, the cache removed


@pytest.mark.slow
@needs_ray_here
def test_evaluate_on_a_started_ray_cluster_matches_one_process(tmp_path):
    expected = evaluate_here(tmp_path / "here", "reference", 12)
    in_loopback_namespace(
        ray_cluster(
            f"{CLI} evaluate --agent reference --suite standard --episodes 12 --backend ray "
            f"--address 127.0.0.1:{PORT} --out ray"
        ),
        tmp_path,
        timeout=600,
    )
    assert episode_rows(tmp_path / "ray") == expected


#: Inside the namespace: wait for a Ray worker running an episode, SIGKILL it (only a process of
#: this network namespace, so only one this test started), say which.
KILL_ONE_WORKER = """
import os, signal, sys, time
mine = os.readlink("/proc/self/ns/net")
deadline = time.time() + 300
while time.time() < deadline:
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            title = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\\0")[0]
            same = os.readlink(f"/proc/{pid}/ns/net") == mine
        except OSError:
            continue
        if same and title.startswith(b"ray::run_task"):
            os.kill(int(pid), signal.SIGKILL)
            print("killed worker", pid)
            sys.exit(0)
    time.sleep(0.05)
sys.exit("no Ray worker ran an episode")
"""


@pytest.mark.slow
@needs_ray_here
def test_a_ray_worker_killed_mid_evaluation_changes_nothing(tmp_path):
    expected = evaluate_here(tmp_path / "here", "reference", 12)
    (tmp_path / "kill.py").write_text(KILL_ONE_WORKER)
    out = in_loopback_namespace(
        ray_cluster(
            f"{CLI} evaluate --agent reference --suite standard --episodes 12 --backend ray "
            f"--address 127.0.0.1:{PORT} --out ray & run=$!\n"
            f"{PYTHON} kill.py; killed=$?\nwait $run && [ $killed = 0 ]"
        ),
        tmp_path,
        timeout=600,
    )
    assert "killed worker" in out
    assert episode_rows(tmp_path / "ray") == expected
