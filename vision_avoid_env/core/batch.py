"""The state of N episodes (:class:`EpisodeBatch`) and the parameters the kernels read.

The batch loads episodes (:meth:`EpisodeBatch.load`: scenario, start pose, the drop-out model's
initial state and the start of the camera's random numbers, drawn from the episode's stream),
takes their first frame (:meth:`EpisodeBatch.first_frames`) and steps them
(:meth:`EpisodeBatch.step`); the single and the vector env are front ends on it. Each episode's
random stream lives in the batch (``streams``); a front end hands a ``numpy.random.Generator``'s
state in (:meth:`EpisodeBatch.take`) and reads it back out (:meth:`EpisodeBatch.give`).
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from ..config import EnvConfig
from ..dropout import dropout_from_config
from ..scenarios import (
    MAX_ATTEMPTS,
    MAX_TABLE_POINTS,
    Scenario,
    drawn_scenarios,
    episode_start,
    generator_parameters,
    refusal,
)
from . import layout as L
from .episode import (
    gather_outcomes,
    reset_frames,
    start_episode,
    start_procedural,
    step_episodes,
)
from .noise import noise_parameters
from .pcg64 import N_STREAM, restore, stream_of
from .quintic import INTERVALS, N_NODE
from .slots import TIME_SLACK
from .tracking import DISTINCT
from .unicycle import wrap_angle

#: Half-width (m) of the window around s = 0 searched for a start on a tabulated path's first
#: sample (as :meth:`~vision_avoid_env.paths.Path.project`'s default window).
PROJECTION_WINDOW = 5.0
#: Bound of the odometry position in the observation (m).
WORLD_BOUND = 1.0e4


def observation_bounds(cfg: EnvConfig) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``(low, high)`` float32 bounds of the observation parts ``camera``, ``ego``, ``path``."""
    cam = cfg.camera
    cap = cam.max_time_since_seen
    k = cfg.observation.preview_points
    preview_bound = 2.0 * cfg.task.corridor + cfg.observation.preview_spacing * k + 1.0
    cam_low = np.tile(np.array([0.0, 0.0, -math.pi, 0.0, 0.0], dtype=np.float32), cam.n_slots)
    cam_high = np.tile(np.array([1.0, math.pi, math.pi, cap, cap], dtype=np.float32), cam.n_slots)
    v_lim, r_lim = cfg.robot.v_max, cfg.robot.r_max
    ego_high = np.array([WORLD_BOUND, WORLD_BOUND, math.pi, v_lim, r_lim], dtype=np.float32)
    ego_low = np.array([-WORLD_BOUND, -WORLD_BOUND, -math.pi, 0.0, -r_lim], dtype=np.float32)
    path_high = np.concatenate(
        ([2.0 * cfg.task.corridor, math.pi, 1.0], np.full(2 * k, preview_bound))
    ).astype(np.float32)
    path_low = -path_high
    path_low[2] = 0.0
    return {
        "camera": (cam_low, cam_high),
        "ego": (ego_low, ego_high),
        "path": (path_low, path_high),
    }


def parameters(cfg: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """The float and integer parameter vectors ``pf``, ``pi`` of a config (see the layout)."""
    cam, robot, task, w = cfg.camera, cfg.robot, cfg.task, cfg.reward
    dropout = dropout_from_config(cam.dropout, cfg.dt)
    pf = np.zeros(L.N_PF)
    pf[L.DT] = cfg.dt
    pf[L.V_MID] = 0.5 * (robot.v_max + robot.v_min)
    pf[L.V_HALF] = 0.5 * (robot.v_max - robot.v_min)
    pf[L.R_MAX] = robot.r_max
    pf[L.ROBOT_RADIUS], pf[L.SAFETY] = robot.radius, task.safety_distance
    pf[L.GOAL_TOL2], pf[L.CORRIDOR] = task.goal_tolerance**2, task.corridor
    pf[L.W_PROGRESS], pf[L.W_CROSS_TRACK], pf[L.W_DANGER] = w.progress, w.cross_track, w.danger
    pf[L.W_COLLISION], pf[L.W_SUCCESS] = w.collision, w.success
    pf[L.SENSOR_RANGE] = cam.sensor_range
    fov = math.radians(cam.fov_deg)
    pf[L.HALF_FOV] = 0.5 * fov if fov < 2.0 * math.pi else math.inf
    pf[L.TIME_CAP] = cam.max_time_since_seen
    pf[L.RELEASE_AFTER] = cam.track_timeout + TIME_SLACK
    pf[L.P_LOSS], pf[L.P_RECOVER], pf[L.P_LOSE] = dropout.p, dropout.p_recover, dropout.p_lose
    pf[L.LOSS_FRACTION] = dropout.loss_fraction
    noise, pf[L.NOISE_SCALE], pf[L.NOISE_SHIFT] = noise_parameters(cam.noise.model, cam.noise.level)
    pi = np.zeros(L.N_PI, dtype=np.int64)
    pi[L.GEOMETRY] = L.GEOMETRY_CODES[cam.geometry]
    pi[L.OCCLUSION] = cam.occlusion
    pi[L.NOISE] = noise
    pi[L.DROPOUT_KIND] = L.DROPOUT_CODES[dropout.kind]
    pi[L.FRAMES_PER_PERIOD] = dropout.frames_per_period
    pi[L.LOST_FRAMES] = dropout.lost_frames_per_period
    pi[L.N_SLOTS] = cam.n_slots
    return pf, pi


class EpisodeBatch:
    """N episodes of one config as a structure of arrays (:mod:`~vision_avoid_env.core.layout`).

    ``obs`` (float32, (N, size)) holds every episode's current observation (camera rows, ego,
    path, as the observation space concatenates them); ``outcome`` and ``flags`` the last step's
    reward terms and ends. The arrays are the batch's: front ends copy what they hand out.
    """

    def __init__(self, config: EnvConfig, n: int, max_steps: int | None = None):
        self.config = cfg = config
        self.n = n
        self.pf, self.pi = parameters(cfg)
        self.gp = generator_parameters(cfg.scenario, cfg.task, cfg.robot.radius)
        self.pi[L.MAX_STEPS] = max_steps or 0  # truncation after this many steps (0: none)
        bounds = observation_bounds(cfg).values()
        self.low = np.concatenate([lo for lo, _ in bounds])
        self.high = np.concatenate([hi for _, hi in bounds])
        k = cfg.observation.preview_points
        self.distances = cfg.observation.preview_spacing * np.arange(1.0, k + 1)
        s = cfg.camera.n_slots
        self.pose = np.zeros((n, L.N_POSE))
        self.counts = np.zeros((n, L.N_COUNTS), dtype=np.int64)
        self.slot_obstacle = np.full((n, s), -1, dtype=np.int64)
        self.slot_times = np.zeros((n, s, 2))
        self.obs = np.zeros((n, self.low.size), dtype=np.float32)
        self.outcome = np.zeros((n, L.N_OUTCOME))
        self.flags = np.zeros((n, 4), dtype=bool)
        self.table = np.full((n, 2, 3), np.nan)  # (not computed: see the layout's FILLED)
        self.segments = np.zeros((n, 0, 6, 6))
        self.nodes = np.zeros((n, 0, INTERVALS + 1, N_NODE))
        self.streams = np.zeros((n, 2, N_STREAM), dtype=np.uint64)
        # what start_procedural reports of each draw (generator state; spacing, size, oversize
        # bits), of a refusal or of a scenario too large for the arrays
        self.drawn_from = np.zeros((n, N_STREAM), dtype=np.uint64)
        self.drawn = np.zeros((n, 3))
        self.report = np.zeros(5)
        self.cam = np.zeros(N_STREAM, dtype=np.uint64)  # a camera stream's words (scratch)
        self._arrays = None
        self.n_max = 0
        self.obstacles = np.zeros((n, 0, 3))
        self.dropout_state = np.zeros((n, 0, 2), dtype=np.int64)
        self.obstacle_slot = np.zeros((n, 0), dtype=np.int64)
        self.truth = np.zeros((n, 4, 0))
        self._obstacle_arrays(max(cfg.scenario.n_obstacles_max, 1))
        self.scenarios: list[Scenario | None] = [None] * n  # (each episode's)
        self.everyone = np.arange(n, dtype=np.int64)

    def _obstacle_arrays(self, n_max: int) -> None:
        """Grow the per-obstacle arrays to ``n_max`` obstacles (keeping their content)."""
        if n_max <= self.n_max:
            return
        self.obstacles = _grown(self.obstacles, 1, n_max)
        self.dropout_state = _grown(self.dropout_state, 1, n_max)
        self.obstacle_slot = _grown(self.obstacle_slot, 1, n_max, fill=-1)
        self.truth = _grown(self.truth, 2, n_max)
        n = self.n
        self.u = np.zeros((n, 3, n_max))  # each episode's numbers of a frame (scratch)
        self.n_max = n_max
        self._arrays = None

    def _table_width(self, width: int) -> None:
        """Grow the path tables to hold ``width`` samples, with a quarter more: a batch's first
        reset sizes them by its longest path, which a later one exceeds once in about N draws,
        and a grown table is a copy of every episode's (75 MB at N = 1024)."""
        if width > self.table.shape[1]:
            wider = int(1.25 * max(width, self.table.shape[1]))
            self.table = _grown(self.table, 1, wider, fill=np.nan)
            self._arrays = None

    def _chain_length(self, m: int) -> None:
        """Grow the path chains to ``m`` segments."""
        if m > self.segments.shape[1]:
            self.segments = _grown(self.segments, 1, m)
            self.nodes = _grown(self.nodes, 1, m)
            self._arrays = None

    # ------------------------------------------------------------------ episodes
    def take(self, i: int, rng: np.random.Generator) -> None:
        """Episode ``i``'s stream continues from ``rng``'s state (a PCG64 generator)."""
        self.streams[i, L.GEN] = stream_of(rng)

    def give(self, i: int, rng: np.random.Generator) -> None:
        """Set ``rng``'s state to episode ``i``'s stream (what it would draw next)."""
        restore(rng, self.streams[i, L.GEN])

    def stream(self, i: int) -> np.ndarray:
        """Episode ``i``'s generator stream (a view: kernels that draw from it move it)."""
        return self.streams[i, L.GEN]

    def start(self, episodes: np.ndarray, options: dict) -> list:
        """Start new episodes in ``episodes`` (int64 array) and take their first frames; returns
        their scenarios. Each is that of ``options`` (``scenario``, ``start_pose``), else the
        config's: the paper's, or a procedural one drawn from the episode's stream
        (:func:`~vision_avoid_env.scenarios.episode_start`)."""
        if options or self.config.scenario.kind == "paper":
            scenarios = []
            for i in episodes.tolist():
                scenario, start = episode_start(options, self.config, self.stream(i))
                self.load(i, scenario, start)
                scenarios.append(scenario)
            self.first_frames(episodes)
            return scenarios
        return self._start_procedural(episodes)

    def _start_procedural(self, episodes: np.ndarray) -> list:
        """Draw procedural scenarios into ``episodes``, load them from their path start and take
        their first frames in one kernel call (:func:`~vision_avoid_env.core.episode.start_procedural`;
        another after growing an array a scenario did not fit); their scenario objects draw them
        again when first read (:func:`~vision_avoid_env.scenarios.drawn_scenarios`)."""
        cfg = self.config
        factor, speed = cfg.task.time_limit_factor, cfg.robot.nominal_speed
        k, started = episodes.shape[0], 0
        while started < k:
            count = start_procedural(
                episodes, started, self.gp, MAX_ATTEMPTS, MAX_TABLE_POINTS, factor, speed,
                self.drawn_from, self.drawn, self.report, *self._kernel_arrays(),
            )  # fmt: skip
            if count < 0:
                outcome, refused, longest = self.report[0], self.report[1:4], self.report[4]
                raise refusal(int(outcome), refused.astype(int), longest, cfg.scenario, cfg.task)
            started += count
            if started < k:  # (a scenario larger than the arrays hold)
                size, m, n = (int(v) for v in self.report[:3])
                self._table_width(size)
                self._chain_length(m)
                self._obstacle_arrays(n)
        scenarios = drawn_scenarios(self.drawn_from[:k].tobytes(), self.gp, self.drawn[:k].tolist())
        for i, scenario in zip(episodes.tolist(), scenarios):
            self.scenarios[i] = scenario
        return scenarios

    def load(self, i: int, scenario, start_pose=None) -> None:
        """Start episode ``i`` on ``scenario`` at rest, from the path start or ``start_pose``
        ``(x, y, psi)``; draws the drop-out state from the episode's stream and starts its camera
        numbers."""
        cfg = self.config
        path = scenario.path
        centres = np.asarray(scenario.centres, dtype=float).reshape(-1, 2)
        radii = np.asarray(scenario.radii, dtype=float).reshape(-1)
        n = radii.shape[0]
        size = path.x.size
        self._obstacle_arrays(n)
        self._table_width(size)
        self.scenarios[i] = scenario
        if start_pose is None:  # from the path start the closest point is s = 0: a local search
            start = (path.x.item(0), path.y.item(0), path.psi.item(0))
            lo, hi = 0, min(size, int(PROJECTION_WINDOW / path.ds) + 2)
        else:
            start = (start_pose[0], start_pose[1], wrap_angle(start_pose[2]))
            lo, hi = 0, size
        time_limit = cfg.task.time_limit_factor * path.length / cfg.robot.nominal_speed
        if not start_episode(
            i, path.x, path.y, path.psi, path.ds, path.length, centres, radii,
            np.array(start), lo, hi, time_limit, self.pf, self.pi, self.pose, self.counts,
            self.table, self.obstacles, self.dropout_state, self.obstacle_slot,
            self.slot_obstacle, self.slot_times, self.truth, self.streams,
        ):  # fmt: skip
            raise ValueError(DISTINCT)

    def _kernel_arrays(self) -> tuple:
        if self._arrays is None:  # (rebuilt when an array grows)
            self._arrays = self._arrays_now()
        return self._arrays

    def _arrays_now(self) -> tuple:
        return (
            self.pf, self.pi, self.distances, self.low, self.high, self.pose, self.counts,
            self.obstacles, self.dropout_state, self.obstacle_slot, self.slot_obstacle,
            self.slot_times, self.table, self.segments, self.nodes, self.streams, self.truth,
            self.obs, self.outcome, self.flags, self.u, self.cam,
        )  # fmt: skip

    def first_frames(self, episodes: np.ndarray) -> None:
        """Take the first camera frame of the just loaded ``episodes`` (int array)."""
        reset_frames(episodes, *self._kernel_arrays())

    def step(self, actions: np.ndarray, values: np.ndarray, ends: np.ndarray, episodes=None) -> int:
        """Step ``episodes`` (int64 indices; all by default) with ``actions`` (float64, (N, 2));
        the results of every episode go into ``values`` (11, N) and ``ends`` (bool, (5, N)) as
        :func:`~vision_avoid_env.core.episode.gather_outcomes` writes them. Returns how many are
        done."""
        done = step_episodes(
            self.everyone if episodes is None else episodes, actions, *self._kernel_arrays(),
            values, ends,
        )  # fmt: skip
        if done < 0:
            raise ValueError("actions must be finite")
        return done

    def gather(self, values: np.ndarray, ends: np.ndarray) -> int:
        """The results of every episode's last step or reset into ``values`` and ``ends`` (as
        :meth:`step`); returns how many are done."""
        return gather_outcomes(self.pose, self.outcome, self.flags, values, ends)

    # ------------------------------------------------------------------ reading
    def obstacles_of(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Episode ``i``'s obstacle centres (n, 2) and radii (n,), m (views of its rows)."""
        rows = self.obstacles[i, : self.counts[i, L.N_OBSTACLES]]
        return rows[:, L.CX : L.CY + 1], rows[:, L.RADIUS]

    @property
    def layout(self) -> str:
        """A digest of the batch's structure: the column indices of
        :mod:`~vision_avoid_env.core.layout` and each array's name, dtype and rank. A snapshot
        (:meth:`~vision_avoid_env.env.VisionAvoidEnv.get_state`) made by a core of another structure
        has another digest, and is refused in one line instead of failing at the next step."""
        columns = sorted((k, repr(v)) for k, v in vars(L).items() if k.isupper())
        arrays = sorted(
            (k, v.dtype.str, v.ndim) for k, v in vars(self).items() if isinstance(v, np.ndarray)
        )
        return hashlib.sha256(repr((columns, arrays)).encode()).hexdigest()[:16]

    @property
    def nbytes(self) -> int:
        """Bytes held by the state arrays."""
        return sum(a.nbytes for a in self._kernel_arrays() if isinstance(a, np.ndarray))


def _grown(a: np.ndarray, axis: int, size: int, fill=0) -> np.ndarray:
    """``a`` with its ``axis`` grown to ``size`` (``fill`` after its content)."""
    shape = list(a.shape)
    shape[axis] = size
    out = np.full(shape, fill, dtype=a.dtype)
    out[(slice(None),) * axis + (slice(0, a.shape[axis]),)] = a
    return out
