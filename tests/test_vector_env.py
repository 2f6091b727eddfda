"""The batched env: registration, step-for-step equality with single envs (autoreset included), API."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import vision_avoid_env
from vision_avoid_env import VisionAvoidVectorEnv
from vision_avoid_env.paths import Path

#: Short episodes (12 % of the nominal time, a 3 m corridor) so that autoresets happen often.
SHORT = {"task": {"time_limit_factor": 0.3, "corridor": 3.0}}
TOL = {"rtol": 0.0, "atol": 1e-9}
INFO_KEYS = (
    "is_success",
    "collision",
    "cost",
    "clearance",
    "cross_track_error",
    "progress",
    "time",
)


class _WithoutPrivileged(gym.Wrapper):
    """The single env minus ``info["privileged"]``: its per-obstacle arrays differ in shape between
    envs, which SyncVectorEnv cannot batch (and the vector env does not build)."""

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        info.pop("privileged")
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info.pop("privileged")
        return obs, reward, terminated, truncated, info


def _pair(env_id, n, mode, **kwargs):
    """The batched env and SyncVectorEnv over ``gym.make`` single envs, same config and mode."""
    batched = gym.make_vec(env_id, num_envs=n, autoreset_mode=mode, **kwargs)
    singles = SyncVectorEnv(
        [lambda: _WithoutPrivileged(gym.make(env_id, **kwargs)) for _ in range(n)],
        autoreset_mode=mode,
    )
    return batched, singles


def _assert_same_obs(a, b, where):
    assert set(a) == set(b)
    for key in a:
        assert a[key].dtype == b[key].dtype == np.float32, where
        np.testing.assert_allclose(a[key], b[key], **TOL, err_msg=f"{where}: {key}")


def _run_against_singles(env_id, n, steps, mode, seed=3, **kwargs):
    """Step both with the same random actions; returns the number of episodes that ended."""
    batched, singles = _pair(env_id, n, mode, **kwargs)
    obs_b, info_b = batched.reset(seed=seed)
    obs_s, info_s = singles.reset(seed=seed)
    _assert_same_obs(obs_b, obs_s, "reset")
    assert [p.length for p in info_b["path"]] == [p.length for p in info_s["path"]]
    rng = np.random.default_rng(seed)
    ended = 0
    for k in range(steps):
        actions = rng.uniform(-1.2, 1.2, (n, 2)).astype(np.float32)  # some out of range: clipped
        obs_b, rew_b, term_b, trunc_b, info_b = batched.step(actions)
        obs_s, rew_s, term_s, trunc_s, info_s = singles.step(actions)
        where = f"step {k}"
        _assert_same_obs(obs_b, obs_s, where)
        np.testing.assert_allclose(rew_b, rew_s, **TOL, err_msg=where)
        np.testing.assert_array_equal(term_b, term_s, err_msg=where)
        np.testing.assert_array_equal(trunc_b, trunc_s, err_msg=where)
        for key in INFO_KEYS:
            np.testing.assert_allclose(info_b[key], info_s[key], **TOL, err_msg=f"{where}: {key}")
            np.testing.assert_array_equal(info_b[f"_{key}"], info_s[f"_{key}"])
        for term, value in info_s["rewards"].items():
            if not term.startswith("_"):
                np.testing.assert_allclose(info_b["rewards"][term], value, **TOL, err_msg=term)
        assert ("path" in info_b) == ("path" in info_s)
        if "path" in info_s:  # some sub-envs reset in this call
            np.testing.assert_array_equal(info_b["_path"], info_s["_path"])
            for i in np.flatnonzero(info_s["_path"]):
                assert isinstance(info_b["path"][i], Path)
                np.testing.assert_array_equal(info_b["path"][i].x, info_s["path"][i].x)
                assert info_b["oversize"][i] == info_s["oversize"][i]
        if mode is AutoresetMode.SAME_STEP and "final_obs" in info_s:
            np.testing.assert_array_equal(info_b["_final_obs"], info_s["_final_obs"])
            for i in np.flatnonzero(info_s["_final_obs"]):
                _assert_same_obs(info_b["final_obs"][i], info_s["final_obs"][i], f"{where} final")
                for key in INFO_KEYS:
                    assert info_b["final_info"][key][i] == info_s["final_info"][key][i], key
        ended += int(np.count_nonzero(term_s | trunc_s))
    return ended


@pytest.mark.parametrize("env_id", list(vision_avoid_env.ENV_IDS))
def test_make_vec_builds_the_batched_env(env_id):
    env = gym.make_vec(env_id, num_envs=3)
    assert isinstance(env, VisionAvoidVectorEnv)
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert env.max_episode_steps is None  # the env's own time limit (seconds) ends episodes
    single = gym.make(env_id)
    assert env.single_observation_space == single.observation_space
    assert env.observation_space["camera"].shape == (3, *single.observation_space["camera"].shape)
    assert env.action_space.shape == (3, 2)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["_path"].all() and "privileged" not in info
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert reward.dtype == np.float64 and terminated.dtype == truncated.dtype == np.bool_
    assert set(info) >= {"is_success", "_is_success", "rewards", "_rewards"}
    assert info["rewards"]["progress"].shape == (3,) and info["rewards"]["_progress"].all()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_reproduces_single_envs_with_autoreset(mode):
    ended = _run_against_singles("VisionAvoid-v1", 5, 500, mode, **SHORT)
    assert ended >= 8  # the autoreset path ran many times


def test_reproduces_the_paper_scenario():
    ended = _run_against_singles("VisionAvoidPaper-v1", 3, 300, AutoresetMode.NEXT_STEP, **SHORT)
    assert ended >= 3


@pytest.mark.parametrize(
    "camera",
    [
        {
            "dropout": {"kind": "markov"},
            "noise": {"model": "gaussian", "level": 0.3},
            "fov_deg": 120,
        },
        {"dropout": {"kind": "bernoulli"}, "geometry": "circle", "n_slots": 2},
        {"dropout": {"kind": "none"}, "noise": {"model": "none"}, "track_timeout": 0.0},
    ],
)
def test_reproduces_every_camera_model(camera):
    scenario = {"n_obstacles_min": 0, "n_obstacles_max": 6}  # obstacle counts 0 to 6: padding
    ended = _run_against_singles(
        "VisionAvoid-v1", 4, 300, AutoresetMode.SAME_STEP, camera=camera, scenario=scenario, **SHORT
    )
    assert ended >= 4


def test_reset_options_seeds_and_mask():
    crowd = {  # more obstacles than the procedural maximum: the padded arrays grow
        "waypoints": [(0, 0, 0), (30, 0, 0)],
        "centres": [[5.0 * (k + 1), 2.5 * (-1) ** k] for k in range(5)],
        "radii": [1.0] * 5,
    }
    env = VisionAvoidVectorEnv(2, scenario={"n_obstacles_max": 2})
    single = gym.make("VisionAvoid-v1", scenario={"n_obstacles_max": 2})
    obs, _ = env.reset(seed=[5, 9], options={"scenario": crowd})
    single_obs, _ = single.reset(seed=9, options={"scenario": crowd})
    _assert_same_obs({k: v[1] for k, v in obs.items()}, single_obs, "custom reset")
    actions = np.tile([[0.2, 0.1]], (2, 1)).astype(np.float32)
    for _ in range(60):
        obs, *_ = env.step(actions)
        single_obs, *_ = single.step(actions[1])
    _assert_same_obs({k: v[1] for k, v in obs.items()}, single_obs, "after steps")
    assert obs["camera"][1].reshape(-1, 5)[:, 0].sum() >= 1  # obstacles were seen
    before = {k: v.copy() for k, v in obs.items()}
    obs, info = env.reset(options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(info["_path"], [True, False])
    for key in obs:  # sub-env 1 untouched, and the returned arrays are fresh
        np.testing.assert_array_equal(obs[key][1], before[key][1])
        assert not np.shares_memory(obs[key], before[key])


def test_observations_are_fresh_and_errors_are_clear():
    env = VisionAvoidVectorEnv(2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 2)))
    obs0, _ = env.reset(seed=1)
    obs1, *_ = env.step(np.zeros((2, 2), dtype=np.float32))
    for key in obs0:
        assert not np.shares_memory(obs0[key], obs1[key])
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="actions must be real numbers"):
        env.step(np.array([["1", "0"], ["0", "0"]]))
    with pytest.raises(ValueError, match="render_mode"):
        VisionAvoidVectorEnv(2, render_mode="human")
    with pytest.raises(ValueError, match="autoreset_mode"):
        VisionAvoidVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": np.zeros(2, dtype=bool)})


def test_max_episode_steps_truncates_like_time_limit():
    env = gym.make_vec("VisionAvoid-v1", num_envs=2, max_episode_steps=5)
    env.reset(seed=0)
    for _ in range(4):
        _, _, terminated, truncated, _ = env.step(np.zeros((2, 2), dtype=np.float32))
        assert not truncated.any()
    _, reward, terminated, truncated, _ = env.step(np.zeros((2, 2), dtype=np.float32))
    assert truncated.all() and not terminated.any()
    obs, reward, terminated, truncated, info = env.step(np.zeros((2, 2), dtype=np.float32))
    assert not truncated.any() and (reward == 0.0).all() and info["_path"].all()  # reset step


def test_counters_count_every_episode_loaded():
    """``episodes_started`` counts resets and autoresets (NEXT_STEP: on the step after an end)."""
    env = VisionAvoidVectorEnv(num_envs=4)
    env.reset(seed=0)
    assert env.episodes_started == 4 and env.start_seconds > 0.0
    ended, actions = 0, np.tile([1.0, 0.0], (4, 1))  # full speed straight on: episodes end
    for _ in range(5_000):
        before = env.episodes_started
        _, _, terminated, truncated, _ = env.step(actions)
        assert env.episodes_started - before == ended  # last step's ends reset now
        ended = int(np.sum(terminated | truncated))
        if env.episodes_started >= 8:
            break
    assert env.episodes_started >= 8


def _leaves(info: dict, prefix: str = "") -> dict:
    """An info's arrays by their key path (``rewards/progress``, ...)."""
    out = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out.update(_leaves(value, f"{prefix}{key}/"))
        else:
            out[prefix + key] = value
    return out


def test_step_infos_are_sync_vector_envs_and_fresh():
    """A step's info has SyncVectorEnv's keys, dtypes and masks over the single envs, and none of
    its arrays is one of the previous step's (the values are views of the core's results)."""
    batched, singles = _pair("VisionAvoid-v1", 2, AutoresetMode.NEXT_STEP)
    batched.reset(seed=0)
    singles.reset(seed=0)
    actions = np.zeros((2, 2), dtype=np.float32)
    first = _leaves(batched.step(actions)[4])
    expected = _leaves(singles.step(actions)[4])
    second = _leaves(batched.step(actions)[4])
    assert set(first) == set(second) == set(expected)
    for key, value in expected.items():
        assert first[key].dtype == value.dtype and first[key].shape == value.shape, key
        if key.rsplit("/", 1)[-1].startswith("_"):
            np.testing.assert_array_equal(first[key], value, err_msg=key)
        assert not np.shares_memory(first[key], second[key]), key


def test_resets_that_outgrow_the_arrays_start_every_episode_as_single_envs(monkeypatch):
    """The reset kernel stops before a scenario the batch's arrays cannot hold (a longer chain
    or table than any before); the arrays grow and the kernel starts the rest: every episode is
    the single env's of its seed."""
    import vision_avoid_env.core.batch as batch_module

    firsts = []
    kernel = batch_module.start_procedural

    def counted(episodes, first, *args):
        firsts.append(first)
        return kernel(episodes, first, *args)

    monkeypatch.setattr(batch_module, "start_procedural", counted)
    scenario = {"n_obstacles_min": 0, "n_obstacles_max": 3}
    env = VisionAvoidVectorEnv(6, scenario=scenario)
    singles = [gym.make("VisionAvoid-v1", scenario=scenario) for _ in range(6)]
    for seed in range(0, 120, 6):
        obs, info = env.reset(seed=seed)
        for i, single in enumerate(singles):
            single_obs, single_info = single.reset(seed=seed + i)
            for key, value in single_obs.items():
                np.testing.assert_array_equal(obs[key][i], value)
            np.testing.assert_array_equal(info["path"][i].x, single_info["path"].x)
    assert any(first > 0 for first in firsts)  # (a kernel call started after a growth)
