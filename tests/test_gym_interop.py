"""What Gymnasium's own tools expect of the envs: comparable reset infos (``Path.__eq__``), forked
vector envs that a render does not keep alive, and ``vision-avoid --version``."""

import importlib.metadata
import os
import signal
import subprocess
import sys
import textwrap

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import data_equivalence

import vision_avoid_env  # noqa: F401  (registers the ids)
from baselines.commands import cli
from vision_avoid_env import ENV_IDS, Path


def test_paths_are_equal_when_their_tables_are():
    a = Path.from_waypoints([(0.0, 0.0, 0.0), (10.0, 2.0, 0.3)])
    b = Path.from_waypoints([(0.0, 0.0, 0.0), (10.0, 2.0, 0.3)])
    assert a == b and a is not b
    assert a != Path.from_waypoints([(0.0, 0.0, 0.0), (10.0, 2.0, 0.2)])
    assert a != Path.from_waypoints([(0.0, 0.0, 0.0), (10.0, 2.0, 0.3)], ds=0.1)
    kappa = a.kappa.copy()
    kappa[-1] += 1e-12
    assert a != Path(a.x, a.y, a.psi, kappa, a.ds)
    assert a != "a path"
    with pytest.raises(TypeError, match="unhashable"):
        hash(a)


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_reset_infos_of_identically_seeded_envs_are_data_equivalent(env_id):
    first, second = gym.make(env_id), gym.make(env_id)
    obs_1, info_1 = first.reset(seed=3)
    obs_2, info_2 = second.reset(seed=3)
    assert isinstance(info_1["path"], Path)
    assert data_equivalence(obs_1, obs_2)
    assert data_equivalence(info_1, info_2)
    if env_id == "VisionAvoid-v1":  # procedural: another seed draws another path
        _, info_3 = second.reset(seed=4)
        assert not data_equivalence(info_1["path"], info_3["path"])


def test_forked_async_workers_die_on_terminate_after_a_render():
    """pygame's SDL installs SIGTERM handlers in the process that renders; workers forked from it
    would inherit them and survive ``close(terminate=True)``. Run in a subprocess with a timeout,
    so that a hang fails the test instead of blocking the run; without the variable that an earlier
    render in this process may have set, so that the renderer itself must set it."""
    env = {k: v for k, v in os.environ.items() if k != "SDL_NO_SIGNAL_HANDLERS"}
    script = textwrap.dedent(
        """
        import time
        import gymnasium as gym
        import vision_avoid_env

        def make():
            return gym.make("VisionAvoid-v1", render_mode="rgb_array")

        env = make()
        env.reset(seed=0)
        assert env.render().ndim == 3
        vec = gym.vector.AsyncVectorEnv([make, make], context="fork")
        vec.reset(seed=0)
        vec.step(vec.action_space.sample())
        start = time.monotonic()
        vec.close(terminate=True)
        print(time.monotonic() - start, *(p.exitcode for p in vec.processes))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr[-2000:]
    seconds, *exit_codes = done.stdout.split()
    assert float(seconds) < 5.0
    assert exit_codes == [str(-signal.SIGTERM)] * 2, done.stderr[-2000:]


def test_version_prints_the_installed_distribution_version(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    version = importlib.metadata.version(cli.DISTRIBUTION)
    assert capsys.readouterr().out.strip() == f"vision-avoid {version}"
