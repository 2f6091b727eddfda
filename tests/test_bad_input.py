"""Every kind of bad input gets one clear line (CLI: exit code 2, no traceback) and writes nothing."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from baselines.agents.learned.loading import SHIPPED_MODELS
from baselines.agents.registry import AGENTS
from baselines.commands.cli import main
from baselines.errors import UsageError
from vision_avoid_env.config import ConfigError, load_config, make_config
from vision_avoid_env.env import VisionAvoidEnv

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
CLI_CASES = [
    (["evaluate", "--policy", "nope", "--suite", "standard"], "unknown agent 'nope'"),
    (["evaluate", "--agent", "nope", "--suite", "standard"], "unknown agent 'nope'"),
    (["evaluate", "--policy", "naive", "--suite", "nope"], "unknown suite"),
    (["evaluate", "--policy", "naive", "--suite", "standard", "--episodes", "0"], "episodes"),
    (["evaluate", "--policy", "naive", "--suite", "standard", "--episodes", "-3"], "episodes"),
    (["evaluate", "--policy", "naive", "--suite", "standard", "--workers", "0"], "workers"),
    (["evaluate", "--policy", "naive", "--suite", "standard", "--seed", "-1"], "seed"),
    (["evaluate", "--policy", "naive", "--suite", "standard", "--seed", "99999999999"], "seed"),
    (["compare", "--policies", "naive,nope"], "unknown agent 'nope'"),
    (["compare", "--agents", "naive,nope"], "unknown agent 'nope'"),
    (["compare", "--policies", "naive,"], "comma-separated"),
    (["compare", "--suites", "standard,nope"], "unknown suite"),
    (["compare", "--episodes", "0"], "episodes"),
    (["reproduce", "--dt", "0"], "dt"),
    (["reproduce", "--dt", "-0.01"], "dt"),
    (["reproduce", "--seed", "-5"], "--seed"),
    (["reproduce", "--seeds", "0"], "--seeds"),
    (["estimators", "--seeds", "0"], "seeds"),
    (["reproduce", "--dt", "1e-320"], "'dt' = 1e-320 is out of range"),  # was an OverflowError
    (["reproduce", "--dt", "1e-5"], "'dt' = 1e-05 is out of range"),  # ran for minutes, silent
    (["evaluate", "--agent", "na\nive", "--suite", "standard"], "unknown agent 'na\\nive'"),
    (["compare", "--agents", "naive", "--suites", "stan\ndard"], "unknown suite"),
]
ARGPARSE_CASES = [
    ["evaluate", "--policy", "naive"],  # missing --suite
    ["evaluate", "--policy", "naive", "--suite", "standard", "--episodes", "many"],
    ["evaluate", "--policy", "naive", "--suite", "standard", "--bogus"],
    ["reproduce", "--danger-radius", "huge"],
    ["frobnicate"],
]


def _one_line_error(capsys):
    err = capsys.readouterr().err.strip()
    assert err and "Traceback" not in err
    return err


@pytest.mark.parametrize("args, message", CLI_CASES)
def test_cli_bad_values_exit_2_with_one_line(args, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*args, "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists() or not any(out.iterdir())  # nothing written


@pytest.mark.parametrize("args", ARGPARSE_CASES)
def test_cli_bad_flags_exit_2(args, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*args, "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    assert "error:" in _one_line_error(capsys)


def test_cli_unwritable_output(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    args = ["evaluate", "--policy", "naive", "--suite", "standard", "--episodes", "1"]
    assert main([*args, "--out", str(blocker / "sub")]) == 2
    assert len(_one_line_error(capsys).splitlines()) == 1
    assert blocker.read_text() == "not a folder"  # nothing already written is lost


def test_malformed_hyperparameter_yaml_is_one_line(tmp_path, capsys):
    config = tmp_path / "bad.yaml"
    config.write_text("a: [1, 2\n")
    assert (
        main(["train", "--algo", "ppo", "--config", str(config), "--out", str(tmp_path / "o")]) == 2
    )
    err = _one_line_error(capsys)
    assert len(err.splitlines()) == 1 and "malformed YAML" in err and "line 2" in err, err


def test_bench_output_that_is_a_folder_fails_before_timing(tmp_path, capsys):
    args = ["bench", "--quick", "--repeats", "1", "--sections", "1"]
    assert main([*args, "--out", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert "is a directory" in captured.err and len(captured.err.strip().splitlines()) == 1
    assert captured.out == "" and not any(tmp_path.iterdir())


def test_bench_unwritable_output_fails_before_timing(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    args = ["bench", "--quick", "--repeats", "1", "--sections", "1"]
    assert main([*args, "--out", str(blocker / "bench.json")]) == 2
    captured = capsys.readouterr()
    assert "is not a directory" in captured.err and len(captured.err.strip().splitlines()) == 1
    assert "Single env" not in captured.out  # no section ran
    assert blocker.read_text() == "not a folder"


SCRIPT_CASES = [
    (["estimator_noise_study.py", "--seeds", "0"], "--seeds"),
    (["estimator_noise_study.py", "--rates", "0"], "--rates"),
    (["estimator_noise_study.py", "--noise", "1.5"], "--noise"),
    (["estimator_noise_study.py", "--out", "{tmp}"], "is a directory"),
    (["sec4_policies.py", "--episodes", "0"], "episodes"),
    (["benchmark_speed.py", "--out", "{tmp}"], "is a directory"),
    (["train.py", "--algo", "ppo", "--timesteps", "0", "--out", "{tmp}/run"], "timesteps"),
]


def _run_script(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPTS / script), *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize("args, message", SCRIPT_CASES)
def test_scripts_bad_values_exit_2_with_one_line(args, message, tmp_path):
    script, *rest = args
    done = _run_script(script, *(a.format(tmp=tmp_path) for a in rest))
    err = done.stderr.strip()
    assert done.returncode == 2 and "Traceback" not in err, err
    assert len(err.splitlines()) == 1 and message in err, err
    assert done.stdout == "" and not any(tmp_path.iterdir())  # nothing printed or written


def test_script_unwritable_output_fails_before_the_study(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    done = _run_script("estimator_noise_study.py", "--out", str(blocker / "study.json"))
    assert done.returncode == 2 and "is not a directory" in done.stderr
    assert done.stdout == "" and blocker.read_text() == "not a folder"


CONFIG_CASES = [
    ({"camera": {"sensor_range": 0}}, "out of range"),
    ({"camera": {"fov_deg": 400}}, "out of range"),
    ({"dt": -1}, "out of range"),
    ({"dt": [0.05]}, "must be a number"),
    ({"task": {"l_min": 2.5}}, "l_min must not exceed"),
    ({"camera": {"sensor_range": 0.9}}, "sensor_range must exceed"),
    ({"robot": {"nominal_speed": 5.0}}, "nominal_speed"),
    ({"scenario": {"radius_min": 3.0}}, "radius_min must not exceed"),
    ({"reward": {"collision": -1}}, "out of range"),
    ({"camera": {"dropout": {"kind": "sometimes"}}}, "one of"),
    ({"observation": {"preview_points": 0}}, "out of range"),
    ({"unknown_section": {}}, "unknown config key"),
]


@pytest.mark.parametrize("overrides, message", CONFIG_CASES)
def test_config_errors(overrides, message):
    with pytest.raises(ConfigError, match=message) as exc:
        make_config(overrides)
    assert "\n" not in str(exc.value)


def test_yaml_file_errors(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert load_config(empty) == make_config()  # an empty preset is the defaults
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path)  # a folder, not a file
    tabs = tmp_path / "tabs.yaml"
    tabs.write_text("camera:\n\tfov_deg: 60\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_config(tabs)


def _model_dir(tmp_path, corrupt: str):
    """A copy of a shipped model's run folder with one file damaged."""
    import shutil

    from baselines.agents.learned.loading import MODELS_DIR

    folder = tmp_path / f"model-{corrupt}"
    shutil.copytree(MODELS_DIR / "ppo", folder)
    if corrupt == "missing":
        (folder / "model.zip").unlink()
    elif corrupt == "truncated":
        data = (folder / "model.zip").read_bytes()
        (folder / "model.zip").write_bytes(data[: len(data) // 3])
    elif corrupt == "wrong-env":
        run = re.sub(r"VisionAvoid-v\d+", "Pendulum-v1", (folder / "run.json").read_text())
        (folder / "run.json").write_text(run)
    return folder


@pytest.mark.parametrize("corrupt, message", [("missing", "no model.zip"), ("truncated", "cannot load"),
                                              ("wrong-env", "Pendulum-v1")])  # fmt: skip
def test_bad_model_files_give_one_line(corrupt, message, tmp_path, capsys):
    folder = _model_dir(tmp_path, corrupt)
    args = ["evaluate", "--policy", str(folder), "--suite", "standard", "--episodes", "1"]
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    err = _one_line_error(capsys).splitlines()[-1]  # after the progress bar, if any
    assert err.startswith("vision-avoid evaluate: error:") and message in err, err
    assert not (tmp_path / "out" / "summary.json").exists()


def test_bad_training_algorithm(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["train", "--algo", "a2c", "--out", str(tmp_path / "run")])
    assert exc.value.code == 2 and "invalid choice" in _one_line_error(capsys)


@pytest.mark.parametrize("action", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, 1.0]])
def test_non_finite_actions_raise_and_leave_the_state(action):
    env = VisionAvoidEnv()
    env.reset(seed=0)
    before = env.get_state()
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array(action, dtype=np.float32))
    after = VisionAvoidEnv()
    after.set_state(before)
    assert (after.pose, after.time) == (env.pose, env.time)


def test_a_missing_rl_extra_module_is_one_line_with_the_install_command(capsys):
    from baselines.commands.cli import run_reporting_errors

    def needs_sb3():
        raise ModuleNotFoundError("No module named 'stable_baselines3'", name="stable_baselines3")

    assert run_reporting_errors("vision-avoid train", needs_sb3) == 2
    err = _one_line_error(capsys)
    assert "stable_baselines3" in err and "pip install 'vision-avoid-env[rl]'" in err

    def needs_other():
        raise ModuleNotFoundError("No module named 'nope'", name="nope")

    with pytest.raises(ModuleNotFoundError):  # not the extra's: a real bug, not bad input
        run_reporting_errors("vision-avoid train", needs_other)


def test_compare_leaves_learned_agents_out_without_the_rl_extra(monkeypatch):
    from baselines.commands import compare as compare_cmd

    with_rl = compare_cmd.default_agents()
    monkeypatch.setattr(compare_cmd, "rl_extra_installed", lambda: False)
    without = compare_cmd.default_agents()
    learned = set(with_rl) - set(without)  # each shipped model by its training seeds
    assert all("training_seed" in AGENTS[name].kwargs for name in learned)
    assert {AGENTS[name].kwargs["name"] for name in learned} == set(SHIPPED_MODELS)
    assert "reference" in without and "ekf" in without


def test_a_plain_value_error_is_a_bug_with_its_traceback(capsys):
    """Only the project's error types are bad input; a ValueError from a bug keeps its traceback."""
    from baselines.commands.cli import BUG_NOTICE, run_reporting_errors

    def buggy():
        raise ValueError("an internal inconsistency")

    with pytest.raises(ValueError, match="internal inconsistency"):
        run_reporting_errors("vision-avoid evaluate", buggy)
    assert BUG_NOTICE in capsys.readouterr().err


@pytest.mark.parametrize("error", ["UsageError", "FileError", "ConfigError"])
def test_the_projects_error_types_are_one_line_exit_2(error, capsys):
    from baselines import errors
    from baselines.commands.cli import run_reporting_errors

    def bad_input():
        raise getattr(errors, error)("you asked for something impossible")

    assert run_reporting_errors("vision-avoid evaluate", bad_input) == 2
    err = _one_line_error(capsys)
    assert err == "vision-avoid evaluate: error: you asked for something impossible"


# ---------------------------------------------------------------------------- issue 16's tracebacks
def _cli_error(capsys) -> str:
    """The one error line (after a progress bar, if any)."""
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err, err
    line = err.splitlines()[-1]
    assert ": error: " in line, err
    return line


def test_empty_out_is_refused(capsys):
    assert main(["evaluate", "--agent", "naive", "--suite", "standard", "--out", ""]) == 2
    assert "must not be empty" in _cli_error(capsys)
    for command in (["bench", "--quick"], ["reproduce"]):
        with pytest.raises(SystemExit) as exc:
            main([*command, "--out", ""])
        assert exc.value.code == 2 and "--out: must not be empty" in _one_line_error(capsys)


@pytest.mark.parametrize("blocker", [".episodes", "trajectories"])
def test_a_file_where_a_result_folder_goes_is_one_line(tmp_path, capsys, blocker):
    out = tmp_path / "out"
    out.mkdir()
    (out / blocker).write_text("in the way")
    args = ["evaluate", "--agent", "naive", "--suite", "standard", "--episodes", "1"]
    assert main([*args, "--save-trajectories", "--out", str(out)]) == 2
    assert f"'{out / blocker}' exists and is not a directory" in _cli_error(capsys)
    assert (out / blocker).read_text() == "in the way"


def test_a_name_too_long_is_one_line(tmp_path, capsys):
    args = ["evaluate", "--agent", "naive", "--suite", "standard", "--episodes", "1"]
    assert main([*args, "--out", str(tmp_path / ("x" * 300))]) == 2
    assert "File name too long" in _cli_error(capsys)
    assert main(["bench", "--quick", "--out", str(tmp_path / ("x" * 300))]) == 2
    assert "File name too long" in _cli_error(capsys)


def test_stdout_to_a_full_device_is_one_line():
    """A command's output to /dev/full fails at the final flush: one line, not 'Exception ignored'."""
    code = (
        "import sys; from baselines.commands.cli import run_reporting_errors; "
        "sys.exit(run_reporting_errors('vision-avoid x', lambda: print('a result')))"
    )
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-c", code], stdout=full, stderr=subprocess.PIPE, text=True
        )
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == "vision-avoid x: error: cannot write: No space left on device"


def test_workers_that_cannot_start_are_one_line(monkeypatch, tmp_path, capsys):
    import baselines.harness.backends as backends

    def read_only_shm(*args, **kwargs):  # what a read-only /dev/shm gives the pool
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(backends, "ProcessPoolExecutor", read_only_shm)
    args = ["evaluate", "--agent", "naive", "--suite", "standard", "--episodes", "2"]
    assert main([*args, "--workers", "2", "--out", str(tmp_path / "o")]) == 2
    assert "cannot start worker processes (Read-only file system)" in _cli_error(capsys)


def test_a_bad_matplotlib_backend_falls_back_to_agg_with_one_line():
    env = {**os.environ, "MPLBACKEND": "nonsense"}
    done = subprocess.run([sys.executable, "-m", "baselines.commands.cli", "--help"], env=env,
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0 and "usage: vision-avoid" in done.stdout
    assert done.stderr.strip().splitlines() == [
        "warning: MPLBACKEND 'nonsense' is not a matplotlib backend; using Agg"
    ]


def test_a_huge_value_in_a_message_is_cut(capsys):
    from baselines.commands.cli import MESSAGE_LIMIT, run_reporting_errors

    def huge():
        raise UsageError("bad value " + "x" * 10**6 + "\nsecond line")

    assert run_reporting_errors("vision-avoid x", huge) == 2
    err = capsys.readouterr().err
    assert len(err) < MESSAGE_LIMIT + 100 and err.count("\n") == 1 and "characters ...]" in err


def _record_dir(tmp_path, change):
    import json
    import shutil

    from baselines.agents.learned.loading import MODELS_DIR

    folder = tmp_path / "model"
    shutil.copytree(MODELS_DIR / "ppo", folder)
    run = json.loads((folder / "run.json").read_text())
    (folder / "run.json").write_text(json.dumps(change(run)))
    return folder


@pytest.mark.parametrize(
    "change, message",
    [(lambda r: {**r, "hyperparams": [1, 2]}, "is not a training record"),
     (lambda r: {**r, "algo": "a2c"}, "unknown algorithm 'a2c'"),
     (lambda r: [r], "is not a training record")],
)  # fmt: skip
def test_a_damaged_run_record_of_a_model_is_one_line(tmp_path, capsys, change, message):
    pytest.importorskip("stable_baselines3")
    folder = _record_dir(tmp_path, change)
    args = ["evaluate", "--agent", str(folder), "--suite", "standard", "--episodes", "1"]
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    assert message in _cli_error(capsys)


TRAIN_ENTRY = {"n_timesteps": 256, "policy": "MultiInputPolicy", "n_steps": 64, "batch_size": 64}


@pytest.mark.parametrize(
    "entry, message",
    [({"n_timesteps": float("inf")}, "n_timesteps must be a finite number"),
     ({"n_timesteps": float("nan")}, "n_timesteps must be a finite number"),
     ({"batch_size": 0}, "batch_size must be an integer >= 1, got 0"),
     ({"n_epochs": -3}, "n_epochs must be an integer >= 1, got -3"),
     ({"policy_kwargs": "dict(net_arch=[10**9])"}, "unsupported expression"),
     ({"policy_kwargs": "dict(net_arch=[1000000000])"}, "exceeds 4096 units"),
     ({"policy_kwargs": "dict(net_arch=[8] * 1000)"}, "unsupported expression"),
     ({"env_kwargs": {"dt": 1e-300}}, "'dt' = 1e-300 is out of range"),
     ({"env_kwargs": {"camera": {"bogus": 1}}}, "unknown config key 'camera.bogus'")],
)  # fmt: skip
def test_bad_hyperparameters_are_one_line(tmp_path, capsys, entry, message):
    pytest.importorskip("stable_baselines3")
    import yaml

    config = tmp_path / "hp.yaml"
    config.write_text(yaml.safe_dump({"VisionAvoid-v1": {**TRAIN_ENTRY, **entry}}))
    args = ["train", "--algo", "ppo", "--config", str(config), "--no-progress", "--vec-env"]
    assert main([*args, "subproc", "--out", str(tmp_path / "run")]) == 2
    line = _cli_error(capsys)
    assert message in line and len(line) < 400, line


def test_an_unregistered_env_id_is_one_line(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    import yaml

    config = tmp_path / "hp.yaml"
    config.write_text(yaml.safe_dump({"Nope-v9": TRAIN_ENTRY}))
    args = ["train", "--algo", "ppo", "--config", str(config), "--env", "Nope-v9"]
    assert main([*args, "--out", str(tmp_path / "run")]) == 2
    assert "env 'Nope-v9'" in _cli_error(capsys)


@pytest.mark.parametrize("damage", ["truncated vecnormalize", "run.json list"])
def test_resume_of_a_damaged_training_is_one_line(tmp_path, capsys, damage):
    pytest.importorskip("stable_baselines3")
    import yaml

    entry = {**TRAIN_ENTRY, "n_timesteps": 512, "normalize": True, "n_envs": 2,
             "policy_kwargs": "dict(net_arch=[8])",
             "env_kwargs": {"task": {"time_limit_factor": 0.05}}}  # fmt: skip
    config = tmp_path / "hp.yaml"
    config.write_text(yaml.safe_dump({"VisionAvoid-v1": entry}))
    out = tmp_path / "run"
    args = ["train", "--algo", "ppo", "--config", str(config), "--checkpoint-freq", "128"]
    args += ["--eval-freq", "0", "--no-progress", "--out", str(out)]
    assert main(args) == 0
    (out / "manifest.json").unlink()
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps({**record, "status": "interrupted"}))
    if damage == "truncated vecnormalize":
        stats = sorted((out / "checkpoints").glob("rl_model_vecnormalize_*_steps.pkl"))[-1]
        stats.write_bytes(stats.read_bytes()[:40])
        message = "cannot load checkpoint file"
    else:
        (out / "run.json").write_text("[1, 2]")
        message = "holds a list, not an object"
    capsys.readouterr()
    assert main([*args, "--resume"]) == 2
    assert message in _cli_error(capsys)
