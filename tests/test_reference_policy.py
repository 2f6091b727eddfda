"""The reference agent end to end: Sec. IV behaviour, the bound R_d_hat >= R_d, procedural episodes."""

import gymnasium as gym
import numpy as np
import pytest

import vision_avoid_env  # noqa: F401
from baselines.agents.reference.agent import FastEstimatorBeliefs, default_gains
from baselines.agents.reference.planner import Belief
from baselines.agents.registry import make_agent
from vision_avoid_env.camera import true_angles
from vision_avoid_env.config import EnvConfig


def run_episode(env_id, policy_name, seed, record=None, **env_kwargs):
    """Run one episode; ``record(policy, info)`` is called after every step."""
    env = gym.make(env_id, **env_kwargs)
    policy = make_agent(policy_name, env.unwrapped.config)
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    path = info["path"]
    xs = []
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        xs.append(info["privileged"]["pose"][:2])
        if record is not None:
            record(policy, info)
        if terminated or truncated:
            return policy, info, path, np.array(xs)


@pytest.mark.parametrize("seed", range(20))
def test_sec4_no_collision_deviates_and_returns(seed):
    policy, info, path, xs = run_episode("VisionAvoidPaper-v1", "reference", seed)
    assert info["is_success"] and not info["collision"]
    events = policy.diagnostics()["events"]
    kinds = [e["kind"] for e in events]
    assert kinds.count("revert") >= 2, kinds  # one revert per obstacle
    reverts = [e["t"] for e in events if e["kind"] == "revert"]
    deforms = [e["t"] for e in events if e["kind"] == "deform"]
    assert deforms[0] < reverts[0] < [t for t in deforms if t > reverts[0]][0] < reverts[1]
    # Event-driven re-planning: at most three deformations per obstacle (the Sec. IV obstacles are
    # passed one after the other: the first revert separates them).
    per_obstacle = [sum(t < reverts[0] for t in deforms), sum(t > reverts[0] for t in deforms)]
    assert max(per_obstacle) <= 3, per_obstacle
    # The executed path leaves the original near each obstacle and is back on it at the end.
    offsets = np.array([abs(path.project(x, y).cross_track) for x, y in xs])
    for cx, _ in ((8.0, 1.0), (20.0, 2.5)):
        near = np.abs(xs[:, 0] - cx) < 1.0
        assert offsets[near].max() > 1.0
    assert offsets[-20:].max() < 0.1


@pytest.mark.parametrize("danger_radius", ["paper", "guaranteed_min"])
def test_danger_radius_bounds_the_true_one_at_every_step(danger_radius):
    violations, checked = [], 0

    def record(policy, info):
        nonlocal checked
        est = policy.diagnostics()["estimates"]
        slots = info["privileged"]["slot_obstacle"]
        for slot in np.flatnonzero((slots >= 0) & est["valid"]):
            checked += 1
            if est["r_d_hat"][slot] < info["privileged"]["danger_radii"][slots[slot]]:
                violations.append((slot, est["r_d_hat"][slot]))

    for seed in range(100):
        run_episode(
            "VisionAvoid-v1",
            f"reference-{danger_radius}",
            1000 + seed,
            record=record,
            scenario={"n_obstacles_max": 1},
            task={"time_limit_factor": 0.6},
        )
    assert checked > 5_000 and not violations


def test_procedural_episodes_succeed():
    outcomes = [run_episode("VisionAvoid-v1", "reference", seed)[1] for seed in range(10)]
    assert sum(i["is_success"] for i in outcomes) >= 9
    assert not any(i["collision"] for i in outcomes)


def test_belief_layer_slot_bookkeeping():
    """Fresh tracks (binding, reassignment), released beliefs, and estimators advanced only while
    their slot is bound."""
    config = EnvConfig()
    n, dt = config.camera.n_slots, config.dt
    layer = FastEstimatorBeliefs(
        config, default_gains(config), "guaranteed_min", 0.2, "fused", 0.25
    )
    layer.reset()

    def frame(k, age, measured=True):
        x = k * dt
        camera = np.zeros((n, 5))
        alpha, beta, _ = true_angles(x, 0.0, 0.0, np.array([[6.0, 1.0]]), np.array([1.0]))
        camera[2] = (1.0 if measured else 0.0), alpha[0], beta[0], 0.0, age
        layer.observe(camera, x, 0.0, 0.0, 1.0, k * dt)
        layer.step(camera, 1.0, 0.0)

    for k in range(10):  # slot 2 bound at k = 0
        frame(k, k * dt)
    assert layer.generation.tolist() == [0, 0, 1, 0, 0, 0, 0, 0]
    assert layer.has_estimate.tolist() == [i == 2 for i in range(n)]
    assert np.isfinite(layer.l_hat[2]) and np.isnan(np.delete(layer.l_hat, 2)).all()
    assert layer.tracks[2].age == pytest.approx(10 * dt)
    assert all(layer.tracks[i].age == 0.0 for i in range(n) if i != 2)  # never advanced
    frame(10, 10 * dt, measured=False)  # lost for a frame: still bound, estimate kept
    assert layer.has_estimate[2] and not layer.released
    centre = layer.centre[2].copy()
    frame(11, 0.0)  # the track age drops: the slot was reassigned
    assert layer.generation[2] == 2 and list(layer.released) == [(2, 1)]
    np.testing.assert_array_equal(layer.released[(2, 1)].centre, centre)
    assert layer.tracks[2].age == pytest.approx(dt)  # restarted
    layer.observe(np.zeros((n, 5)), 12 * dt, 0.0, 0.0, 1.0, 12 * dt)  # released
    assert not layer.has_estimate.any() and np.isnan(layer.l_hat).all()
    assert set(layer.released) == {(2, 1), (2, 2)}
    ready = np.ones(n, dtype=bool)
    assert set(layer.beliefs(ready)) == {(2, 1), (2, 2)}


def test_a_track_sees_a_remembered_obstacle_from_the_pose_it_was_measured_at():
    """While a slot's measurement drops out its last one stands for the track; whether that
    measurement sees a remembered obstacle again is judged from the pose it was taken at, not
    from the robot's pose now (it has turned since)."""
    config = EnvConfig()
    n, dt = config.camera.n_slots, config.dt
    layer = FastEstimatorBeliefs(
        config, default_gains(config), "guaranteed_min", 0.2, "fused", 0.25
    )
    layer.reset()
    centre, ready = np.array([[4.0, 0.5]]), np.ones(n, dtype=bool)

    def frame(k, psi, measured):
        camera = np.zeros((n, 5))
        alpha, beta, _ = true_angles(0.0, 0.0, psi, centre, np.array([1.0]))
        camera[0] = (1.0 if measured else 0.0), alpha[0], beta[0], 0.0, k * dt
        layer.observe(camera, 0.0, 0.0, psi, 1.0, k * dt)
        layer.step(camera, 1.0, 0.0)
        return layer.beliefs(ready)

    for k in range(5):
        frame(k, 0.0, measured=True)
    track = (0, int(layer.generation[0]))
    assert track in frame(5, 0.0, measured=True)  # nothing remembered yet: planned on
    layer.released["remembered"] = Belief(centre[0].copy(), 1.5, False, 0.0)
    assert track not in frame(6, 0.0, measured=True)  # the remembered belief stands for it
    assert track not in frame(7, 0.6, measured=False)  # dropped out, the robot turned
