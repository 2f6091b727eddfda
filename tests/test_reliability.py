"""Nothing lost, nothing stale, nothing harmed: safe writes, result folders that commit as a whole,
resume keyed on content, one writer per run folder, bounded config parsing, clean shutdown."""

import json
import os
import signal
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from processes import alive, children, cli, wait_for
from test_training_resume import interrupt_at  # (one SB3 stop callback for both files)

import baselines.harness.backends as backends
import baselines.harness.evaluation as evaluation
from baselines.commands.cli import main
from baselines.harness import io as results_io
from baselines.harness.backends import WorkerError
from baselines.harness.evaluation import EpisodeCache, EpisodeTask, run_tasks
from baselines.harness.io import OutputError, RunLock, check_committed
from vision_avoid_env.config import ConfigError, read_yaml

ROOT = Path(__file__).resolve().parents[1]
EVALUATE = ["evaluate", "--agent", "naive", "--suite", "standard"]
TASKS = [EpisodeTask("naive", "standard", {}, {}, 10_000_000 + i, i) for i in range(3)]


# ---------------------------------------------------------------------------- 3: safe writes
def test_a_symlink_is_written_through_and_stays_a_link(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    results_io.write_json(link, {"a": 1})
    assert link.is_symlink() and json.loads(real.read_text()) == {"a": 1}
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "new.json")
    results_io.write_json(dangling, {"b": 2})
    assert dangling.is_symlink() and json.loads((tmp_path / "new.json").read_text()) == {"b": 2}


def test_a_fifo_or_a_device_is_never_replaced(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="is a FIFO, not a regular file"):
        results_io.write_json(fifo, {"a": 1})
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    null = tmp_path / "null"
    null.symlink_to("/dev/null")  # a device reached through a link
    with pytest.raises(OutputError, match="is a character device"):
        results_io.atomic_write_text(null, "x")
    assert null.is_symlink() and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(tmp_path / "sock"))
        with pytest.raises(OutputError, match="is a socket"):
            results_io.write_json(tmp_path / "sock", {"a": 1})
        assert stat.S_ISSOCK(os.lstat(tmp_path / "sock").st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo", "null", "sock"]  # no temporary


def test_bench_refuses_a_fifo_before_timing(tmp_path, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    assert main(["bench", "--quick", "--sections", "5", "--out", str(fifo)]) == 2
    captured = capsys.readouterr()
    assert "is a FIFO" in captured.err and len(captured.err.strip().splitlines()) == 1
    assert captured.out == "" and stat.S_ISFIFO(os.lstat(fifo).st_mode)


# ---------------------------------------------------------------------------- 6: modes
@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_get_the_umask_mode(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        path = results_io.write_json(tmp_path / "summary.json", {"a": 1})
        results_io.write_json(path, {"a": 2})  # replacing keeps the umask's mode too
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == mode


# ---------------------------------------------------------------------------- 2: commit as a whole
def test_a_failed_summary_leaves_no_committed_folder(tmp_path, monkeypatch):
    out = tmp_path / "out"
    args = [*EVALUATE, "--episodes", "2", "--out", str(out)]
    assert main(args) == 0
    assert check_committed(out) == ["episodes.csv", "summary.json"]
    assert not (out / ".episodes").exists()  # the cache goes once the results are committed
    real = evaluation.write_json

    def full_disk(path, obj):
        if Path(path).name == "summary.json":
            raise OutputError(f"cannot write '{path}': No space left on device")
        return real(path, obj)

    monkeypatch.setattr(evaluation, "write_json", full_disk)
    assert main([*EVALUATE, "--episodes", "3", "--out", str(out)]) == 2
    with pytest.raises(ValueError, match="holds no finished result"):
        check_committed(out)  # a new episodes.csv beside the old summary is not a result
    assert len((out / "episodes.csv").read_text().splitlines()) == 4
    assert (out / ".episodes").is_dir()  # kept: the run did not finish


def test_a_manifest_names_the_files_and_catches_a_changed_one(tmp_path):
    results_io.write_json(tmp_path / "a.json", {"a": 1})
    results_io.commit_folder(tmp_path, ["a.json"])
    assert check_committed(tmp_path) == ["a.json"]
    (tmp_path / "a.json").write_text('{"a": 2}')
    with pytest.raises(ValueError, match="'a.json' does not match manifest.json"):
        check_committed(tmp_path)


def test_disk_full_while_writing_results_is_one_line_and_commits_nothing(tmp_path):
    """A file size limit (RLIMIT_FSIZE, SIGXFSZ ignored) makes the trajectories fail to write."""
    out = tmp_path / "out"
    script = (
        "import resource, signal, sys; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
        "resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000)); "
        "from baselines.commands.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    args = [*EVALUATE, "--episodes", "2", "--save-trajectories", "--out", str(out)]
    done = subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True)
    err = done.stderr.strip().splitlines()[-1]
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert "File too large" in err and err.startswith("vision-avoid evaluate: error:"), err
    assert not (out / "manifest.json").exists() and not (out / "summary.json").exists()
    assert not [p for p in out.rglob("*.tmp")]  # no temporary file left


def test_compare_commits_every_cell_and_the_grid(tmp_path):
    out = tmp_path / "grid"
    args = ["compare", "--agents", "naive,random", "--suites", "standard", "--episodes", "1"]
    assert main([*args, "--out", str(out)]) == 0
    names = check_committed(out)
    cells = [name for name in names if name.startswith("runs/")]
    assert cells == ["runs/standard/naive/manifest.json", "runs/standard/random/manifest.json"]
    assert {"table.csv", "table.md", "summary.json"} <= set(names)
    for cell in cells:  # each cell is an evaluate folder of its own
        files = check_committed(out / Path(cell).parent)
        assert files[-2:] == ["episodes.csv", "summary.json"], files  # after the trajectories
    assert not (out / ".episodes").exists()


# ---------------------------------------------------------------------------- 1: content-keyed resume
def test_resume_reruns_episodes_whose_inputs_changed_and_says_so(tmp_path, monkeypatch, capsys):
    cache = EpisodeCache(tmp_path, resume=False)
    first = run_tasks(TASKS, workers=2, cache=cache)  # stored in the order they finish
    ran = []
    real = evaluation.run_task
    monkeypatch.setattr(evaluation, "run_task", lambda task: ran.append(task) or real(task))
    run_tasks(TASKS, cache=EpisodeCache(tmp_path, resume=True))
    assert ran == []  # same inputs: all reused
    monkeypatch.setattr(evaluation, "package_version", lambda: "99.0")
    again = run_tasks(TASKS, cache=EpisodeCache(tmp_path, resume=True))
    assert len(ran) == 3
    assert "3 cached episodes had other inputs" in capsys.readouterr().err
    assert [r.metrics["seed"] for r in again] == [r.metrics["seed"] for r in first]
    # The suite's env settings changed under the same episode identity: run afresh too.
    edited = [EpisodeTask("naive", "standard", {"dt": 0.04}, {}, t.seed, t.episode) for t in TASKS]
    run_tasks(edited[:1], cache=EpisodeCache(tmp_path, resume=True))
    assert len(ran) == 4


def test_the_fingerprint_covers_the_model_files(tmp_path):
    import shutil

    from baselines.agents.learned.loading import MODELS_DIR

    if not (MODELS_DIR / "ppo" / "model.zip").is_file():
        pytest.skip("no shipped ppo model")
    model = tmp_path / "model"
    shutil.copytree(MODELS_DIR / "ppo", model)
    task = EpisodeTask(str(model), "standard", {}, {}, 10_000_000, 0)
    before = EpisodeCache(tmp_path / "c", resume=False).fingerprint(task)
    stats = model / "vecnormalize.pkl"
    stats.write_bytes(stats.read_bytes() + b"\0")  # the same path, another file
    assert EpisodeCache(tmp_path / "c", resume=True).fingerprint(task) != before


# ---------------------------------------------------------------------------- 4: one writer
def test_a_second_writer_gets_one_line_naming_the_holder(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    with RunLock(out):
        assert main([*EVALUATE, "--episodes", "1", "--out", str(out)]) == 2
        with pytest.raises(OutputError, match=f"in use by another run \\(pid {os.getpid()}\\)"):
            with RunLock(out):
                pass
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"pid {os.getpid()}" in err
    assert not (out / "episodes.csv").exists()
    assert main([*EVALUATE, "--episodes", "1", "--out", str(out)]) == 0  # released


@pytest.mark.parametrize(
    "args",
    [["compare", "--agents", "naive", "--suites", "standard", "--episodes", "1"],
     ["sweep", "--algo", "ppo", "--seeds", "0", "--suites", "standard", "--episodes", "1"]],
    ids=["compare", "sweep"],
)  # fmt: skip
def test_compare_and_sweep_take_the_folder_lock_too(tmp_path, capsys, args):
    if args[0] == "sweep":
        pytest.importorskip("stable_baselines3")
    out = tmp_path / "out"
    out.mkdir()
    with RunLock(out):
        assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"in use by another run (pid {os.getpid()})" in err
    assert sorted(p.name for p in out.iterdir()) == [".lock"]  # nothing written


def test_the_lock_goes_with_a_killed_holder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    code = f"from baselines.harness.io import RunLock; import time; RunLock({str(out)!r}).__enter__(); "
    holder = subprocess.Popen([sys.executable, "-c", code + "print('held', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(OutputError, match=f"pid {holder.pid}"):
        RunLock(out).__enter__()
    holder.kill()
    holder.wait()
    with RunLock(out):
        pass


# ---------------------------------------------------------------------------- 7: bounded YAML
BOMB = "".join(
    f"{chr(97 + i)}: &{chr(97 + i)} [{', '.join([f'*{chr(96 + i)}'] * 10) if i else '1'}]\n"
    for i in range(9)
)


def test_yaml_alias_bomb_special_files_and_huge_files_are_refused_fast(tmp_path):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(BOMB)
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.yaml"
    huge.write_text("a: " + "x" * (2 << 20) + "\n")
    tic = time.perf_counter()
    with pytest.raises(ConfigError, match="expands to more than"):
        read_yaml(bomb)
    with pytest.raises(ConfigError, match="not a regular file"):
        read_yaml("/dev/zero")
    with pytest.raises(ConfigError, match="not a regular file"):
        read_yaml(fifo)  # no writer: must not wait for one
    with pytest.raises(ConfigError, match="larger than"):
        read_yaml(huge)
    assert time.perf_counter() - tic < 5.0
    shared = tmp_path / "shared.yaml"  # aliases within the bound are fine
    shared.write_text("base: &b {dt: 0.05}\nother: *b\n")
    assert read_yaml(shared) == {"base": {"dt": 0.05}, "other": {"dt": 0.05}}


@pytest.mark.parametrize("source", ["bomb", "/dev/zero"])
def test_train_with_a_hostile_config_is_one_short_line(tmp_path, capsys, source):
    config = tmp_path / "bomb.yaml"
    config.write_text(BOMB)
    path = str(config) if source == "bomb" else source
    pytest.importorskip("stable_baselines3")
    import baselines.commands.train  # noqa: F401  (imported before the clock starts)
    import baselines.training.training  # noqa: F401

    tic = time.perf_counter()
    assert main(["train", "--algo", "ppo", "--config", path, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert time.perf_counter() - tic < 10.0 and len(err) < 300 and len(err.splitlines()) == 1, err


# ---------------------------------------------------------------------------- 8: processes
def die_once(task):
    """A ``run_task`` whose worker dies (as if SIGKILLed) on the first episode it is given, once
    per marker file; then the real one."""
    marker = Path(os.environ["RELIABILITY_MARKER"])
    if os.environ.get("RELIABILITY_ALWAYS") or not marker.exists():
        marker.touch()
        os._exit(9)
    return _real_run_task(task)


_real_run_task = evaluation.run_task


def test_a_worker_killed_mid_run_has_its_episodes_retried_once(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RELIABILITY_MARKER", str(tmp_path / "died"))
    monkeypatch.setattr(evaluation, "run_task", die_once)
    results = run_tasks(TASKS, workers=2)
    assert (tmp_path / "died").exists() and "a worker process died" in capsys.readouterr().err
    expected = run_tasks(TASKS)  # the same episodes, undisturbed, in this process
    strip = [{k: v for k, v in r.metrics.items() if k != "policy_ms_per_step"} for r in results]
    assert repr(strip) == repr(
        [{k: v for k, v in r.metrics.items() if k != "policy_ms_per_step"} for r in expected]
    )
    monkeypatch.setenv("RELIABILITY_ALWAYS", "1")
    with pytest.raises(WorkerError, match="died twice"):
        run_tasks(TASKS, workers=2)


def test_pool_start_failure_is_one_line(monkeypatch):
    def read_only_shm(*args, **kwargs):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(backends, "ProcessPoolExecutor", read_only_shm)
    with pytest.raises(WorkerError, match="cannot start worker processes .*--workers 1"):
        run_tasks(TASKS, workers=2)


def _evaluate_reference(out: Path, episodes: int, workers: int = 1) -> list[str]:
    args = ["evaluate", "--agent", "reference", "--suite", "standard", "--episodes", str(episodes)]
    return cli(*args, "--workers", str(workers), "--out", str(out))


def _start(cmd):
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_sigterm_stops_evaluate_cleanly_and_resume_finishes_it(tmp_path):
    out = tmp_path / "run"
    cmd = _evaluate_reference(out, episodes=40)
    proc = _start(cmd)
    assert wait_for(lambda: len(list((out / ".episodes").glob("*.pkl"))) >= 2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and err.strip().splitlines()[-1].endswith("terminated"), err
    assert "Traceback" not in err
    kept = len(list((out / ".episodes").glob("*.pkl")))
    assert 2 <= kept < 40 and not (out / "summary.json").exists()
    resumed = subprocess.run([*cmd, "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0 and check_committed(out), resumed.stderr


def test_workers_exit_when_their_parent_is_killed(tmp_path):
    out = tmp_path / "run"
    proc = _start(_evaluate_reference(out, episodes=40, workers=2))
    assert wait_for(lambda: len(list((out / ".episodes").glob("*.pkl"))) >= 1)
    workers = children(proc.pid)
    assert len(workers) >= 2  # two workers (and the resource tracker)
    proc.kill()
    proc.wait()
    assert wait_for(lambda: not alive(workers), timeout=10), alive(workers)


# ---------------------------------------------------------------------------- training
def _tiny_training(tmp_path, **overrides):
    pytest.importorskip("stable_baselines3")
    import yaml

    from baselines.training.training import TrainSettings

    entry = {"n_timesteps": 512, "policy": "MultiInputPolicy", "n_envs": 2, "n_steps": 64,
             "batch_size": 64, "n_epochs": 1, "policy_kwargs": "dict(net_arch=[8])",
             "normalize": True, "env_kwargs": {"task": {"time_limit_factor": 0.05}}}  # fmt: skip
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump({"VisionAvoid-v1": entry}))
    options = {"config": str(config), "eval_freq": 0, "checkpoint_freq": 128, **overrides}
    return TrainSettings("ppo", **options)


def test_training_commits_its_final_model_as_a_whole(tmp_path, monkeypatch):
    from baselines.agents.learned.loading import load_learned_agent
    from baselines.training import training
    from vision_avoid_env import make_config

    settings = _tiny_training(tmp_path, checkpoint_freq=0)
    record = training.train(settings, tmp_path / "run")
    assert check_committed(tmp_path / "run") == ["model.zip", "vecnormalize.pkl", "run.json"]
    assert record["format"] == 2 and record["status"] == "complete"
    real = training.commit_folder

    def crash(folder, names):  # the process dies after the files, before the manifest
        raise KeyboardInterrupt

    monkeypatch.setattr(training, "commit_folder", crash)
    with pytest.raises(KeyboardInterrupt):
        training.train(settings, tmp_path / "half")
    monkeypatch.setattr(training, "commit_folder", real)
    config = make_config({"task": {"time_limit_factor": 0.05}})
    with pytest.raises(ValueError, match="has not finished"):
        load_learned_agent(tmp_path / "half", config)
    assert load_learned_agent(tmp_path / "run", config) is not None
    training.train(settings, tmp_path / "half", resume=True)  # commits what was written
    assert check_committed(tmp_path / "half") == ["model.zip", "vecnormalize.pkl", "run.json"]


def test_resume_falls_back_to_the_newest_checkpoint_left_and_keeps_the_record(tmp_path, capsys):
    from baselines.training import training
    from baselines.training.checkpoints import checkpoint_files, latest_checkpoint

    settings = _tiny_training(tmp_path, keep_checkpoints=3)
    out = tmp_path / "run"

    with pytest.raises(KeyboardInterrupt):
        training.train(settings, out, callback=interrupt_at(400))
    ckpt = out / "checkpoints"
    assert latest_checkpoint(ckpt) == 384
    checkpoint_files(ckpt, 384)["model"].unlink()  # the newest one is gone
    assert latest_checkpoint(ckpt) == 256
    record = training.train(settings, out, resume=True)
    assert "resuming from checkpoint 256" in capsys.readouterr().err
    first, second = record["sessions"]  # the first session is still on record
    assert first["start_timesteps"] == 0 and second["start_timesteps"] == 256
    assert record["status"] == "complete"


def test_resume_with_every_checkpoint_gone_fails_in_one_line(tmp_path):
    from baselines.training import training

    settings = _tiny_training(tmp_path)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        training.train(settings, out, callback=interrupt_at(300))
    for model in (out / "checkpoints").glob("rl_model_*_steps.zip"):
        model.unlink()
    before = json.loads((out / "run.json").read_text())
    with pytest.raises(ValueError, match="are all missing; nothing to resume from"):
        training.train(settings, out, resume=True)
    assert json.loads((out / "run.json").read_text()) == before  # the record is untouched


def test_a_second_training_into_the_same_folder_is_refused(tmp_path):
    from baselines.training import training

    out = tmp_path / "run"
    out.mkdir()
    with RunLock(out):
        with pytest.raises(OutputError, match=f"in use by another run \\(pid {os.getpid()}\\)"):
            training.train(_tiny_training(tmp_path), out)
    assert not (out / "run.json").exists()


def test_a_shipped_copy_is_committed_and_loads(tmp_path):
    from baselines.agents.learned.loading import load_learned_agent
    from baselines.training import training
    from baselines.training.shipping import copy_model
    from vision_avoid_env import make_config

    training.train(_tiny_training(tmp_path, checkpoint_freq=0), tmp_path / "run")
    target = copy_model(tmp_path / "run", "ppo", source="final", models_dir=tmp_path / "models")
    assert check_committed(target) == ["model.zip", "vecnormalize.pkl", "run.json"]
    assert load_learned_agent(target, make_config({"task": {"time_limit_factor": 0.05}}))


#: A wrapper that stalls the second training env (seeded 1) once, after writing a marker file: the
#: learner then waits on that env's pipe having already read the first env's reply.
STALL_WRAPPER = """
import os, time
import gymnasium as gym

class StallSecondEnv(gym.Wrapper):
    def __init__(self, env, marker, at):
        super().__init__(env)
        self.marker, self.at, self.second, self.steps = marker, at, False, 0

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.second = seed == 1
        return super().reset(seed=seed, options=options)

    def step(self, action):
        self.steps += 1
        if self.second and self.steps == self.at and not os.path.exists(self.marker):
            open(self.marker, "w").close()
            time.sleep(30)
        return super().step(action)
"""


@pytest.mark.slow
def test_sigterm_while_the_learner_waits_on_a_subprocess_env_exits_cleanly(tmp_path):
    """SIGTERM in the middle of ``SubprocVecEnv.step_wait`` (one env's reply read, the other's not):
    the training stops at once with exit 143 and no process left, and resumes. (SB3's
    ``close`` would wait on the pipe whose reply was already read, forever.)"""
    import yaml
    from test_training_resume import cli_train

    (tmp_path / "stall.py").write_text(STALL_WRAPPER)
    marker = tmp_path / "stalled"
    settings = _tiny_training(tmp_path, vec_env="subproc", checkpoint_freq=64)
    config = Path(settings.config)
    hyperparams = yaml.safe_load(config.read_text())
    stall = {"stall.StallSecondEnv": {"marker": str(marker), "at": 50}}
    hyperparams["VisionAvoid-v1"]["env_wrapper"] = [stall]
    config.write_text(yaml.safe_dump(hyperparams))
    out = tmp_path / "run"
    cmd = cli_train(settings, out)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert wait_for(marker.exists, timeout=300)
        time.sleep(0.5)  # the first env's reply is read: the learner waits on the second's pipe
        workers = children(proc.pid)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 143 and "terminated" in err and "Traceback" not in err, err
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    assert wait_for(lambda: not alive(workers), timeout=10), alive(workers)
    resumed = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, env=env)
    assert resumed.returncode == 0 and check_committed(out), resumed.stderr
