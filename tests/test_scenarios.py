"""Scenarios: the paper's Sec. IV example and the procedural generator's invariants."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vision_avoid_env.config import make_config
from vision_avoid_env.scenarios import Scenario, paper_scenario, procedural_scenario


def test_paper_scenario_as_written():
    sc = paper_scenario(l_max=2.0)
    np.testing.assert_array_equal(sc.centres, [[8.0, 1.0], [20.0, 2.5]])
    np.testing.assert_array_equal(sc.radii, [1.0, 2.5])
    assert sc.oversize == (1,)  # L2 = 2.5 > L_max = 2, flagged, not clipped
    for (cx, cy), radius in zip(sc.centres, sc.radii):
        assert (
            np.min(np.hypot(sc.path.x - cx, sc.path.y - cy)) < radius + 1.0
        )  # crosses the danger zone
    assert (sc.path.start.x, sc.path.start.y, sc.path.end.x, sc.path.end.y) == pytest.approx(
        (0, 0, 32, 3)
    )


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_max=st.integers(1, 8),
    radius_max=st.floats(0.6, 2.0),
    d=st.floats(0.3, 1.5),
)
def test_generator_invariants(seed, n_max, radius_max, d):
    cfg = make_config(
        scenario={
            "n_obstacles_min": 1,
            "n_obstacles_max": n_max,
            "radius_min": 0.5,
            "radius_max": radius_max,
        },
        task={"safety_distance": d},
    )
    sc = procedural_scenario(np.random.default_rng(seed), cfg.scenario, cfg.task, cfg.robot.radius)
    c, r = sc.centres, sc.radii
    r_d = r + d
    assert 1 <= len(r) <= n_max
    dist = np.hypot(*(c[:, None] - c[None]).transpose(2, 0, 1))
    np.fill_diagonal(dist, np.inf)
    assert np.all(
        dist >= r_d[:, None] + r_d[None, :] + cfg.scenario.gap
    )  # danger zones do not overlap
    for end in (sc.path.start, sc.path.end):
        assert np.all(np.hypot(c[:, 0] - end.x, c[:, 1] - end.y) > r_d)  # start and goal clear
    gaps = np.hypot(sc.path.x[None] - c[:, :1], sc.path.y[None] - c[:, 1:]).min(axis=1)
    assert np.all(gaps < r_d)  # the undeformed path crosses every danger zone
    sc.validate(cfg.robot.radius, cfg.task.goal_tolerance)


def test_generator_is_deterministic():
    cfg = make_config()
    a = procedural_scenario(np.random.default_rng(7), cfg.scenario, cfg.task, 0.25)
    b = procedural_scenario(np.random.default_rng(7), cfg.scenario, cfg.task, 0.25)
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.path.x, b.path.x)


def test_oversize_obstacles_are_drawn_and_flagged():
    cfg = make_config(
        scenario={"oversize_probability": 1.0, "n_obstacles_min": 2, "n_obstacles_max": 2}
    )
    sc = procedural_scenario(np.random.default_rng(3), cfg.scenario, cfg.task, 0.25)
    assert np.all(sc.radii > cfg.task.l_max) and sc.oversize == (0, 1)


def test_validate_rejects_bad_layouts():
    path = paper_scenario().path
    with pytest.raises(ValueError, match="overlap"):
        Scenario(path, np.array([[8.0, 1.0], [9.0, 1.0]]), np.array([1.0, 1.0])).validate(0.25, 0.5)
    with pytest.raises(ValueError, match="start on an obstacle"):
        Scenario(path, np.array([[0.5, 0.0]]), np.array([1.0])).validate(0.25, 0.5)
    with pytest.raises(ValueError, match="positive"):
        Scenario(path, np.array([[8.0, 1.0]]), np.array([-1.0])).validate(0.25, 0.5)


def test_procedural_scenarios_of_a_seed_are_those_recorded():
    """The scenario of a seed is part of the ids' version (-v1): 50 seeds recorded by
    ``scripts/record_scenarios.py`` (obstacle count, path length, end pose, obstacles)."""
    from pathlib import Path as FilePath

    recorded = np.load(FilePath(__file__).parent / "fixtures" / "procedural_scenarios.npz")
    cfg = make_config()
    for seed, row in enumerate(recorded["procedural"]):
        sc = procedural_scenario(
            np.random.default_rng(seed), cfg.scenario, cfg.task, cfg.robot.radius
        )
        n = len(sc.radii)
        assert n == row[0], seed
        got = [sc.path.length, sc.path.x[-1], sc.path.y[-1], sc.path.psi[-1]]
        np.testing.assert_allclose(got, row[1:5], rtol=1e-12, atol=1e-12)
        obstacles = row[5:].reshape(4, 3)[:n]
        np.testing.assert_allclose(sc.centres, obstacles[:, :2], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sc.radii, obstacles[:, 2], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("oversize_probability", [0.0, 0.6])
def test_an_episodes_scenario_drawn_when_read_is_the_generators(oversize_probability):
    """The env draws a procedural scenario into its arrays; the scenario object it reports draws
    it again from the generator's state when first read: the same path, obstacles and oversize
    flags as :func:`procedural_scenario` from the same seed, also through pickle and copy
    before it was read."""
    import copy
    import pickle

    import gymnasium as gym

    overrides = {"n_obstacles_max": 6, "oversize_probability": oversize_probability}
    env = gym.make("VisionAvoid-v1", scenario=overrides).unwrapped
    cfg = env.config
    flagged = 0
    for seed in range(8):
        _, info = env.reset(seed=seed)
        drawn = env.scenario
        copies = (pickle.loads(pickle.dumps(drawn)), copy.deepcopy(drawn), drawn)
        eager = procedural_scenario(
            np.random.default_rng(seed), cfg.scenario, cfg.task, cfg.robot.radius
        )
        for sc in copies:
            assert isinstance(sc, Scenario) and sc.name == eager.name == "procedural"
            assert sc.oversize == eager.oversize
            np.testing.assert_array_equal(sc.centres, eager.centres)
            np.testing.assert_array_equal(sc.radii, eager.radii)
            assert sc.path == eager.path and sc.path.length == eager.path.length
        np.testing.assert_array_equal(info["privileged"]["centres"], eager.centres)
        assert info["oversize"] == eager.oversize
        flagged += len(eager.oversize)
    assert (flagged > 0) == (oversize_probability > 0)
