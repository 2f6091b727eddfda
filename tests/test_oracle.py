"""The privileged oracle: reads only ``info["privileged"]``, believes the truth in range, avoids."""

import gymnasium as gym
import numpy as np
import pytest

import vision_avoid_env  # noqa: F401
from baselines.agents.oracle import OracleAgent
from baselines.agents.registry import AGENTS, available_agents, make_agent


def run(seed, env_id="VisionAvoidPaper-v1", blind=False, record=None):
    """One oracle episode; ``blind`` replaces the camera observation by zeros before every act."""
    env = gym.make(env_id)
    policy = make_agent("oracle", env.unwrapped.config)
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    actions, costs = [], []
    while True:
        if blind:
            obs = {**obs, "camera": np.zeros_like(obs["camera"])}
        action = policy.act(obs)
        if record is not None:
            record(policy, info)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        policy.observe_info(info)
        costs.append(info["cost"])
        if terminated or truncated:
            return policy, info, np.array(actions), np.array(costs)


def test_registered_as_privileged():
    config = gym.make("VisionAvoidPaper-v1").unwrapped.config
    assert isinstance(make_agent("oracle", config), OracleAgent)
    assert AGENTS["oracle"].privileged and "PRIVILEGED" in available_agents()["oracle"]
    builtin = [n for n in AGENTS if not n.startswith("test-")]  # other tests register some
    assert {n for n in builtin if AGENTS[n].privileged} == {"oracle"}


@pytest.mark.parametrize("seed", range(3))
def test_avoids_the_sec4_obstacles_without_entering_a_danger_zone(seed):
    policy, info, _, costs = run(seed)
    assert info["is_success"] and not info["collision"]
    assert costs.sum() == 0.0  # never inside a true danger zone L + d (L = 2.5 > L_max included)
    kinds = [e["kind"] for e in policy.diagnostics()["events"]]
    assert kinds.count("deform") >= 2 and kinds.count("revert") >= 2


def test_reads_no_camera_only_privileged_info():
    _, _, actions, _ = run(0)
    _, _, blind_actions, _ = run(0, blind=True)
    np.testing.assert_array_equal(actions, blind_actions)


def test_beliefs_are_the_true_discs_in_range_and_diagnostics_the_truth():
    checked = []

    def record(policy, info):
        priv = info["privileged"]
        beliefs = policy.estimates.beliefs(np.ones(8, dtype=bool))
        in_range = set(np.flatnonzero(priv["range"] <= 5.0).tolist())
        assert set(beliefs) == in_range
        for i, b in beliefs.items():
            np.testing.assert_array_equal(b.centre, priv["centres"][i])
            assert b.r_d == priv["radii"][i] + 1.0  # R_d = L + d
        est = policy.diagnostics()["estimates"]
        slots = priv["slot_obstacle"]
        np.testing.assert_array_equal(est["valid"], slots >= 0)
        for j in np.flatnonzero(slots >= 0):
            assert est["l_hat"][j] == priv["radii"][slots[j]]
            assert est["z_hat"][j] == priv["range"][slots[j]]
            checked.append(j)

    run(1, env_id="VisionAvoid-v1", record=record)
    assert len(checked) > 50


def test_refuses_to_act_on_stale_truth():
    env = gym.make("VisionAvoidPaper-v1")
    policy = make_agent("oracle", env.unwrapped.config)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info)
    obs, *_ = env.step(policy.act(obs))
    with pytest.raises(RuntimeError, match="observe_info"):
        policy.act(obs)
