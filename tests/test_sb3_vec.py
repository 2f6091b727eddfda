"""The SB3 adapter of the batched env: DummyVecEnv's semantics step for step, and PPO trains on it."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

from baselines.training.sb3_vec import BatchedVecEnv, make_batched_vec_env

#: Short episodes so that a few hundred steps see several ends (and resets inside step_wait).
SHORT = {"task": {"time_limit_factor": 0.3, "corridor": 3.0}}


def test_steps_like_dummy_vec_env():
    n = 3
    reference = DummyVecEnv([lambda: gym.make("VisionAvoid-v1", **SHORT) for _ in range(n)])
    batched = BatchedVecEnv("VisionAvoid-v1", n, **SHORT)
    assert batched.observation_space == reference.observation_space
    assert batched.action_space == reference.action_space
    reference.seed(7)
    batched.seed(7)
    obs_r, obs_b = reference.reset(), batched.reset()
    for key in obs_r:
        np.testing.assert_array_equal(obs_b[key], obs_r[key])
    for info_r, info_b in zip(reference.reset_infos, batched.reset_infos, strict=True):
        assert info_b["scenario"] == info_r["scenario"]
        np.testing.assert_array_equal(info_b["path"].x, info_r["path"].x)
    rng = np.random.default_rng(1)
    ends = successes = truncations = 0
    for step in range(600):
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs_r, rew_r, done_r, infos_r = reference.step(actions)
        obs_b, rew_b, done_b, infos_b = batched.step(actions)
        for key in obs_r:
            np.testing.assert_array_equal(obs_b[key], obs_r[key], err_msg=f"step {step} {key}")
        assert rew_b.dtype == rew_r.dtype == np.float32
        np.testing.assert_array_equal(rew_b, rew_r)
        np.testing.assert_array_equal(done_b, done_r)
        for info_r, info_b in zip(infos_r, infos_b, strict=True):
            for key in ("is_success", "TimeLimit.truncated", "collision", "clearance", "progress"):
                assert info_b[key] == info_r[key], (step, key)
            assert ("terminal_observation" in info_b) == ("terminal_observation" in info_r)
            if "terminal_observation" in info_r:
                ends += 1
                successes += info_r["is_success"]
                truncations += info_r["TimeLimit.truncated"]
                for key, value in info_r["terminal_observation"].items():
                    np.testing.assert_array_equal(info_b["terminal_observation"][key], value)
    assert ends >= 5 and truncations >= 1  # ends, and time-limit cuts among them, were checked


def test_ppo_trains_identically_on_both():
    """PPO (MultiInputPolicy, one torch thread) gets the same episodes and the same weights."""
    torch.set_num_threads(1)

    def train(env):
        model = PPO("MultiInputPolicy", env, n_steps=64, batch_size=64, n_epochs=2, seed=0)
        model.set_logger(Logger(folder=None, output_formats=[]))  # no /tmp/SB3-<date> folder
        before = torch.cat([p.detach().flatten().clone() for p in model.policy.parameters()])
        model.learn(640)
        after = torch.cat([p.detach().flatten() for p in model.policy.parameters()])
        episodes = [(e["r"], e["l"]) for e in model.ep_info_buffer]
        return before, after, episodes

    dummy = make_vec_env("VisionAvoid-v1", n_envs=2, seed=0, env_kwargs=SHORT)
    before, after_dummy, episodes_dummy = train(dummy)
    _, after_batched, episodes_batched = train(make_batched_vec_env("VisionAvoid-v1", 2, 0, SHORT))
    assert not torch.equal(before, after_dummy)  # it trained
    assert torch.equal(after_batched, after_dummy)
    assert len(episodes_dummy) >= 2
    assert [length for _, length in episodes_batched] == [length for _, length in episodes_dummy]
    # Monitor sums float64 rewards, VecMonitor accumulates float32: equal to float32 precision
    np.testing.assert_allclose(
        [r for r, _ in episodes_batched], [r for r, _ in episodes_dummy], rtol=1e-5, atol=1e-5
    )


def test_vec_env_api():
    env = make_batched_vec_env("VisionAvoidPaper-v1", 2, seed=3)
    assert isinstance(env, VecMonitor) and env.num_envs == 2
    batched = env.venv
    assert batched.get_attr("dt") == [0.05, 0.05]
    assert batched.get_attr("render_mode", indices=1) == [None]
    assert batched.env_is_wrapped(gym.Wrapper) == [False, False]
    obs = env.reset()
    assert obs["camera"].shape == (2, batched.observation_space["camera"].shape[0])
    with pytest.raises(NotImplementedError):
        batched.set_attr("dt", 0.1)
    batched.set_options([{}, {"start_pose": (0.0, 1.0, 0.0)}])
    with pytest.raises(ValueError, match="same options"):
        batched.reset()
    env.close()
