"""The compiled core: kernels are numba-compiled, and the env runs the same as plain Python."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from vision_avoid_env.core import episode

ROOT = Path(__file__).resolve().parents[1]
#: The tests that must pass with the kernels run as plain Python (the fixture on every 10th
#: episode: plain Python is about 20x slower).
PLAIN_PYTHON_TESTS = (
    "tests/test_core_fixture.py",
    "tests/test_vector_env.py",
    "tests/test_env.py",
    "tests/test_camera.py",
    "tests/test_tracks.py",
    "tests/test_paths.py",
)


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="the JIT is off here")
def test_the_step_is_a_compiled_kernel():
    from numba.core.registry import CPUDispatcher

    assert isinstance(episode.step_episodes, CPUDispatcher)
    assert isinstance(episode.camera_frames, CPUDispatcher)


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="runs itself that way")
def test_env_tests_pass_as_plain_python():
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "CORE_FIXTURE_EVERY": "10"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    check = "from vision_avoid_env.core import episode; print(type(episode.step_episodes).__name__)"
    kind = subprocess.run(
        [sys.executable, "-c", check], env=env, capture_output=True, text=True, check=True
    )
    assert kind.stdout.strip() == "function"  # really plain Python
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *PLAIN_PYTHON_TESTS],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert " passed" in result.stdout and "failed" not in result.stdout
