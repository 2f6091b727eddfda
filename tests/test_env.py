"""The VisionAvoid env: API checks, episode logic, reward terms, determinism, rendering."""

import json
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import vision_avoid_env
from vision_avoid_env.camera import FRAMES_PER_DRAW, true_angles
from vision_avoid_env.config import ConfigError
from vision_avoid_env.paths import Path

IDS = list(vision_avoid_env.ENV_IDS)
FAR = {"waypoints": [(0, 0, 0), (12, 0, 0)], "centres": [[6.0, 30.0]], "radii": [1.0]}


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_and_sb3_checkers_pass_without_warnings(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id)
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)


def test_overrides_apply_and_bad_ones_fail():
    env = gym.make("VisionAvoid-v1", camera={"fov_deg": 60, "noise": {"level": 0.05}})
    assert env.unwrapped.config.camera.fov_deg == 60.0
    assert env.unwrapped.config.camera.noise.level == 0.05
    with pytest.raises(ConfigError, match="camera.fov"):
        gym.make("VisionAvoid-v1", camera={"fov": 60})


def test_reset_gives_path_and_observation_hides_range():
    env = gym.make("VisionAvoidPaper-v1")
    obs, info = env.reset(seed=0)
    assert isinstance(info["path"], Path)
    assert set(obs) == {"camera", "ego", "path"}
    assert all(v.dtype == np.float32 for v in obs.values())
    assert "range" not in json.dumps(list(obs))
    assert info["oversize"] == (1,)
    assert set(info["privileged"]) >= {"centres", "radii", "range", "alpha", "beta"}


def test_privileged_angles_are_every_obstacles_including_those_out_of_range():
    """The core computes Eq. (14) only within the sensor range; ``info["privileged"]`` still gives
    every obstacle's angles at the frame's pose, and a measured slot's (noise-free camera) are
    the same numbers."""
    env = gym.make("VisionAvoid-v1", camera={"sensor_range": 3.0, "noise": {"model": "none"}})
    obs, info = env.reset(seed=4)
    far = measured = 0
    for _ in range(300):
        priv = info["privileged"]
        alpha, beta, z = true_angles(*priv["pose"], priv["centres"], priv["radii"])
        np.testing.assert_array_equal(priv["alpha"], alpha)
        np.testing.assert_array_equal(priv["beta"], beta)
        np.testing.assert_array_equal(priv["range"], z)
        far += int(np.count_nonzero(z > 3.0))
        rows = obs["camera"].reshape(-1, 5)
        for slot, j in enumerate(priv["slot_obstacle"]):
            if rows[slot, 0] == 1.0:
                assert rows[slot, 1:3].tolist() == np.float32([alpha[j], beta[j]]).tolist()
                measured += 1
        obs, _, terminated, truncated, info = env.step(np.array([0.3, 0.0], dtype=np.float32))
        if terminated or truncated:
            break
    assert far and measured


def test_privileged_truth_is_read_only_and_copies_for_free():
    """SB3's vec envs deep-copy every info: the truth is immutable, so a copy is the object itself."""
    import copy
    import pickle

    env = gym.make("VisionAvoidPaper-v1")
    env.reset(seed=0)
    priv = env.step(np.zeros(2, dtype=np.float32))[4]["privileged"]
    assert copy.deepcopy(priv) is priv and copy.copy(priv) is priv
    with pytest.raises(TypeError):
        priv["radii"] = np.zeros(2)
    for key in ("radii", "range", "reason", "slot_obstacle"):
        with pytest.raises(ValueError, match="read-only"):
            priv[key][0] = 0
    assert pickle.loads(pickle.dumps(priv)) == priv
    later = env.step(np.zeros(2, dtype=np.float32))[4]["privileged"]
    assert later != priv and not np.shares_memory(later["range"], priv["range"])


def test_reward_terms_are_a_read_only_dict_that_sums_to_the_reward():
    import copy

    env = gym.make("VisionAvoid-v1")
    env.reset(seed=1)
    _, reward, _, _, info = env.step(np.array([0.5, 0.1], dtype=np.float32))
    terms = info["rewards"]
    assert isinstance(terms, dict) and copy.deepcopy(terms) is terms
    assert reward == sum(terms.values()) and json.loads(json.dumps(terms)) == terms
    with pytest.raises(TypeError, match="read-only"):
        terms["progress"] = 0.0


def test_observations_are_fresh_arrays():
    env = gym.make("VisionAvoid-v1")
    obs0, _ = env.reset(seed=1)
    obs1, *_ = env.step(np.zeros(2, dtype=np.float32))
    for key in obs0:
        assert not np.shares_memory(obs0[key], obs1[key])


def test_nan_action_raises_and_leaves_state():
    env = gym.make("VisionAvoid-v1").unwrapped
    env.reset(seed=2)
    before = (env.pose, env.time)
    for bad in ([np.nan, 0.0], [0.0, np.inf]):
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array(bad, dtype=np.float32))
    assert (env.pose, env.time) == before
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_out_of_range_actions_are_clipped():
    a, b = gym.make("VisionAvoid-v1").unwrapped, gym.make("VisionAvoid-v1").unwrapped
    a.reset(seed=3)
    b.reset(seed=3)
    oa, *_ = a.step(np.array([5.0, -9.0]))
    ob, *_ = b.step(np.array([1.0, -1.0]))
    for key in oa:
        np.testing.assert_array_equal(oa[key], ob[key])
    assert oa["ego"][3] == pytest.approx(2.0) and oa["ego"][4] == pytest.approx(-1.5)


def test_reward_terms_sum_and_success():
    env = gym.make("VisionAvoid-v1").unwrapped
    obs, info = env.reset(seed=0, options={"scenario": FAR})
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0]))  # 1 m/s straight
        assert reward == pytest.approx(sum(info["rewards"].values()))
        total += reward
        if terminated or truncated:
            break
    assert terminated and info["is_success"] and not info["collision"]
    assert info["rewards"]["success"] == env.config.reward.success
    assert total == pytest.approx(
        12.0 - env.config.task.goal_tolerance + env.config.reward.success, abs=0.1
    )


def test_collision_terminates_with_penalty_and_cost_counts_danger_time():
    env = gym.make("VisionAvoidPaper-v1").unwrapped
    env.reset(seed=0)
    cost_steps, info, terminated = 0, {}, False
    while not terminated:
        _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0]))
        cost_steps += info["cost"]
        assert not truncated
    assert info["collision"] and info["rewards"]["collision"] == -env.config.reward.collision
    assert info["clearance"] < env.config.robot.radius
    # Straight along y = 0 at 1 m/s towards (8, 1), L = 1, d = 1: inside R_d = 2 from x = 8 - sqrt(3)
    # until contact at 8 - sqrt(1.25^2 - 1); sampled every dt, so within one step at each end.
    exact = np.sqrt(4 - 1) - np.sqrt(1.25**2 - 1)
    assert cost_steps * env.dt == pytest.approx(exact, abs=2 * env.dt)


def test_corridor_truncates():
    env = gym.make("VisionAvoid-v1", task={"corridor": 2.0}).unwrapped
    env.reset(seed=0, options={"scenario": FAR})
    truncated = False
    for _ in range(200):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.4]))  # veer off to the left
        if truncated or terminated:
            break
    assert truncated and abs(info["cross_track_error"]) > 2.0


def test_reset_option_errors():
    env = gym.make("VisionAvoid-v1")
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"scenery": 1})
    with pytest.raises(ValueError, match=r"unknown scenario key\(s\) \['radius'\]"):
        env.reset(options={"scenario": {**FAR, "radius": [1.0]}})
    for pose in ((0.0, 0.0), (0.0, np.nan, 0.0), (0.0, 0.0, np.inf), "abc", 5):
        with pytest.raises(ValueError, match="'start_pose' must be three finite numbers"):
            env.reset(options={"start_pose": pose})
    with pytest.raises(ValueError, match="overlap"):
        env.reset(
            options={
                "scenario": {
                    "waypoints": FAR["waypoints"],
                    "centres": [[6, 3], [6, 4]],
                    "radii": [1, 1],
                }
            }
        )


ROLLOUT = """
import hashlib, sys, numpy as np, gymnasium as gym, vision_avoid_env
env = gym.make(sys.argv[1])
actions = np.random.default_rng(5).uniform(-1, 1, (300, 2)).astype(np.float32)
h = hashlib.sha256()
obs, info = env.reset(seed=11)
for k in range(300):
    obs, r, te, tr, info = env.step(actions[k])
    for v in obs.values(): h.update(v.tobytes())
    h.update(np.float64(r).tobytes()); h.update(bytes([te, tr]))
    h.update(repr(sorted((k, v) for k, v in info.items() if k not in ("privileged", "rewards"))).encode())
    h.update(repr(sorted(info["rewards"].items())).encode())
    for v in info["privileged"].values(): h.update(np.asarray(v).tobytes())
    if te or tr: obs, info = env.reset()
print(h.hexdigest())
"""


@pytest.mark.parametrize("env_id", IDS)
def test_bit_identical_across_processes(env_id):
    digests = {
        subprocess.run(
            [sys.executable, "-c", ROLLOUT, env_id], capture_output=True, text=True, check=True
        ).stdout
        for _ in range(2)
    }
    assert len(digests) == 1 and len(digests.pop()) == 65


def test_renders_headless_rgb_array():
    env = gym.make("VisionAvoidPaper-v1", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(40):
        env.step(np.array([0.0, 0.0]))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5  # something was drawn
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_save_and_restore_continue_bit_for_bit(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=4)
    actions = np.random.default_rng(1).uniform(-1, 1, (200, 2)).astype(np.float32)
    for a in actions[:50]:
        env.step(a)
    snapshot = env.get_state()

    def rollout():
        out = []
        for a in actions[50:]:
            obs, reward, terminated, truncated, info = env.step(a)
            out.append(
                (np.concatenate(list(obs.values())).tobytes(), reward, terminated, truncated)
            )
            if terminated or truncated:
                env.reset()
        return out

    first = rollout()
    env.set_state(snapshot)
    assert rollout() == first
    other = gym.make(env_id, dt=0.1).unwrapped
    with pytest.raises(ValueError, match="another configuration"):
        other.set_state(snapshot)
    with pytest.raises(ValueError, match="not an env state snapshot"):
        env.set_state(b"garbage")
    # a snapshot of a core with another structure (an array of another rank, as when the camera's
    # numbers became one row per episode) is refused at once, not at the next step
    older = pickle.loads(snapshot)
    older["_sim"].u = older["_sim"].u[0]
    with pytest.raises(ValueError, match="another version of the simulation core"):
        env.set_state(pickle.dumps(older))


def test_start_pose_heading_is_wrapped_at_reset():
    env = gym.make("VisionAvoid-v1")
    obs, info = env.reset(seed=0, options={"start_pose": (3.0, 2.0, 4.0)})
    wrapped = 4.0 - 2.0 * np.pi
    assert obs["ego"][2] == pytest.approx(wrapped, abs=1e-6)
    assert info["privileged"]["pose"][2] == pytest.approx(wrapped, abs=1e-12)
    vec = gym.make_vec("VisionAvoid-v1", num_envs=2)
    obs, _ = vec.reset(seed=0, options={"start_pose": (3.0, 2.0, 4.0)})
    np.testing.assert_allclose(obs["ego"][:, 2], wrapped, atol=1e-6)


def test_a_refused_action_draws_nothing_even_when_a_random_block_is_due():
    env = gym.make("VisionAvoid-v1").unwrapped
    env.reset(seed=4)
    rest = np.array([-1.0, 0.0], dtype=np.float32)
    for _ in range(FRAMES_PER_DRAW - 1):  # the reset's frame and these use up the first block
        env.step(rest)
    before = env.get_state()
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))
    probe = env.np_random.random()
    env.set_state(before)
    assert env.np_random.random() == probe  # the generator did not move
