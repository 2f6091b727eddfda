"""The VisionAvoid Gymnasium environment: path following with vision-only obstacle avoidance."""

from __future__ import annotations

import copy
import pickle
from collections.abc import Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .camera import CAMERA_COLUMNS, true_angles
from .config import EnvConfig, make_config
from .core import layout as L
from .core.batch import EpisodeBatch, observation_bounds
from .scenarios import Scenario

__all__ = ["CAMERA_COLUMNS", "EGO_COLUMNS", "PrivilegedInfo", "VisionAvoidEnv", "observation_space"]

#: Columns of the ``ego`` observation (on-board odometry).
EGO_COLUMNS = ("x", "y", "psi", "v", "r")


class VisionAvoidEnv(gym.Env):
    """Follow a prescribed path with a unicycle robot and avoid circular obstacles seen only by a camera.

    ## Description

    A wheeled robot with unicycle kinematics (Eq. 3 of "Vision-Based Obstacle Avoidance of Wheeled
    Robots Using Fast Estimation") must follow a prescribed planar path (G2 quintic segments) to its
    end while keeping out of the danger zones ``L_i + d`` around circular obstacles. The obstacles are
    perceived only through a monocular pinhole camera that gives, per obstacle, the bearing ``beta``
    and the subtended angle ``alpha`` (Eq. 14) with noise and out-of-frame drop-outs (Eq. 33): never
    range, position or size. Measurements are grouped in track slots, each bound to one obstacle while
    it is tracked, so an agent can associate them over time and estimate range from motion.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, mapped affinely onto the input limits and held for one step ``dt``:

    | index | action | maps to | default range |
    |---|---|---|---|
    | 0 | speed | ``v = v_min + (a0 + 1) (v_max - v_min) / 2`` | 0 to 2 m/s |
    | 1 | yaw rate | ``r = a1 r_max`` | -1.5 to 1.5 rad/s |

    Actions outside ``[-1, 1]`` are clipped. An action must be two real numbers of shape ``(2,)`` (an
    array of integers or floats, or a sequence of two numbers): any other shape (``(1, 2)``,
    ``(2, 1)``), strings, complex or object arrays, NaN or infinite values raise a one-line
    ``ValueError`` and leave the state unchanged.

    ## Observation Space

    ``Dict`` of float32 arrays with finite bounds, fresh arrays every step:

    * ``camera`` ``(5 n_slots,)``: per track slot ``[s, alpha, beta, time_since_seen, track_age]``,
      slot after slot (``obs["camera"].reshape(n_slots, 5)`` restores the table; flat so that SB3's
      ``MultiInputPolicy`` takes it as is):
      ``s`` 1 when the slot's obstacle is measured this frame (Eq. 33), else 0; ``alpha`` subtended angle
      (rad, ``[0, pi]``) and ``beta`` bearing (rad, ``psi - lambda``, positive for obstacles to the right),
      both 0 when ``s = 0``; ``time_since_seen`` (s, capped; the cap on a free slot); ``track_age`` (s
      since the slot was bound to its obstacle; it restarts at 0 when a slot is reassigned).
    * ``ego`` ``(5,)``: odometry ``[x, y, psi, v, r]`` (m, m, rad, m/s, rad/s).
    * ``path`` ``(3 + 2 K,)``: ``[cross_track, heading_error, progress, x_1, y_1, ..., x_K, y_K]``:
      signed cross-track error (m, positive left of the path), heading error ``psi - psi_P`` (rad),
      progress ``s / length``, and ``K`` path points ahead (every ``preview_spacing`` m of arclength
      from the closest point) in the robot frame (m). The closest point ``s`` is found globally at
      reset, then tracked: each step it is the robot's projection onto the path near the previous
      one (:func:`~vision_avoid_env.core.tracking.track`), so it never jumps to another branch of a
      winding path.

    Nothing in it reveals obstacle range, position or size.

    ## Rewards

    Per step, reported term by term in ``info["rewards"]``:

    * ``progress``: ``w_progress * (s_t+1 - s_t)``, arclength gained along the prescribed path;
    * ``cross_track``: ``-w_cross_track * |cross_track| * dt``;
    * ``danger``: ``-w_danger * cost * dt``, ``cost`` 1 while inside any true danger zone ``L_i + d``;
    * ``collision``: ``-w_collision`` on the step the robot disc touches an obstacle;
    * ``success``: ``+w_success`` on the step the goal is reached.

    ## Starting State

    The robot starts at rest at the path's start pose. ``VisionAvoid-v1`` draws a procedural scenario
    from ``np_random`` at every reset (deterministic for a seed); ``VisionAvoidPaper-v1`` uses the
    paper's Sec. IV scenario. ``reset(options={"scenario": ...})`` accepts a :class:`Scenario`, or a
    mapping with ``waypoints`` (list of ``(x, y, psi[, kappa])``), ``centres`` and ``radii``; and
    ``options={"start_pose": (x, y, psi)}`` moves the start. A start (the path's or ``start_pose``)
    whose robot disc touches an obstacle, or that lies within ``goal_tolerance`` of the goal (a
    closed path), is refused with a one-line ``ValueError``: such an episode would end at its first
    step.

    ## Episode End

    Terminates on collision (robot disc of radius ``robot.radius`` touches an obstacle) or when the
    robot is within ``goal_tolerance`` of the path's end (success). Truncates when the time exceeds
    ``time_limit_factor * length / nominal_speed`` or the cross-track error exceeds ``corridor``.
    That time limit is the only one: ``gym.make`` adds no ``TimeLimit`` wrapper of a fixed number of
    steps (which would cut episodes short for a small ``dt``), and a snapshot (:meth:`get_state`)
    holds the step count with the rest of the state.
    After an episode has ended (``terminated`` or ``truncated``), ``step`` raises
    :class:`gymnasium.error.ResetNeeded` until ``reset`` (as before the first reset): an ended episode
    does not go on paying rewards. The env enforces this order itself, so ``gym.make`` adds no
    ``OrderEnforcing`` wrapper either, nor Gymnasium's passive checker (which wants a reset through
    it before the first step): a :meth:`set_state` on a never-reset ``gym.make`` env is ready to
    step. Through wrappers that keep state of their own, ``reset(options={"state": snapshot})``
    restores a snapshot as a reset does (each wrapper sees a reset) and returns the restored state's
    observation and info.
    ``info`` carries ``is_success``, ``collision``, ``cost``, ``clearance`` (m to the nearest obstacle
    surface, robot disc excluded), ``cross_track_error``, ``progress``, ``time`` and ``rewards``; ``reset``
    puts the prescribed :class:`~vision_avoid_env.paths.Path` in ``info["path"]``.
    ``info["privileged"]`` holds ground truth for evaluation and privileged (oracle) agents only:
    obstacle ``centres``, ``radii``, ``danger_radii``, the camera truth before noise per obstacle
    (``alpha``, ``beta``, ``range``, ``reason``), ``slot_obstacle`` (which obstacle each slot tracks)
    and the true ``pose``, as a read-only :class:`PrivilegedInfo` mapping.

    Randomness: scenarios at reset, then the camera's noise and drop-outs, all from ``np_random``
    (the camera draws its numbers in blocks of frames, see :mod:`vision_avoid_env.core`): the same
    seed and actions give bit-identical episodes. The simulation is the compiled core with one
    episode (:class:`~vision_avoid_env.core.batch.EpisodeBatch`);
    :class:`~vision_avoid_env.vector_env.VisionAvoidVectorEnv` runs the same core with many and
    reproduces these envs exactly.

    ## Arguments

    ``gym.make("VisionAvoid-v1", render_mode=None, config=None, **overrides)``: ``config`` an
    :class:`~vision_avoid_env.config.EnvConfig` or nested mapping; ``overrides`` nested dicts of any
    config section, e.g. ``camera={"fov_deg": 60, "noise": {"level": 0.05}}``. See
    ``vision_avoid_env.config`` for every parameter, its unit and its range.

    ## Version History

    * v0: initial release. Since then, within v0: a ``start_pose`` heading is wrapped at reset
      (the first observation clipped it before), an obstacle in range but outside the field of view
      occludes (with a narrow view and occlusion on, some farther obstacles are now hidden), and
      the simulation runs in the compiled core. Episodes of the default configurations and their
      procedural scenarios per seed are unchanged.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self, config: EnvConfig | Mapping | None = None, render_mode: str | None = None, **overrides
    ):
        self.config = cfg = make_config(config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / cfg.dt))}
        self.dt = cfg.dt
        self.observation_space = observation_space(cfg)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        sizes = [box.shape[0] for box in self.observation_space.spaces.values()]
        self._split = np.cumsum(sizes)[:-1].tolist()
        self._sim = EpisodeBatch(cfg, 1)
        self._action = np.zeros((1, 2))
        self._results = np.empty((11, 1)), np.empty((5, 1), dtype=bool)  # (the core's, unread)
        self._first = np.zeros(1, dtype=np.int64)
        #: Whether ``np_random`` holds the episode's stream (it was handed out) or the core does.
        self._lent = True
        self.scenario: Scenario | None = None
        self._obstacles = None
        self._n_obstacles = 0
        self._trail: list[tuple[float, float]] = []
        self._renderer = None
        #: Why ``step`` must wait for a reset (before the first one, after an episode ended), or None.
        self._reset_needed: str | None = _NOT_RESET

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: Mapping | None = None):
        """Start an episode; ``options`` may set ``scenario`` and ``start_pose``, or hold a
        :meth:`get_state` snapshot as ``state`` to continue that episode (see the class doc)."""
        if options and "state" in options:
            return self._continue(options, seed)
        super().reset(seed=seed)
        sim = self._sim
        if seed is not None or self._lent:  # the episode goes on from the generator's state
            sim.take(0, super().np_random)
            self._lent = False
        self.scenario = sim.start(self._first, dict(options or {}))[0]
        centres, radii = (_read_only(a) for a in sim.obstacles_of(0))  # (a procedural
        # scenario's objects would draw it again: the batch holds its obstacles)
        danger = _read_only(radii + self.config.task.safety_distance)
        self._obstacles = {
            "centres": centres.reshape(-1, 2),
            "radii": radii,
            "danger_radii": danger,
        }
        self._n_obstacles = radii.size
        pose = sim.pose[0].tolist()
        self._trail = [(pose[L.X], pose[L.Y])]
        self._reset_needed = None
        return self._reset_output()

    def _continue(self, options: Mapping, seed) -> tuple:
        """``reset(options={"state": snapshot})``: :meth:`set_state`, then the reset's output for
        the restored state (its observation, and its info with the reset's keys)."""
        if seed is not None or len(options) > 1:
            raise ValueError("reset option 'state' continues a snapshot: give it alone, no seed")
        self.set_state(options["state"])
        if self.scenario is None:
            raise ValueError(
                "the snapshot is of a never-reset env: there is no episode to continue"
            )
        return self._reset_output()

    def _reset_output(self) -> tuple:
        """The observation and the info (with ``path``, ``scenario``, ``oversize``) a reset returns."""
        sim = self._sim
        info = self._info(sim.pose[0].tolist(), sim.outcome[0].tolist(), sim.flags[0].tolist())
        info["path"] = self.scenario.path
        info["scenario"] = self.scenario.name
        info["oversize"] = self.scenario.oversize
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def step(self, action):
        """Advance one step ``dt`` with the (normalised) action held over it."""
        if self._reset_needed is not None:
            raise gym.error.ResetNeeded(self._reset_needed)
        a = self._action
        a[0] = _action_values(action)
        sim = self._sim
        if self._lent:  # the generator was handed out (np_random): the episode goes on from it
            sim.take(0, super().np_random)
            self._lent = False
        sim.step(a, *self._results)
        pose, outcome, flags = sim.pose[0].tolist(), sim.outcome[0].tolist(), sim.flags[0].tolist()
        if self.render_mode is not None:
            self._trail.append((pose[L.X], pose[L.Y]))
        info = self._info(pose, outcome, flags)
        if self.render_mode == "human":
            self.render()
        terminated, truncated = flags[L.TERMINATED], flags[L.TRUNCATED]
        if terminated or truncated:
            self._reset_needed = _ENDED
        return self._observation(), outcome[L.REWARD], terminated, truncated, info

    @property
    def np_random(self) -> np.random.Generator:
        """The episode's generator (scenarios, camera noise, drop-outs): its state is the
        episode's stream, which the core keeps while the env steps; drawing from it moves the
        episode's numbers, as it would if the env drew through it."""
        rng = super().np_random
        if not self._lent:
            self._sim.give(0, rng)
            self._lent = True
        return rng

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        gym.Env.np_random.fset(self, value)  # (Gymnasium's setter: the seed becomes unknown)
        self._lent = True

    @property
    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose ``(x, y, psi)`` (m, m, rad): ground truth, not for agents."""
        return tuple(self._sim.pose[0, [L.X, L.Y, L.PSI]].tolist())

    @property
    def time(self) -> float:
        """Seconds since the reset."""
        return self._sim.pose[0, L.T].item()

    # ------------------------------------------------------------------ observation and info
    def _observation(self) -> dict[str, np.ndarray]:
        # One fresh float32 buffer per step; the three observation arrays are disjoint views of it
        # (fresh every step, as the API promises).
        buf = self._sim.obs[0].copy()
        a, b = self._split
        return {"camera": buf[:a], "ego": buf[a:b], "path": buf[b:]}

    def _info(self, pose: list, outcome: list, flags: list) -> StepInfo:
        """The info of the state whose ``pose``, ``outcome`` and ``flags`` rows (lists) are given."""
        sim = self._sim
        truth = sim.truth[0, :, : self._n_obstacles].copy()
        xy_psi = (pose[L.X], pose[L.Y], pose[L.PSI])
        frame = (truth, sim.slot_obstacle[0].copy(), xy_psi, self.config.camera.geometry)
        return StepInfo(
            {
                "is_success": flags[L.SUCCESS],
                "collision": flags[L.COLLISION],
                "cost": outcome[L.COST],
                "clearance": outcome[L.CLEARANCE],
                "cross_track_error": pose[L.CROSS],
                "progress": pose[L.S] / pose[L.LENGTH],
                "time": pose[L.T],
                "rewards": RewardTerms(zip(_REWARD_TERMS, outcome[L.R_PROGRESS : L.R_SUCCESS + 1])),
                "privileged": PrivilegedInfo(self._obstacles, frame),
            }
        )

    # ------------------------------------------------------------------ rendering
    def render(self):
        """Top-down view plus a camera strip; ``rgb_array`` returns an (H, W, 3) uint8 image."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        if self.scenario is None:
            raise gym.error.ResetNeeded(_NOT_RESET.replace("step()", "render()"))
        from .render import Renderer, episode_view

        if self._renderer is None:
            self._renderer = Renderer(self.render_mode, self.metadata["render_fps"])
        return self._renderer.draw(
            episode_view(self._sim, 0, self.config, self.scenario, self._trail)
        )

    # ------------------------------------------------------------------ save and restore
    def __getstate__(self) -> dict:
        """What ``pickle`` and ``copy.deepcopy`` copy: everything but the renderer (a window or
        drawing surfaces; the copy opens its own at its first ``render``)."""
        return {k: v for k, v in self.__dict__.items() if k != "_renderer"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._renderer = None

    def get_state(self) -> bytes:
        """A snapshot of the whole simulation (pose, time, step count, scenario, camera, drop-out
        and track-slot state, the random generator, whether a reset is needed): :meth:`set_state` on
        it continues bit for bit from here.

        The snapshot is a pickle: give :meth:`set_state` only bytes you produced (unpickling
        untrusted bytes can run arbitrary code).
        """
        return pickle.dumps({k: v for k, v in self.__dict__.items() if k not in _NOT_IN_SNAPSHOT})

    def set_state(self, state: bytes) -> None:
        """Restore a snapshot of :meth:`get_state` (of an env with the same configuration); this
        env keeps its own ``render_mode``, renderer and ``spec``. ``state`` is unpickled: trusted
        bytes only."""
        try:
            saved = pickle.loads(state)
        except Exception as exc:  # noqa: BLE001 - any unpickling failure is one bad-input error
            raise ValueError(f"not an env state snapshot ({type(exc).__name__})") from None
        if not isinstance(saved, dict) or saved.get("config") != self.config:
            raise ValueError("the snapshot is of an env with another configuration")
        sim = saved.get("_sim")
        if not isinstance(sim, EpisodeBatch) or sim.layout != self._sim.layout:
            raise ValueError(
                "the snapshot was made by another version of the simulation core (its state "
                "arrays differ): snapshots do not carry across versions"
            )
        self.__dict__.update(saved)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def observation_space(cfg: EnvConfig) -> spaces.Dict:
    """The ``Dict`` observation space of a config (``camera``, ``ego``, ``path`` float32 boxes)."""
    return spaces.Dict(
        {
            key: spaces.Box(low, high, dtype=np.float32)
            for key, (low, high) in observation_bounds(cfg).items()
        }
    )


_REWARD_TERMS = L.REWARD_TERMS
#: Why ``step`` refuses before the first reset, and after an episode ended.
_NOT_RESET = "call reset() before step()"
_ENDED = "the episode has ended (terminated or truncated): call reset() before step()"
#: Attributes a :meth:`VisionAvoidEnv.get_state` snapshot leaves out: the env's own, not the episode's.
_NOT_IN_SNAPSHOT = frozenset({"_renderer", "render_mode", "spec"})


class StepInfo(dict):
    """The ``info`` of a step or reset: a plain, mutable dict (wrappers add keys to it) whose deep
    copy shares the values that cannot change.

    Stable-Baselines3's vec envs deep-copy every step's ``info``; a generic deep copy of this one
    makes about twenty calls per step (each key and each float). Here a copy is a new
    ``StepInfo`` holding the same immutable values (numbers, strings, :class:`RewardTerms`,
    :class:`PrivilegedInfo`) and deep copies of anything else (the reset's path, what a wrapper
    put in): what ``copy.deepcopy`` of a dict gives, in one call.
    """

    def __deepcopy__(self, memo) -> StepInfo:
        shared = _SHARED_IN_COPIES
        return StepInfo(
            {
                key: value if type(value) in shared else copy.deepcopy(value, memo)
                for key, value in self.items()
            }
        )


class RewardTerms(dict):
    """``info["rewards"]``: the step's reward term by term (floats), a dict that refuses changes.

    Immutable, so copying returns it (SB3's vec envs deep-copy every step's ``info``).
    """

    def _read_only(self, *args, **kwargs):
        raise TypeError("info['rewards'] is read-only")

    __setitem__ = __delitem__ = __ior__ = _read_only
    clear = pop = popitem = setdefault = update = _read_only

    def __copy__(self) -> RewardTerms:
        return self

    def __deepcopy__(self, memo) -> RewardTerms:
        return self

    def __reduce__(self):
        return (RewardTerms, (dict(self),))


class PrivilegedInfo(Mapping):
    """``info["privileged"]``: one frame's ground truth, read-only.

    Keys ``centres``, ``radii``, ``danger_radii``, ``pose`` and, from the frame, ``alpha``,
    ``beta`` (noise-free Eq. 14 angles, rad), ``range`` (m), ``reason`` (int8 codes of
    :mod:`vision_avoid_env.camera`) per obstacle and ``slot_obstacle`` (which obstacle each slot
    tracks, -1 for a free slot). Arrays are copies taken at the step (the obstacles' fixed for the
    episode), handed out as read-only views. Nothing in it can change, so copying returns the
    object itself: Stable-Baselines3's vec envs deep-copy every step's ``info``, and copying this
    truth took about a quarter of PPO's ``learn`` time. Equality compares the values (arrays
    element-wise); pickling stores the values.
    """

    __slots__ = ("_values", "_frame", "_angles")
    #: Keys read from the frame's truth, and its row for each.
    TRUTH_ROWS = {"range": L.Z, "reason": L.REASON}
    #: Keys of the frame: the angles, Eq. (14) of every obstacle at the frame's pose computed
    #: when read (the core computes them only within the sensor range), and the truth's.
    FRAME_KEYS = ("alpha", "beta", *TRUTH_ROWS)

    def __init__(self, values: dict, frame=None):
        # frame: (truth (4, n), slot_obstacle, pose, the camera's geometry)
        self._values, self._frame = values, frame
        self._angles = None  # (alpha, beta, z) of every obstacle, at the first read of an angle

    def __getitem__(self, key):
        frame = self._frame
        if frame is not None and key in ("alpha", "beta"):
            if self._angles is None:
                values = self._values
                self._angles = true_angles(*frame[2], values["centres"], values["radii"], frame[3])
            value = self._angles[key == "beta"]
        elif frame is not None and key in self.TRUTH_ROWS:
            value = frame[0][self.TRUTH_ROWS[key]]
            if key == "reason":
                value = value.astype(np.int8)
        elif frame is not None and key == "slot_obstacle":
            value = frame[1]
        elif frame is not None and key == "pose":
            value = frame[2]
        else:
            value = self._values[key]
        if type(value) is np.ndarray:
            value = value.view()
            value.flags.writeable = False
        return value

    def __iter__(self):
        yield from self._values
        if self._frame is not None:
            yield "pose"
            yield from self.FRAME_KEYS
            yield "slot_obstacle"

    def __len__(self) -> int:
        return len(self._values) + (len(self.FRAME_KEYS) + 2 if self._frame is not None else 0)

    def __eq__(self, other) -> bool:
        if not isinstance(other, Mapping) or self.keys() != other.keys():
            return False
        return all(np.array_equal(self[key], other[key]) for key in self)

    __hash__ = None

    def __copy__(self) -> PrivilegedInfo:
        return self

    def __deepcopy__(self, memo) -> PrivilegedInfo:
        return self

    def __reduce__(self):
        return (PrivilegedInfo, ({key: self[key] for key in self},))

    def __repr__(self) -> str:
        return f"PrivilegedInfo({ {key: self[key] for key in self}!r})"


#: Types of the immutable values a :class:`StepInfo` copy shares with the original.
_SHARED_IN_COPIES = frozenset({bool, int, float, str, type(None), RewardTerms, PrivilegedInfo})


def _read_only(values) -> np.ndarray:
    """A read-only float copy of ``values`` (the episode's obstacle arrays)."""
    out = np.array(values, dtype=float)
    out.setflags(write=False)
    return out


#: dtype kinds of a real-valued action: signed and unsigned integers, floats.
_REAL_KINDS = frozenset("iuf")


def _action_values(action) -> tuple[float, float]:
    """The two entries of an action as floats (the core clips them to [-1, 1] and refuses
    non-finite ones); a one-line ValueError unless real numbers of shape (2,), the shape and
    dtype rules of ``Box.contains`` without its bounds (out-of-range values are clipped)."""
    if type(action) is not np.ndarray:
        try:
            action = np.asarray(action)
        except (TypeError, ValueError):  # ragged sequences
            action = np.asarray(action, dtype=object)
    if action.shape != (2,) or action.dtype.kind not in _REAL_KINDS:
        raise ValueError(
            f"an action is 2 real numbers of shape (2,), got shape {action.shape} of "
            f"dtype {action.dtype}"
        )
    a0, a1 = action.tolist()
    return a0, a1
