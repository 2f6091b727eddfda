"""The VisionAvoid Gymnasium environment: path following with vision-only obstacle avoidance."""

from __future__ import annotations

import math
from collections.abc import Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .camera import Camera, make_dropout
from .config import EnvConfig, make_config
from .paths import Path, Waypoint
from .scenarios import Scenario, paper_scenario, procedural_scenario
from .unicycle import arc_step, wrap_angle

#: Columns of the ``camera`` observation, one row per track slot.
CAMERA_COLUMNS = ("s", "alpha", "beta", "time_since_seen", "track_age")
#: Columns of the ``ego`` observation (on-board odometry).
EGO_COLUMNS = ("x", "y", "psi", "v", "r")
#: Bound of the odometry position in the observation (m).
WORLD_BOUND = 1.0e4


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

    Actions outside ``[-1, 1]`` are clipped; NaN or infinite actions raise ``ValueError`` and leave the
    state unchanged.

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
      from the closest point) in the robot frame (m).

    Nothing in it reveals obstacle range, position or size.

    ## Rewards

    Per step, reported term by term in ``info["rewards"]``:

    * ``progress``: ``w_progress * (s_t+1 - s_t)``, arclength gained along the prescribed path;
    * ``cross_track``: ``-w_cross_track * |cross_track| * dt``;
    * ``danger``: ``-w_danger * cost * dt``, ``cost`` 1 while inside any true danger zone ``L_i + d``;
    * ``collision``: ``-w_collision`` on the step the robot disc touches an obstacle;
    * ``success``: ``+w_success`` on the step the goal is reached.

    ## Starting State

    The robot starts at rest at the path's start pose. ``VisionAvoid-v0`` draws a procedural scenario
    from ``np_random`` at every reset (deterministic for a seed); ``VisionAvoidPaper-v0`` uses the
    paper's Sec. IV scenario. ``reset(options={"scenario": ...})`` accepts a :class:`Scenario`, or a
    mapping with ``waypoints`` (list of ``(x, y, psi[, kappa])``), ``centres`` and ``radii``; and
    ``options={"start_pose": (x, y, psi)}`` moves the start.

    ## Episode End

    Terminates on collision (robot disc of radius ``robot.radius`` touches an obstacle) or when the
    robot is within ``goal_tolerance`` of the path's end (success). Truncates when the time exceeds
    ``time_limit_factor * length / nominal_speed`` or the cross-track error exceeds ``corridor``.
    ``info`` carries ``is_success``, ``collision``, ``cost``, ``clearance`` (m to the nearest obstacle
    surface, robot disc excluded), ``cross_track_error``, ``progress``, ``time`` and ``rewards``; ``reset``
    puts the prescribed :class:`~vision_avoid_env.paths.Path` in ``info["path"]``.
    ``info["privileged"]`` holds ground truth for evaluation and privileged (oracle) agents only:
    obstacle ``centres``, ``radii``, ``danger_radii``, the camera truth before noise per obstacle
    (``alpha``, ``beta``, ``range``, ``reason``) and ``slot_obstacle`` (which obstacle each slot tracks).

    ## Arguments

    ``gym.make("VisionAvoid-v0", render_mode=None, config=None, **overrides)``: ``config`` an
    :class:`~vision_avoid_env.config.EnvConfig` or nested mapping; ``overrides`` nested dicts of any
    config section, e.g. ``camera={"fov_deg": 60, "noise": {"level": 0.05}}``. See
    ``vision_avoid_env.config`` for every parameter, its unit and its range.

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self, config: EnvConfig | Mapping | None = None, render_mode: str | None = None, **overrides
    ):
        self.config = make_config(config, **overrides)
        cfg = self.config
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / cfg.dt))}
        self.dt = cfg.dt
        self._v_mid = 0.5 * (cfg.robot.v_max + cfg.robot.v_min)
        self._v_half = 0.5 * (cfg.robot.v_max - cfg.robot.v_min)
        self._r_max = cfg.robot.r_max
        cam = cfg.camera
        self.camera = Camera(
            geometry=cam.geometry,
            sensor_range=cam.sensor_range,
            fov=math.radians(cam.fov_deg),
            occlusion=cam.occlusion,
            noise_model=cam.noise.model,
            noise_level=cam.noise.level,
            dropout=_dropout_from_config(cam.dropout, cfg.dt),
            n_slots=cam.n_slots,
            track_timeout=cam.track_timeout,
            max_time_since_seen=cam.max_time_since_seen,
        )
        k = cfg.observation.preview_points
        self._preview_distances = cfg.observation.preview_spacing * np.arange(1, k + 1)
        preview_bound = 2.0 * cfg.task.corridor + float(self._preview_distances[-1]) + 1.0
        cap = cam.max_time_since_seen
        cam_low = np.tile(np.array([0.0, 0.0, -math.pi, 0.0, 0.0], dtype=np.float32), cam.n_slots)
        cam_high = np.tile(
            np.array([1.0, math.pi, math.pi, cap, cap], dtype=np.float32), cam.n_slots
        )
        v_lim, r_lim = cfg.robot.v_max, cfg.robot.r_max
        ego_high = np.array([WORLD_BOUND, WORLD_BOUND, math.pi, v_lim, r_lim], dtype=np.float32)
        ego_low = np.array([-WORLD_BOUND, -WORLD_BOUND, -math.pi, 0.0, -r_lim], dtype=np.float32)
        path_high = np.concatenate(
            ([2.0 * cfg.task.corridor, math.pi, 1.0], np.full(2 * k, preview_bound))
        ).astype(np.float32)
        path_low = -path_high
        path_low[2] = 0.0
        self.observation_space = spaces.Dict(
            {
                "camera": spaces.Box(cam_low, cam_high, dtype=np.float32),
                "ego": spaces.Box(ego_low, ego_high, dtype=np.float32),
                "path": spaces.Box(path_low, path_high, dtype=np.float32),
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._bounds = {
            key: (box.low, box.high) for key, box in self.observation_space.spaces.items()
        }
        self.scenario: Scenario | None = None
        self._renderer = None

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: Mapping | None = None):
        """Start an episode; ``options`` may set ``scenario`` and ``start_pose`` (see the class doc)."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"scenario", "start_pose"}
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {sorted(unknown)}; known: ['scenario', 'start_pose']"
            )
        cfg = self.config
        self.scenario = self._scenario_from(options.get("scenario"))
        self.scenario.validate(cfg.robot.radius, cfg.task.goal_tolerance)
        path = self.scenario.path
        self._path = path
        self._centres = np.asarray(self.scenario.centres, dtype=float)
        self._radii = np.asarray(self.scenario.radii, dtype=float)
        self._danger = self._radii + cfg.task.safety_distance
        self._contact = self._radii + cfg.robot.radius
        start = options.get("start_pose")
        if start is None:
            self._x, self._y, self._psi = float(path.x[0]), float(path.y[0]), float(path.psi[0])
        else:
            self._x, self._y, self._psi = (float(v) for v in start)
        self._v = self._r = 0.0
        self._t = 0.0
        self._steps = 0
        self._proj = path.project(self._x, self._y)
        self._s = self._proj.s
        self._time_limit = cfg.task.time_limit_factor * path.length / cfg.robot.nominal_speed
        self.camera.reset(self.np_random, self._centres, self._radii)
        self._frame = self.camera.frame(self._x, self._y, self._psi, self.np_random)
        self._trail = [(self._x, self._y)]
        obs, info = self._observe(), self._info(rewards=dict.fromkeys(_REWARD_TERMS, 0.0))
        info["path"] = path
        info["scenario"] = self.scenario.name
        info["oversize"] = self.scenario.oversize
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        """Advance one step ``dt`` with the (normalised) action held over it."""
        if self.scenario is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {np.shape(action)}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        a0 = min(max(float(a[0]), -1.0), 1.0)
        a1 = min(max(float(a[1]), -1.0), 1.0)
        cfg = self.config
        self._v = self._v_mid + a0 * self._v_half
        self._r = a1 * self._r_max
        self._x, self._y, psi = arc_step(self._x, self._y, self._psi, self._v, self._r, self.dt)
        self._psi = wrap_angle(psi)
        self._t += self.dt
        self._steps += 1
        s_old = self._s
        self._proj = self._path.project(
            self._x, self._y, s_hint=s_old, window=5.0 + self._v * self.dt
        )
        self._s = self._proj.s
        self._frame = self.camera.frame(self._x, self._y, self._psi, self.np_random)

        dist = np.hypot(self._centres[:, 0] - self._x, self._centres[:, 1] - self._y)
        collision = bool(np.any(dist < self._contact))
        cost = float(np.any(dist < self._danger))
        gx, gy = self._path.x[-1] - self._x, self._path.y[-1] - self._y
        success = (not collision) and bool(gx * gx + gy * gy <= cfg.task.goal_tolerance**2)
        w = cfg.reward
        rewards = {
            "progress": w.progress * (self._s - s_old),
            "cross_track": -w.cross_track * abs(self._proj.cross_track) * self.dt,
            "danger": -w.danger * cost * self.dt,
            "collision": -w.collision if collision else 0.0,
            "success": w.success if success else 0.0,
        }
        terminated = collision or success
        truncated = (not terminated) and bool(
            self._t >= self._time_limit - 1e-9 or abs(self._proj.cross_track) > cfg.task.corridor
        )
        self._trail.append((self._x, self._y))
        info = self._info(
            rewards=rewards, dist=dist, collision=collision, success=success, cost=cost
        )
        if self.render_mode == "human":
            self.render()
        return self._observe(), float(sum(rewards.values())), terminated, truncated, info

    # ------------------------------------------------------------------ observation and info
    def _observe(self) -> dict[str, np.ndarray]:
        f = self._frame
        camera = np.stack((f.s, f.alpha, f.beta, f.time_since_seen, f.track_age), axis=1).reshape(
            -1
        )
        ego = np.array((self._x, self._y, self._psi, self._v, self._r))
        p = self._proj
        preview = self._path.preview(self._x, self._y, self._psi, self._s, self._preview_distances)
        head = (p.cross_track, wrap_angle(self._psi - p.heading), self._s / self._path.length)
        path = np.concatenate((head, preview.reshape(-1)))
        obs = {"camera": camera, "ego": ego, "path": path}
        return {k: np.clip(v, *self._bounds[k]).astype(np.float32) for k, v in obs.items()}

    def _info(self, rewards, dist=None, collision=False, success=False, cost=None) -> dict:
        if dist is None:
            dist = np.hypot(self._centres[:, 0] - self._x, self._centres[:, 1] - self._y)
            cost = float(np.any(dist < self._danger))
        f = self._frame
        clearance = float(np.min(dist - self._radii)) if dist.size else math.inf
        return {
            "is_success": bool(success),
            "collision": bool(collision),
            "cost": cost,
            "clearance": clearance,
            "cross_track_error": self._proj.cross_track,
            "progress": self._s / self._path.length,
            "time": self._t,
            "rewards": rewards,
            "privileged": {
                "centres": self._centres.copy(),
                "radii": self._radii.copy(),
                "danger_radii": self._danger.copy(),
                "alpha": f.alpha_true,
                "beta": f.beta_true,
                "range": f.z_true,
                "reason": f.reason,
                "slot_obstacle": f.slot_obstacle.copy(),
                "pose": (self._x, self._y, self._psi),
            },
        }

    def _scenario_from(self, spec) -> Scenario:
        cfg = self.config
        if spec is None:
            if cfg.scenario.kind == "paper":
                return paper_scenario(cfg.task.l_max)
            return procedural_scenario(self.np_random, cfg.scenario, cfg.task, cfg.robot.radius)
        if isinstance(spec, Scenario):
            return spec
        if isinstance(spec, Mapping):
            missing = {"waypoints", "centres", "radii"} - set(spec)
            if missing:
                raise ValueError(f"scenario mapping lacks {sorted(missing)}")
            path = Path.from_waypoints([Waypoint(*w) for w in spec["waypoints"]])
            radii = np.asarray(spec["radii"], dtype=float)
            oversize = tuple(int(i) for i in np.flatnonzero(radii > cfg.task.l_max))
            return Scenario(
                path,
                np.asarray(spec["centres"], dtype=float).reshape(-1, 2),
                radii,
                "custom",
                oversize,
            )
        raise ValueError(
            f"reset option 'scenario' must be a Scenario or a mapping, got {type(spec).__name__}"
        )

    # ------------------------------------------------------------------ rendering
    def render(self):
        """Top-down view plus a camera strip; ``rgb_array`` returns an (H, W, 3) uint8 image."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        if self._renderer is None:
            from .render import Renderer

            self._renderer = Renderer(self.render_mode, self.metadata["render_fps"])
        return self._renderer.draw(self)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


_REWARD_TERMS = ("progress", "cross_track", "danger", "collision", "success")


def _dropout_from_config(cfg, dt: float):
    """The out-of-frame model of the camera config (Eq. 33)."""
    params = {
        "none": {},
        "periodic": {"period": cfg.period, "fraction": cfg.fraction},
        "bernoulli": {"p": cfg.probability},
        "markov": {"loss_fraction": cfg.loss_fraction, "mean_burst": cfg.mean_burst},
    }[cfg.kind]
    return make_dropout(cfg.kind, dt, **params)
