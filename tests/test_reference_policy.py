"""The reference agent end to end: Sec. IV behaviour, the bound R_d_hat >= R_d, procedural episodes."""

import gymnasium as gym
import numpy as np
import pytest

import vision_avoid_env  # noqa: F401
from baselines.policy import make_policy


def run_episode(env_id, policy_name, seed, record=None, **env_kwargs):
    """Run one episode; ``record(policy, info)`` is called after every step."""
    env = gym.make(env_id, **env_kwargs)
    policy = make_policy(policy_name, env.unwrapped.config)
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
    policy, info, path, xs = run_episode("VisionAvoidPaper-v0", "reference", seed)
    assert info["is_success"] and not info["collision"]
    events = policy.diagnostics()["events"]
    kinds = [e["kind"] for e in events]
    assert kinds.count("revert") >= 2, kinds  # one revert per obstacle
    reverts = [e["t"] for e in events if e["kind"] == "revert"]
    deforms = [e["t"] for e in events if e["kind"] == "deform"]
    assert deforms[0] < reverts[0] < [t for t in deforms if t > reverts[0]][0] < reverts[1]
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
            "VisionAvoid-v0",
            f"reference-{danger_radius}",
            1000 + seed,
            record=record,
            scenario={"n_obstacles_max": 1},
            task={"time_limit_factor": 0.6},
        )
    assert checked > 5_000 and not violations


def test_procedural_episodes_succeed():
    outcomes = [run_episode("VisionAvoid-v0", "reference", seed)[1] for seed in range(10)]
    assert sum(i["is_success"] for i in outcomes) >= 9
    assert not any(i["collision"] for i in outcomes)
