"""Tests of baselines.agents.learned.wrappers: frame stacking and the hybrid fast-estimator features."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from baselines.agents.learned.wrappers import (
    ESTIMATE_COLUMNS,
    FrameStack,
    FrameStackTransform,
    HybridEstimates,
    HybridEstimatesTransform,
    make_transforms,
)
from baselines.agents.reference.agent import ReferenceAgent
from vision_avoid_env import make_config
from vision_avoid_env.env import VisionAvoidEnv


def _space():
    return spaces.Dict(
        {
            "a": spaces.Box(-1.0, 1.0, (2,), np.float32),
            "b": spaces.Box(np.float32([0.0]), np.float32([9.0]), dtype=np.float32),
        }
    )


def _obs(k):
    return {"a": np.array([k, -k], np.float32), "b": np.array([10 * k], np.float32)}


def test_frame_stack_picks_frames_stride_apart_oldest_first():
    stack = FrameStackTransform(_space(), n_frames=3, stride=2)
    assert stack.observation_space["a"].shape == (6,)
    np.testing.assert_array_equal(stack.observation_space["b"].high, [9.0, 9.0, 9.0])
    out = stack.reset(_obs(0))
    np.testing.assert_array_equal(out["b"], [0, 0, 0])
    outs = [stack.step(None, _obs(k)) for k in range(1, 6)]
    # History depth (3 - 1) * 2 + 1 = 5, padded with the first frame: frames t-4, t-2, t.
    np.testing.assert_array_equal(outs[0]["b"], [0, 0, 10])
    np.testing.assert_array_equal(outs[2]["b"], [0, 10, 30])
    np.testing.assert_array_equal(outs[4]["b"], [10, 30, 50])
    np.testing.assert_array_equal(outs[4]["a"], [1, -1, 3, -3, 5, -5])


def test_frame_stack_rejects_bad_arguments():
    with pytest.raises(ValueError, match="n_frames"):
        FrameStackTransform(_space(), n_frames=0)
    with pytest.raises(ValueError, match="stride"):
        FrameStackTransform(_space(), stride=1.5)
    with pytest.raises(ValueError, match="Dict"):
        FrameStackTransform(spaces.Box(-1, 1, (2,)))


def test_frame_stack_wrapper_newest_block_is_the_raw_observation():
    env = FrameStack(VisionAvoidEnv(), n_frames=4, stride=5)
    raw = VisionAvoidEnv()
    obs, _ = env.reset(seed=3)
    raw_obs, _ = raw.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(12):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        obs, *_ = env.step(action)
        raw_obs, *_ = raw.step(action)
        assert env.observation_space.contains(obs)
        for key, value in raw_obs.items():
            np.testing.assert_array_equal(obs[key][-value.size :], value)


def _drive_reference(seed, steps):
    """Drive the env with the reference agent; feed the same stream to the hybrid transform."""
    config = make_config()
    env = VisionAvoidEnv(config)
    # The reference agent with the estimator HybridEstimates runs (the plain hold, size fused
    # after 0.25 s): the shipped hybrid models were trained on those inputs.
    agent = ReferenceAgent(config, min_track_age=0.25, known_input=False)
    hybrid = HybridEstimatesTransform(config, env.observation_space)
    obs, info = env.reset(seed=seed)
    agent.reset(obs, info)
    out = hybrid.reset(obs)
    for _ in range(steps):
        action = agent.act(obs)
        yield obs, out, agent.diagnostics()["estimates"], hybrid
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return
        out = hybrid.step(action, obs)


def test_hybrid_estimates_equal_the_reference_agents_estimator():
    """Same estimator, same inputs: the appended table is the reference agent's beliefs."""
    config = make_config()
    size_cap, range_cap = 2.0 * config.task.l_max, 2.0 * config.camera.sensor_range
    seen = 0
    for obs, out, ref, hybrid in _drive_reference(seed=7, steps=500):
        assert hybrid.observation_space.contains(out)
        for key in obs:
            np.testing.assert_array_equal(out[key], obs[key])
        table = out["estimates"].reshape(-1, len(ESTIMATE_COLUMNS)).astype(float)
        valid = ref["valid"]
        np.testing.assert_array_equal(table[:, 0], valid.astype(float))
        assert np.all(table[~valid] == 0.0)
        x, y, psi = (float(u) for u in obs["ego"][:3])
        d = ref["centre_hat"][valid] - (x, y)
        # Robot frame: x ahead, y to the left.
        rel_x = math.cos(psi) * d[:, 0] + math.sin(psi) * d[:, 1]
        rel_y = -math.sin(psi) * d[:, 0] + math.cos(psi) * d[:, 1]
        expected = np.stack(
            (
                np.clip(ref["l_hat"][valid], 0, size_cap),
                np.clip(ref["z_hat"][valid], 0, range_cap),
                np.clip(rel_x, -range_cap, range_cap),
                np.clip(rel_y, -range_cap, range_cap),
            ),
            axis=1,
        )
        # float32 observation; the action's float32 round trip perturbs r by ~1e-7 relative.
        np.testing.assert_allclose(table[valid, 1:], expected, rtol=2e-6, atol=2e-5)
        seen += int(valid.sum())
    assert seen > 100  # the comparison covered tracked obstacles, not only empty slots


def test_hybrid_range_estimate_agrees_with_the_geometry_of_its_own_centre():
    """z_hat is the distance to the estimated centre while the slot is measured (Eq. 27)."""
    checked = 0
    for obs, out, _ref, _hybrid in _drive_reference(seed=11, steps=400):
        table = out["estimates"].reshape(-1, 5).astype(float)
        cam = obs["camera"].reshape(-1, 5)
        rows = (table[:, 0] == 1.0) & (cam[:, 0] == 1.0) & (table[:, 2] < 9.9)
        np.testing.assert_allclose(
            np.hypot(table[rows, 3], table[rows, 4]), table[rows, 2], rtol=1e-5, atol=1e-4
        )
        checked += int(rows.sum())
    assert checked > 50


def test_hybrid_wrapper_stacks_with_frame_stack_and_rejects_misuse():
    env = FrameStack(HybridEstimates(VisionAvoidEnv()), n_frames=2, stride=1)
    n = VisionAvoidEnv().config.camera.n_slots
    assert env.observation_space["estimates"].shape == (2 * 5 * n,)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    with pytest.raises(ValueError, match="twice"):
        HybridEstimates(HybridEstimates(VisionAvoidEnv()))
    with pytest.raises(ValueError, match="VisionAvoid env"):
        HybridEstimates(gym.make("Pendulum-v1"))


def test_make_transforms_rebuilds_known_wrappers_only():
    config = make_config()
    space = VisionAvoidEnv(config).observation_space
    spec = [
        "baselines.agents.learned.wrappers.HybridEstimates",
        {"baselines.agents.learned.wrappers.FrameStack": {"n_frames": 3, "stride": 2}},
    ]
    transforms = make_transforms(spec, config, space)
    assert [type(t) for t in transforms] == [HybridEstimatesTransform, FrameStackTransform]
    assert transforms[1].observation_space["camera"].shape == (3 * space["camera"].shape[0],)
    with pytest.raises(ValueError, match="cannot rebuild|not one the model loader"):
        make_transforms(["my.module.Wrapper"], config, space)
