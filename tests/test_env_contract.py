"""The single env's contract with its user: what it refuses (one line) and what it keeps.

Each test here failed on the code before issue 16's env items: cusped paths, starts that end the
episode at once, a step-count time limit that ignored ``dt``, steps after the end, loose actions,
numpy scalars in a config, copies after ``render`` and ``set_state``'s side effects.
"""

import copy
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from vision_avoid_env import ConfigError, Path, VisionAvoidEnv, make_config
from vision_avoid_env.scenarios import paper_scenario, procedural_scenario

CUSP = [(0.0, 0.0, 0.0), (20.0, 0.0, math.pi)]  # out to x = 22.55 and back, a pi heading jump


def test_a_cusped_path_is_refused():
    with pytest.raises(ValueError, match=r"cusp \(its tangent vanishes or reverses\)"):
        Path.from_waypoints(CUSP)
    env = VisionAvoidEnv()
    with pytest.raises(ValueError, match="cusp"):
        env.reset(options={"scenario": {"waypoints": CUSP, "centres": [], "radii": []}})


def test_sharp_but_smooth_paths_still_pass_the_cusp_check():
    """The check is on the heading's continuity, not on turning: a hairpin of a few metres'
    radius and the paper's path are paths, not cusps."""
    hairpin = Path.from_waypoints([(0, 0, 0), (5, 0, 0), (5, 4, math.pi), (0, 4, math.pi)])
    assert np.abs(np.diff(hairpin.psi)).max() < 0.1
    assert paper_scenario().path.length > 32.0


@pytest.mark.parametrize("env_id", ["VisionAvoid-v1", "VisionAvoidPaper-v1"])
def test_a_start_pose_on_an_obstacle_is_refused(env_id):
    env = gym.make(env_id)
    env.reset(seed=3)
    centre = env.unwrapped.scenario.centres[0]
    with pytest.raises(ValueError, match=r"start on an obstacle \(obstacle 0\) at start_pose"):
        env.reset(seed=3, options={"start_pose": (*centre, 0.0)})


def test_a_closed_path_and_a_start_at_the_goal_are_refused():
    loop = [(0, 0, 0), (10, 0, math.pi / 2), (10, 10, math.pi), (0, 10, -math.pi / 2), (0, 0, 0)]
    env = VisionAvoidEnv()
    with pytest.raises(ValueError, match="within goal_tolerance .* closed path"):
        env.reset(options={"scenario": {"waypoints": loop, "centres": [], "radii": []}})
    goal = paper_scenario().path.end
    paper = VisionAvoidEnv(scenario={"kind": "paper"})
    with pytest.raises(ValueError, match="succeed without a move"):
        paper.reset(options={"start_pose": (goal.x - 0.1, goal.y, 0.0)})


def test_the_procedural_scenarios_pass_the_custom_scenario_checks():
    """The new checks reject no procedural draw: the seeds of the committed fixture
    (tests/fixtures/procedural_scenarios.npz, drawn from ``default_rng(seed)``) and those the env
    draws at reset pass every check a custom scenario gets (disjoint obstacles, start clear of
    them and of the goal, goal clear), so no seed's draw changes or is refused."""
    cfg = make_config()
    args = (cfg.scenario, cfg.task, cfg.robot.radius)
    for seed in range(50):
        scenario = procedural_scenario(np.random.default_rng(seed), *args)
        scenario.validate(cfg.robot.radius, cfg.task.goal_tolerance)
    env = VisionAvoidEnv(cfg)
    for seed in range(20):
        env.reset(seed=seed)
        env.scenario.validate(cfg.robot.radius, cfg.task.goal_tolerance)


def test_the_time_limit_is_the_envs_own_whatever_dt():
    """With ``dt = 1 ms`` a fixed step count (Gymnasium's ``TimeLimit`` of 20,000 steps) cut a
    60 m path at 20 s of its 180 s; now the env truncates at its own time limit."""
    env = gym.make("VisionAvoidPaper-v1", dt=0.001, task={"time_limit_factor": 0.7})
    _, info = env.reset(seed=0)
    limit = 0.7 * info["path"].length / env.unwrapped.config.robot.nominal_speed
    assert limit / 0.001 > 20_000
    slow = np.array([-1.0, 0.0], dtype=np.float32)  # v_min = 0: the robot stays put
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, info = env.step(slow)
        assert not terminated
        steps += 1
    assert steps > 20_000 and info["time"] == pytest.approx(limit, abs=0.0011)


def test_the_step_count_and_the_time_travel_with_a_snapshot():
    env = VisionAvoidEnv(scenario={"kind": "paper"}, task={"time_limit_factor": 0.02})
    env.reset(seed=0)
    action = np.zeros(2, dtype=np.float32)
    for _ in range(5):
        env.step(action)
    snapshot = env.get_state()
    rest = []
    while not (rest and (rest[-1][2] or rest[-1][3])):
        rest.append(env.step(action))
    other = VisionAvoidEnv(scenario={"kind": "paper"}, task={"time_limit_factor": 0.02})
    other.set_state(snapshot)  # never reset: the snapshot makes it ready to step
    again = [other.step(action) for _ in rest]
    assert [r[1:4] for r in again] == [r[1:4] for r in rest]
    with pytest.raises(gym.error.ResetNeeded):
        other.step(action)


@pytest.mark.parametrize("env_id", ["VisionAvoid-v1", "VisionAvoidPaper-v1"])
def test_stepping_after_the_end_raises_until_reset(env_id):
    env = gym.make(env_id, task={"time_limit_factor": 0.01})
    env.reset(seed=1)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.array([1.0, 0.0], dtype=np.float32))
        done = terminated or truncated
    with pytest.raises(gym.error.ResetNeeded, match="episode has ended.*reset"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=1)
    env.step(np.zeros(2, dtype=np.float32))


def test_no_reward_is_paid_after_success():
    """Parked at the goal the old env paid +50 a step; now the step after the success raises."""
    env = VisionAvoidEnv(scenario={"kind": "paper"})
    goal = paper_scenario().path.end
    tol = env.config.task.goal_tolerance
    env.reset(seed=0, options={"start_pose": (goal.x - tol - 0.05, goal.y, 0.0)})
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and info["is_success"] and reward > 40
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.array([-1.0, 0.0], dtype=np.float32))


@pytest.mark.parametrize(
    "action",
    [
        np.zeros((1, 2)),
        np.zeros((2, 1)),
        ["1", "0"],
        np.zeros(2, dtype=complex),
        np.array([1.0, 0.0], dtype=object),
        np.array([True, False]),
        0.5,
        [0.1, 0.2, 0.3],
        [[0.1], 0.2],
    ],
    ids=["1x2", "2x1", "strings", "complex", "object", "bool", "scalar", "three", "ragged"],
)
def test_actions_other_than_two_real_numbers_are_refused_in_one_line(action):
    env = VisionAvoidEnv()
    env.reset(seed=0)
    before = env.get_state()
    with pytest.raises(ValueError, match=r"an action is 2 real numbers of shape \(2,\)") as err:
        env.step(action)
    assert "\n" not in str(err.value)
    assert env.get_state() == before


@pytest.mark.parametrize(
    "action", [[1, 0], (0.5, -0.5), np.array([1, 0]), np.array([0.5, 2.0]), [np.float32(1), 0.0]]
)
def test_real_actions_of_shape_two_are_taken(action):
    env = VisionAvoidEnv()
    env.reset(seed=0)
    env.step(action)


def test_numpy_scalars_are_config_values():
    cfg = make_config(
        camera={"noise": {"level": np.float32(0.05)}, "occlusion": np.bool_(False)},
        scenario={"n_obstacles_max": np.int64(4)},
        dt=np.float64(0.05),
    )
    assert cfg.camera.noise.level == pytest.approx(0.05)
    assert type(cfg.camera.noise.level) is float and cfg.camera.occlusion is False
    assert type(cfg.scenario.n_obstacles_max) is int and cfg.scenario.n_obstacles_max == 4
    with pytest.raises(ConfigError, match="must be an integer"):
        make_config(scenario={"n_obstacles_max": np.float32(2.5)})
    with pytest.raises(ConfigError, match="must be true or false"):
        make_config(camera={"occlusion": np.int64(1)})


def test_make_takes_a_config_preset_name_or_path(tmp_path):
    assert gym.make("VisionAvoid-v1", config="paper").unwrapped.config.scenario.kind == "paper"
    yaml_file = tmp_path / "mine.yaml"
    yaml_file.write_text("camera:\n  fov_deg: 70\n")
    for given in (yaml_file, str(yaml_file)):
        assert gym.make("VisionAvoid-v1", config=given).unwrapped.config.camera.fov_deg == 70.0
    with pytest.raises(ConfigError, match="cannot read config file 'nothing.yaml'"):
        gym.make("VisionAvoid-v1", config="nothing.yaml")
    with pytest.raises(ConfigError, match="config must be an EnvConfig, a mapping.*got int"):
        gym.make("VisionAvoid-v1", config=3)


def test_an_env_copies_and_pickles_after_render():
    env = gym.make("VisionAvoidPaper-v1", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    frame = env.render()
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert twin.unwrapped.render_mode == "rgb_array"
        np.testing.assert_array_equal(twin.render(), frame)
        twin.close()
    env.close()


def test_set_state_keeps_the_render_mode():
    plain = VisionAvoidEnv(scenario={"kind": "paper"})
    plain.reset(seed=0)
    drawing = VisionAvoidEnv(scenario={"kind": "paper"}, render_mode="rgb_array")
    drawing.set_state(plain.get_state())
    assert drawing.render_mode == "rgb_array"
    assert drawing.render().ndim == 3
    drawing.close()


def test_set_state_readies_a_never_reset_make_env():
    """``gym.make`` adds no wrapper with an episode state of its own (no OrderEnforcing, no passive
    checker, which wants a reset through it before its first step), so a snapshot restored into a
    never-reset env with the default wrappers steps at once."""
    source = gym.make("VisionAvoidPaper-v1")
    source.reset(seed=0)
    snapshot = source.unwrapped.get_state()
    expected = source.step(np.array([1.0, 0.0], dtype=np.float32))
    env = gym.make("VisionAvoidPaper-v1")
    env.unwrapped.set_state(snapshot)
    got = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert data_equivalence(got, expected, exact=True)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            {
                "scenario": {
                    "max_turn_deg": 90.0,
                    "segment_length_min": 1.0,
                    "segment_length_max": 3,
                }
            },
            r"200 attempts \(200 with a path curvier than 0\.4 1/m\): lower scenario\.max_turn_deg",
        ),
        (
            {"scenario": {"gap": 100.0, "n_obstacles_min": 4}},
            r"danger zones closer than scenario\.gap = 100 m\): lower scenario\.gap",
        ),
        (
            {"task": {"goal_tolerance": 5.0}, "scenario": {"lead_in": 0.0, "lead_out": 0.0}},
            r"the start or the goal in a danger zone\): raise scenario\.lead_in \(0 m\)",
        ),
        (  # km-long paths: it gave up after 200 of them (8 s here); now after 80 km of tables
            {"scenario": {"n_obstacles_min": 32, "n_obstacles_max": 32, "radius_max": 100}},
            r"procedural paths are too long to draw \(about \d+ m each\): lower scenario\.n_obst",
        ),
    ],
    ids=["curvature", "gap", "ends", "too-long"],
)
def test_impossible_procedural_settings_get_one_config_error_naming_them(overrides, message):
    env = VisionAvoidEnv(**overrides)
    with pytest.raises(ConfigError, match=message) as err:
        env.reset(seed=0)
    assert "\n" not in str(err.value)


def test_reset_with_a_state_option_continues_a_snapshot_through_every_wrapper():
    """A wrapper with an episode state of its own (here Gymnasium's passive checker, asked for)
    wants its own reset before a first step; a reset that restores the snapshot satisfies it, and
    the episode continues bit for bit."""
    source = gym.make("VisionAvoidPaper-v1")
    source.reset(seed=0)
    action = np.array([1.0, 0.2], dtype=np.float32)
    for _ in range(3):
        source.step(action)
    snapshot = source.unwrapped.get_state()
    env = gym.make("VisionAvoidPaper-v1", disable_env_checker=False)  # never reset
    obs, info = env.reset(options={"state": snapshot})
    assert info["time"] == pytest.approx(3 * env.unwrapped.dt) and info["path"] is not None
    assert env.observation_space.contains(obs)
    for _ in range(5):
        assert data_equivalence(env.step(action), source.step(action), exact=True)
    with pytest.raises(ValueError, match="give it alone, no seed"):
        env.reset(seed=1, options={"state": snapshot})
    with pytest.raises(ValueError, match="never-reset env"):
        env.reset(options={"state": VisionAvoidEnv(scenario={"kind": "paper"}).get_state()})
