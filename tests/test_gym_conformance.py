"""Gymnasium's generic env tests (its ``tests/envs``: ``test_envs.py``, ``test_env_spec.py``,
``test_make.py``), rewritten for both registered ids: the env checker without unexpected warnings,
determinism rollouts, pickling, ``check_environments_match``, spec round trips and re-making an env
from its spec. Then its ``tests/vector`` (``test_autoreset_mode.py``, ``test_sync_vector_env.py``,
``test_vector_env.py``) for the default vector env of ``gym.make_vec``: each autoreset mode
(``DISABLED`` included) and partial resets step for step against ``SyncVectorEnv`` of single envs,
seed tuples, attribute access and rendering."""

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.utils.env_match import check_environments_match
from gymnasium.vector import AutoresetMode, SyncVectorEnv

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
        env = gym.make(env_id, disable_env_checker=False)  # (gym.make adds it only if asked)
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
    env_a, env_b = gym.make("VisionAvoid-v1", **kwargs), gym.make("VisionAvoid-v1", **kwargs)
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
            gym.make("VisionAvoid-v1"),
            gym.make("VisionAvoid-v1", robot={"v_max": 1.5}),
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
def test_make_adds_no_wrapper_and_the_env_enforces_the_order(env_id):
    """``gym.make`` adds no wrapper: the env's own time limit (seconds) is the one that ends
    episodes in time, the env itself refuses ``step`` and ``render`` before a reset, as
    ``OrderEnforcing`` would, and a ``set_state`` needs no reset through a passive checker."""
    env = gym.make(env_id)
    assert [type(w).__name__ for w in _wrapper_chain(env)] == []
    with pytest.raises(gym.error.ResetNeeded):
        gym.make(env_id).step(env.action_space.sample())
    with pytest.raises(gym.error.ResetNeeded):
        gym.make(env_id, render_mode="rgb_array").render()
    assert gym.make(env_id, disable_env_checker=True).unwrapped.render_mode is None


def _wrapper_chain(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


# ---- the vector env (Gymnasium's tests/vector) -----------------------------------------------------
VECTOR_ID = "VisionAvoid-v1"
N_SUB = 3
#: Short episodes, so that every rollout below crosses several episode ends.
SHORT = {"task": {"time_limit_factor": 0.02}}
#: Step info keys both vector envs report (SyncVectorEnv's single envs add more).
COMMON_INFO = ("is_success", "collision", "cost", "clearance", "cross_track_error", "progress")


def _pair(mode, **kwargs):
    """The batched vector env and SyncVectorEnv of single envs, same config and autoreset mode."""
    ours = gym.make_vec(VECTOR_ID, num_envs=N_SUB, autoreset_mode=mode, **SHORT, **kwargs)
    theirs = SyncVectorEnv(
        [lambda: gym.make(VECTOR_ID, **SHORT, **kwargs)] * N_SUB, autoreset_mode=mode
    )
    return ours, theirs


def _assert_same_step_infos(a, b):
    for key in COMMON_INFO:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
        np.testing.assert_array_equal(a[f"_{key}"], b[f"_{key}"], err_msg=key)


@pytest.mark.parametrize("mode", list(AutoresetMode), ids=lambda m: m.name)
def test_autoreset_modes_match_sync_vector_env(mode):
    """Gymnasium's ``test_autoreset_mode.py``: a rollout across episode ends gives what
    ``SyncVectorEnv`` of single envs gives, in each mode; under ``DISABLED`` the ended sub-envs are
    reset by the caller with a ``reset_mask`` (partial resets), and a new seed for one of them."""
    ours, theirs = _pair(mode)
    assert ours.metadata["autoreset_mode"] is mode
    assert data_equivalence(ours.reset(seed=SEED)[0], theirs.reset(seed=SEED)[0], exact=True)
    theirs.action_space.seed(SEED)
    ends = 0
    for step in range(120):
        actions = theirs.action_space.sample()
        obs_a, rew_a, term_a, trunc_a, info_a = ours.step(actions)
        obs_b, rew_b, term_b, trunc_b, info_b = theirs.step(actions)
        assert data_equivalence(obs_a, obs_b, exact=True), step
        assert data_equivalence((rew_a, term_a, trunc_a), (rew_b, term_b, trunc_b), exact=True)
        _assert_same_step_infos(info_a, info_b)
        ended = term_a | trunc_a
        ends += int(ended.sum())
        if mode is AutoresetMode.SAME_STEP and ended.any():
            np.testing.assert_array_equal(info_a["_final_obs"], info_b["_final_obs"])
            for i in np.flatnonzero(ended):
                assert data_equivalence(info_a["final_obs"][i], info_b["final_obs"][i], exact=True)
        if mode is AutoresetMode.DISABLED and ended.any():
            seeds = [100 + step if i == 0 else None for i in range(N_SUB)]
            options = {"reset_mask": ended}
            obs_a, info_a = ours.reset(seed=seeds, options=options)
            obs_b, info_b = theirs.reset(seed=seeds, options=dict(options))
            assert data_equivalence(obs_a, obs_b, exact=True)
            np.testing.assert_array_equal(info_a["_path"], info_b["_path"])
            assert ours.np_random_seed == theirs.np_random_seed
    assert ends >= 2 * N_SUB
    ours.close()
    theirs.close()


def test_disabled_autoreset_refuses_a_step_with_an_ended_sub_env():
    env = gym.make_vec(VECTOR_ID, num_envs=2, autoreset_mode=AutoresetMode.DISABLED, **SHORT)
    env.reset(seed=SEED)
    ended = np.zeros(2, dtype=bool)
    while not ended.any():
        _, _, term, trunc, _ = env.step(np.ones((2, 2), dtype=np.float32))
        ended = term | trunc
    with pytest.raises(gym.error.ResetNeeded, match=r"sub-env\(s\) \[.*\] ended: reset them"):
        env.step(np.ones((2, 2), dtype=np.float32))
    env.reset(options={"reset_mask": ended})
    env.step(np.ones((2, 2), dtype=np.float32))


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_a_partial_reset_leaves_the_other_sub_envs_as_they_were(mode):
    ours, theirs = _pair(mode)
    ours.reset(seed=SEED)
    theirs.reset(seed=SEED)
    actions = np.tile(np.array([0.5, 0.1], dtype=np.float32), (N_SUB, 1))
    for _ in range(5):
        ours.step(actions)
        theirs.step(actions)
    mask = np.array([False, True, False])
    obs_a, info_a = ours.reset(seed=[None, 42, None], options={"reset_mask": mask})
    obs_b, info_b = theirs.reset(seed=[None, 42, None], options={"reset_mask": mask.copy()})
    assert data_equivalence(obs_a, obs_b, exact=True)
    np.testing.assert_array_equal(info_a["_path"], mask)
    assert ours.np_random_seed == theirs.np_random_seed == (SEED, 42, SEED + 2)
    for _ in range(5):
        assert data_equivalence(ours.step(actions)[:4], theirs.step(actions)[:4], exact=True)


def test_reset_masks_that_select_nothing_or_are_malformed_get_a_clear_message():
    env = gym.make_vec(VECTOR_ID, num_envs=2)
    env.reset(seed=SEED)
    with pytest.raises(ValueError, match="selects no sub-env"):
        env.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    with pytest.raises(ValueError, match=r"bool array of shape \(2,\), got int64 of shape \(2,\)"):
        env.reset(options={"reset_mask": np.array([1, 0])})
    with pytest.raises(ValueError, match=r"shape \(2,\), got bool of shape \(3,\)"):
        env.reset(options={"reset_mask": np.ones(3, dtype=bool)})


def test_np_random_seed_is_a_tuple_per_sub_env_as_sync_vector_envs():
    ours, theirs = _pair(AutoresetMode.NEXT_STEP)
    assert ours.np_random_seed == (None,) * N_SUB  # before any reset
    for seed in (7, [3, 1, 4]):
        ours.reset(seed=seed)
        theirs.reset(seed=seed)
        assert ours.np_random_seed == theirs.np_random_seed
        assert isinstance(ours.np_random_seed, tuple)
        assert [g.bit_generator.state for g in ours.np_random] == [
            g.bit_generator.state for g in theirs.np_random
        ]
    ours.reset()  # unseeded: each sub-env keeps its generator, and so its seed
    assert ours.np_random_seed == (3, 1, 4)


def test_attributes_read_like_sync_vector_envs():
    ours, theirs = _pair(AutoresetMode.NEXT_STEP)
    for name in ("render_mode", "dt", "config", "observation_space", "action_space"):
        assert ours.get_attr(name) == theirs.get_attr(name), name
        assert ours.call(name) == theirs.call(name), name
    ours.reset(seed=SEED)
    theirs.reset(seed=SEED)
    for mine, single in zip(ours.get_attr("scenario"), theirs.get_attr("unwrapped"), strict=True):
        assert mine.path == single.scenario.path
        np.testing.assert_array_equal(mine.centres, single.scenario.centres)
    assert ours.get_attr("np_random_seed") == theirs.get_attr("np_random_seed")
    with pytest.raises(AttributeError, match="no attribute 'velocity'"):
        ours.get_attr("velocity")
    with pytest.raises(TypeError, match="takes no arguments"):
        ours.call("dt", 1)
    with pytest.raises(AttributeError, match="only 'render_mode' can be set"):
        ours.set_attr("dt", 0.1)
    with pytest.raises(ValueError, match="equal ones"):
        ours.set_attr("render_mode", [None, "rgb_array", None])
    ours.set_attr("render_mode", "rgb_array")
    assert ours.get_attr("render_mode") == ("rgb_array",) * N_SUB


def test_render_gives_the_single_envs_frames():
    """``render_mode="rgb_array"``: the first ``render_envs`` sub-envs' frames, each the single
    env's frame of that episode (trail included); ``call("render")`` the same."""
    ours = gym.make_vec(VECTOR_ID, num_envs=N_SUB, render_mode="rgb_array", render_envs=2)
    theirs = SyncVectorEnv(
        [lambda: gym.make(VECTOR_ID, render_mode="rgb_array")] * N_SUB, copy=False
    )
    assert ours.metadata["render_fps"] == gym.make(VECTOR_ID).metadata["render_fps"]
    with pytest.raises(gym.error.ResetNeeded):
        ours.render()
    ours.reset(seed=SEED)
    theirs.reset(seed=SEED)
    actions = np.tile(np.array([1.0, 0.3], dtype=np.float32), (N_SUB, 1))
    for _ in range(10):
        ours.step(actions)
        theirs.step(actions)
    frames, expected = ours.render(), theirs.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    for frame, single in zip(frames, expected[:2], strict=True):
        assert frame.shape == single.shape and frame.dtype == np.uint8
        np.testing.assert_array_equal(frame, single)
    assert not np.array_equal(frames[0], frames[1])
    np.testing.assert_array_equal(ours.call("render")[0], frames[0])
    ours.close()
    theirs.close()


def test_render_without_a_mode_warns_and_bad_render_arguments_are_refused():
    env = gym.make_vec(VECTOR_ID, num_envs=2)
    env.reset(seed=SEED)
    with pytest.warns(UserWarning, match="without a render_mode"):
        assert env.render() is None
    with pytest.raises(ValueError, match="render_mode must be None or 'rgb_array'"):
        gym.make_vec(VECTOR_ID, num_envs=2, render_mode="human")
    with pytest.raises(ValueError, match="render_envs must be an integer from 1 to num_envs"):
        gym.make_vec(VECTOR_ID, num_envs=2, render_mode="rgb_array", render_envs=3)


def test_a_vector_env_pickles_and_copies_after_render_and_continues_alike():
    env = gym.make_vec(VECTOR_ID, num_envs=2, render_mode="rgb_array", **SHORT)
    env.reset(seed=SEED)
    env.render()
    actions = np.tile(np.array([1.0, -0.2], dtype=np.float32), (2, 1))
    for duplicate in (lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy):
        twin = duplicate(env)
        np.testing.assert_array_equal(twin.render()[0], env.render()[0])
        for _ in range(30):  # across episode ends
            assert data_equivalence(twin.step(actions)[:4], env.step(actions)[:4], exact=True)
        twin.close()
    env.close()
