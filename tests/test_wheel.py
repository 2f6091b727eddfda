"""From a built wheel, in a fresh venv and a folder outside the checkout, every command of the
README's shell blocks runs verbatim, and so do its Python examples.

Slow (a venv with torch, SB3 and rl-zoo3; minutes): ``pytest -m slow tests/test_wheel.py``. Each
command runs in README order in one shared folder (so a later command sees what an earlier one
wrote), with ``PYTHONPATH`` unset and only the fresh venv on ``PATH``, under a time limit of
``WHEEL_TEST_LIMIT_S`` seconds (default 300). Left out, each with its reason: commands that need
the checkout itself (:data:`NOT_FROM_A_WHEEL`); commands that run longer than the limit pass only
if the README documents them as long (:data:`LONG`) and they are still running without an error
when the limit stops them (by Ctrl-C).
"""

import ast
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: Each command's time limit (seconds).
LIMIT_S = float(os.environ.get("WHEEL_TEST_LIMIT_S", "300"))
#: Commands (by how they start) not run from the wheel, and why.
NOT_FROM_A_WHEEL = {
    "make ": "runs the checkout's Makefile (a clone's first step, not an installed command)",
    "python scripts/": "runs the checkout's maintainer scripts (scripts/ is not installed)",
}
#: Commands (by how they start) the README documents as long, and where.
LONG = {
    "vision-avoid compare --suites standard,paper --episodes 30": "the demo grid (as make demo)",
    "vision-avoid train --algo ppo --out runs/ppo": "a full run of configs/train/ppo.yaml "
    "(800k timesteps; the file's header gives 9.7 min)",
    "vision-avoid train --algo ppo --config": "a full run of the config named (ppo-hybrid: 1M "
    "timesteps)",
    "python -m rl_zoo3.train --algo ppo": "the same full run under rl-zoo3",
}
SHELL_BLOCK = re.compile(r"```(?:bash|sh|console)\n(.*?)```", re.S)
PYTHON_BLOCK = re.compile(r"```python\n(.*?)```", re.S)
#: A comment right after a statement that documents the error it raises.
DOCUMENTED_ERROR = re.compile(r"#\s*(\w+(?:Error|Exception)): (.*)")


def shell_commands(text: str) -> list[str]:
    """The commands of the README's shell blocks, one per line (``\\`` continuations joined,
    ``$`` prompts dropped, comment lines skipped)."""
    commands = []
    for block in SHELL_BLOCK.findall(text):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.strip().removeprefix("$ ")
            if line and not line.startswith("#"):
                commands.append(line)
    return commands


def python_driver(text: str) -> str:
    """One script running the README's Python blocks in order in one namespace; a statement
    followed by a ``# SomeError: message`` comment must raise that error with that message."""
    steps = []
    for block in PYTHON_BLOCK.findall(text):
        lines = block.splitlines()
        for node in ast.parse(block).body:
            source = "\n".join(lines[node.lineno - 1 : node.end_lineno])
            after = lines[node.end_lineno] if node.end_lineno < len(lines) else ""
            expected = DOCUMENTED_ERROR.match(after.strip())
            steps.append((source, expected.groups() if expected else None))
    return textwrap.dedent(
        f"""
        steps = {steps!r}
        namespace = {{"__name__": "__main__"}}
        for source, expected in steps:
            if expected is None:
                exec(compile(source, "README.md", "exec"), namespace)
                continue
            try:
                exec(compile(source, "README.md", "exec"), namespace)
            except Exception as exc:
                assert type(exc).__name__ == expected[0], (source, exc)
                assert str(exc) == expected[1], (source, str(exc), expected[1])
            else:
                raise AssertionError(f"no {{expected[0]}} from {{source!r}}")
        print("README python examples: ok")
        """
    )


def reason_left_out(command: str) -> str | None:
    return next((why for start, why in NOT_FROM_A_WHEEL.items() if command.startswith(start)), None)


def documented_long(command: str) -> str | None:
    return next((why for start, why in LONG.items() if command.startswith(start)), None)


COMMANDS = shell_commands(README.read_text())


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv with the wheel built from this checkout (extras rl, zoo) and an empty folder
    outside the checkout: (the venv's bin folder, the folder, the env to run commands with)."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"  # the checkout's files, so the build leaves nothing in the checkout
    files = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
        capture_output=True, text=True,
    ).stdout.splitlines()  # fmt: skip
    for name in files:
        if (ROOT / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    pip = [sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "-w", str(tmp / "dist")]
    subprocess.run(pip, check=True, capture_output=True)
    (wheel,) = (tmp / "dist").glob("vision_avoid_env-*.whl")
    subprocess.run(["python3", "-m", "venv", str(tmp / "venv")], check=True)
    bin_dir = tmp / "venv" / "bin"
    for args in (["torch==2.13.0"], [f"{wheel}[rl,zoo]"]):
        subprocess.run([str(bin_dir / "pip"), "install", "--quiet", *args], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}/usr/bin{os.pathsep}/bin"
    work = tmp / "work"
    work.mkdir()
    return bin_dir, work, env


@pytest.mark.slow
def test_the_readme_has_commands_and_examples():
    assert COMMANDS and PYTHON_BLOCK.findall(README.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS)
def test_a_readme_command_runs_verbatim_from_the_wheel(installed, command):
    if reason_left_out(command):
        pytest.skip(reason_left_out(command))
    _, work, env = installed
    proc = subprocess.Popen(
        ["bash", "-c", command], cwd=work, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    try:
        out, err = proc.communicate(timeout=LIMIT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
        assert documented_long(command), f"not done after {LIMIT_S:.0f} s: {err[-2000:]}"
        assert "Traceback" not in err.split("KeyboardInterrupt")[0], err[-2000:]
        return
    assert proc.returncode == 0, f"exit {proc.returncode}:\n{out[-1000:]}\n{err[-3000:]}"


@pytest.mark.slow
def test_the_readme_python_examples_run_from_the_wheel(installed):
    bin_dir, work, env = installed
    script = work / "readme_examples.py"
    script.write_text(python_driver(README.read_text()))
    result = subprocess.run(
        [str(bin_dir / "python"), str(script)], cwd=work, env=env, capture_output=True,
        text=True, timeout=LIMIT_S,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    assert "README python examples: ok" in result.stdout
