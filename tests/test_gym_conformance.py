"""Gymnasium's generic env tests (its ``tests/envs``: ``test_envs.py``, ``test_env_spec.py``,
``test_make.py``), rewritten for both registered ids: the env checker without unexpected warnings,
determinism rollouts, pickling, ``check_environments_match``, spec round trips and re-making an env
from its spec. Single envs only; the vector API has its own tests."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.utils.env_match import check_environments_match

from vision_avoid_env import ENV_IDS

IDS = sorted(ENV_IDS)
SEED = 0
NUM_STEPS = 50


@pytest.mark.parametrize("env_id", IDS)
def test_env_checker_passes_without_warnings(env_id):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id).unwrapped
        check_env(env, skip_render_check=True)
        env.close()
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_passive_env_checker_is_silent(env_id):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id)
        env.reset(seed=SEED)
        env.step(env.action_space.sample())
        env.close()
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_env_determinism_rollout(env_id):
    """Two envs reset with the same seed and fed the same actions agree exactly, step by step,
    through an episode end and the reset after it."""
    spec = gym.spec(env_id)
    assert not spec.nondeterministic
    env_1, env_2 = spec.make(disable_env_checker=True), spec.make(disable_env_checker=True)
    obs_1, info_1 = env_1.reset(seed=SEED)
    obs_2, info_2 = env_2.reset(seed=SEED)
    assert data_equivalence(obs_1, obs_2, exact=True)
    assert data_equivalence(info_1, info_2, exact=True)
    env_1.action_space.seed(SEED)
    episode_ends = 0
    for step in range(NUM_STEPS):
        action = env_1.action_space.sample()
        obs_1, rew_1, term_1, trunc_1, info_1 = env_1.step(action)
        obs_2, rew_2, term_2, trunc_2, info_2 = env_2.step(action)
        assert data_equivalence(obs_1, obs_2, exact=True), step
        assert env_1.observation_space.contains(obs_1), step
        assert (rew_1, term_1, trunc_1) == (rew_2, term_2, trunc_2), step
        assert data_equivalence(info_1, info_2, exact=True), step
        if term_1 or trunc_1:
            episode_ends += 1
            assert data_equivalence(env_1.reset(seed=SEED), env_2.reset(seed=SEED), exact=True)
    env_1.close()
    env_2.close()


def test_a_rollout_with_a_short_time_limit_crosses_episode_ends():
    """The determinism rollout above, with episodes short enough that it resets several times."""
    kwargs = {"task": {"time_limit_factor": 0.02}}
    env_a, env_b = gym.make("VisionAvoid-v0", **kwargs), gym.make("VisionAvoid-v0", **kwargs)
    env_a.action_space.seed(SEED)
    env_a.reset(seed=SEED)
    env_b.reset(seed=SEED)
    ends = 0
    for _ in range(NUM_STEPS):
        action = env_a.action_space.sample()
        out_a, out_b = env_a.step(action), env_b.step(action)
        assert data_equivalence(out_a, out_b, exact=True)
        if out_a[2] or out_a[3]:
            ends += 1
            assert data_equivalence(env_a.reset(), env_b.reset(), exact=True)
    assert ends >= 2


@pytest.mark.parametrize("env_id", IDS)
def test_other_seeds_give_other_episodes(env_id):
    """The determinism above is not a constant env: another seed changes the noise (and, for the
    procedural id, the scenario)."""
    env_1, env_2 = gym.make(env_id), gym.make(env_id)
    env_1.reset(seed=1)
    env_2.reset(seed=2)
    action = np.array([1.0, 0.0], dtype=np.float32)  # full speed ahead, obstacles come in range
    for _ in range(80):  # (straight ahead the paper's robot hits obstacle 1 at about step 70)
        obs_1, _, term_1, trunc_1, _ = env_1.step(action)
        obs_2, _, term_2, trunc_2, _ = env_2.step(action)
        if term_1 or trunc_1 or term_2 or trunc_2:
            break
    assert not data_equivalence(obs_1, obs_2)


@pytest.mark.parametrize("env_id", IDS)
def test_environments_match(env_id):
    """Gymnasium's ``check_environments_match`` on two identically made envs, infos included."""
    check_environments_match(gym.make(env_id), gym.make(env_id), num_steps=NUM_STEPS, seed=SEED)
    render = {"render_mode": "rgb_array"}
    check_environments_match(
        gym.make(env_id, **render), gym.make(env_id, **render), num_steps=3, seed=SEED
    )


def test_environments_of_other_configs_do_not_match():
    with pytest.raises(AssertionError):
        check_environments_match(
            gym.make("VisionAvoid-v0"),
            gym.make("VisionAvoid-v0", robot={"v_max": 1.5}),
            num_steps=NUM_STEPS,
            seed=SEED,
        )


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_env(env_id):
    """A pickled env continues as the original: a fresh reset and a mid-episode copy."""
    env = gym.make(env_id)
    copy = pickle.loads(pickle.dumps(env))
    assert data_equivalence(env.reset(seed=SEED), copy.reset(seed=SEED), exact=True)
    action = env.action_space.sample()
    assert data_equivalence(env.step(action), copy.step(action), exact=True)
    middle = pickle.loads(pickle.dumps(env))
    for _ in range(10):
        assert data_equivalence(env.step(action), middle.step(action), exact=True)
    env.close()
    copy.close()


@pytest.mark.parametrize("env_id", IDS)
def test_spec_round_trips_through_json_and_remakes_the_env(env_id):
    env = gym.make(env_id, camera={"fov_deg": 90.0})
    spec = env.spec
    assert spec.id == env_id and spec.entry_point == "vision_avoid_env.env:VisionAvoidEnv"
    assert spec.max_episode_steps is None and not spec.order_enforce  # (the env's own rules)
    restored = EnvSpec.from_json(spec.to_json())
    assert restored == spec
    remade = gym.make(restored)
    assert remade.unwrapped.config == env.unwrapped.config
    assert remade.unwrapped.config.camera.fov_deg == 90.0
    check_environments_match(env, remade, num_steps=10, seed=SEED)
    assert env_id in spec.pprint(disable_print=True)


@pytest.mark.parametrize("env_id", IDS)
def test_make_applies_the_passive_checker_and_the_env_enforces_the_order(env_id):
    """``gym.make`` wraps in the passive checker only: the env's own time limit (seconds) is the one
    that ends episodes in time, and the env itself refuses ``step`` and ``render`` before a reset,
    as ``OrderEnforcing`` would."""
    env = gym.make(env_id)
    names = [type(w).__name__ for w in _wrapper_chain(env)]
    assert names == ["PassiveEnvChecker"]
    with pytest.raises(gym.error.ResetNeeded):
        gym.make(env_id).step(env.action_space.sample())
    with pytest.raises(gym.error.ResetNeeded):
        gym.make(env_id, render_mode="rgb_array").render()
    assert gym.make(env_id, disable_env_checker=True).unwrapped.render_mode is None


def _wrapper_chain(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env
