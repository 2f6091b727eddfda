"""Scenarios: a prescribed path plus circular obstacles (centres, true radii).

Two families:

* :func:`paper_scenario`: the paper's Sec. IV example (docs/conventions.md, section 7). The paper does not
  give the path's end points; this project uses two G2 quintic segments through
  ``(0, 0, 0) -> (15, 1.5, atan2(3, 32)) -> (32, 3, 0)`` (x m, y m, heading rad, curvature 0), which passes
  through both danger zones. Obstacle 2 has ``L2 = 2.5 > L_max = 2``: the paper's own example violates
  its assumption ``L_i <= L_max``; the scenario reports it in :attr:`Scenario.oversize`.
* :func:`procedural_scenario`: a random path of quintic segments with obstacles placed on it so the
  undeformed path crosses every danger zone ``L_i + d``, danger zones of distinct obstacles apart by
  at least ``gap`` (so a way around each exists), start and goal clear; deterministic for a given
  generator state.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .config import EnvConfig, ScenarioConfig, TaskConfig
from .core import procedural as G
from .core.pcg64 import restore, stream_of
from .paths import _CUSP, DEFAULT_DS, Path, Waypoint, headings

#: Attempts of the procedural generator before it gives up on a configuration.
_MAX_ATTEMPTS = 200
#: Procedural paths stay gentler than this curvature (1/m), so the prescribed path itself is easy.
_MAX_CURVATURE = 0.4


@dataclass(frozen=True)
class Scenario:
    """A prescribed path and static circular obstacles.

    Attributes
    ----------
    path : the prescribed path (what agents receive).
    centres : obstacle centres (n, 2), m. Privileged: agents never see them.
    radii : true obstacle radii L_i (n,), m. Privileged.
    name : a label for logs and plots.
    oversize : indices of obstacles with ``L_i > L_max`` (the agents' prior is violated).
    """

    path: Path
    centres: np.ndarray
    radii: np.ndarray
    name: str = "custom"
    oversize: tuple[int, ...] = field(default=())

    def validate(self, robot_radius: float, goal_tolerance: float) -> None:
        """Reject layouts the env cannot simulate meaningfully, with a one-line ValueError."""
        c, r = np.asarray(self.centres, dtype=float), np.asarray(self.radii, dtype=float)
        if c.ndim != 2 or c.shape[1] != 2 or r.shape != (c.shape[0],):
            raise ValueError(
                "scenario obstacles need centres of shape (n, 2) and radii of shape (n,)"
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r))):
            raise ValueError("scenario obstacle centres and radii must be finite")
        if np.any(r <= 0.0):
            raise ValueError("scenario obstacle radii must be positive")
        gaps = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) - (
            r[:, None] + r[None, :]
        )
        np.fill_diagonal(gaps, np.inf)
        if np.any(gaps < 0.0):
            i, j = np.unravel_index(np.argmin(gaps), gaps.shape)
            raise ValueError(f"scenario obstacles {i} and {j} overlap: give disjoint obstacles")
        start, goal = self.path.start, self.path.end
        if np.any(np.hypot(c[:, 0] - start.x, c[:, 1] - start.y) <= r + robot_radius):
            raise ValueError(
                "the robot would start on an obstacle: move the path start or the obstacle"
            )
        if np.any(
            np.hypot(c[:, 0] - goal.x, c[:, 1] - goal.y) <= r + robot_radius + goal_tolerance
        ):
            raise ValueError("the path's goal lies on an obstacle: the goal must be reachable")


@lru_cache(maxsize=8)
def paper_scenario(l_max: float = 2.0) -> Scenario:
    """The Sec. IV example: obstacles at (8, 1) with L = 1 and (20, 2.5) with L = 2.5."""
    path = Path.from_waypoints(
        [
            Waypoint(0.0, 0.0, 0.0),
            Waypoint(15.0, 1.5, math.atan2(3.0, 32.0)),
            Waypoint(32.0, 3.0, 0.0),
        ]
    )
    radii = np.array([1.0, 2.5])
    oversize = tuple(int(i) for i in np.flatnonzero(radii > l_max))
    return Scenario(
        path, np.array([[8.0, 1.0], [20.0, 2.5]]), radii, name="paper-sec4", oversize=oversize
    )


def generator_parameters(cfg: ScenarioConfig, task: TaskConfig, robot_radius: float) -> np.ndarray:
    """The parameter vector ``gp`` of the generator's kernels (:mod:`~vision_avoid_env.core.procedural`)."""
    gp = np.zeros(G.N_GP)
    gp[G.N_MIN], gp[G.N_MAX] = cfg.n_obstacles_min, cfg.n_obstacles_max
    gp[G.RADIUS_MIN], gp[G.RADIUS_MAX] = cfg.radius_min, cfg.radius_max
    gp[G.P_OVERSIZE] = cfg.oversize_probability
    gp[G.OVERSIZE_LOW], gp[G.OVERSIZE_HIGH] = task.l_max, cfg.oversize_factor * task.l_max
    gp[G.SAFETY], gp[G.GAP] = task.safety_distance, cfg.gap
    gp[G.LEAD_IN], gp[G.LEAD_OUT] = cfg.lead_in, cfg.lead_out
    gp[G.SEGMENT_MIN], gp[G.SEGMENT_MAX] = cfg.segment_length_min, cfg.segment_length_max
    gp[G.MAX_TURN] = math.radians(cfg.max_turn_deg)
    gp[G.DS], gp[G.MAX_CURVATURE] = DEFAULT_DS, _MAX_CURVATURE
    gp[G.ROBOT_RADIUS], gp[G.GOAL_TOLERANCE] = robot_radius, task.goal_tolerance
    return gp


def procedural_scenario(
    rng: np.random.Generator, cfg: ScenarioConfig, task: TaskConfig, robot_radius: float
) -> Scenario:
    """Draw a random scenario from ``rng`` (a PCG64 generator; see the module docstring for the
    invariants it guarantees and :mod:`~vision_avoid_env.core.procedural` for the draws)."""
    gp = _parameters(cfg, task, robot_radius)
    stream = stream_of(rng)
    try:
        for _ in range(_MAX_ATTEMPTS):
            outcome, radii, oversize, r_d, s_obs, table, step, kappa = G.draw_attempt(stream, gp)
            if outcome == G.CUSP:
                raise ValueError(_CUSP)
            if outcome == G.CURVED:
                continue
            x, y, psi = table[0], table[1], headings(table[2], table[3])
            ok, centres = G.place_obstacles(stream, x, y, psi, step, r_d, s_obs, gp)
            if ok:
                path = Path(x, y, psi, kappa, ds=step)
                oversize = tuple(np.flatnonzero(oversize))
                return Scenario(path, centres, radii, name="procedural", oversize=oversize)
    finally:
        restore(rng, stream)
    raise RuntimeError(
        "the procedural generator found no valid layout: relax the scenario settings"
    )


@lru_cache(maxsize=16)
def _parameters(cfg: ScenarioConfig, task: TaskConfig, robot_radius: float) -> np.ndarray:
    gp = generator_parameters(cfg, task, robot_radius)
    gp.setflags(write=False)
    return gp


#: Options a reset accepts (besides the vector env's ``reset_mask``).
RESET_OPTIONS = ("scenario", "start_pose")


def episode_start(options: Mapping, cfg: EnvConfig, rng: np.random.Generator):
    """The scenario and start pose of a reset with ``options`` (see the env's Starting State).

    Returns ``(scenario, start_pose)``: the scenario of ``options["scenario"]`` (validated), else
    the config's (the paper's, or one drawn from ``rng``); ``start_pose`` ``(x, y, psi)`` floats or
    None for the path start. Bad options raise a one-line ValueError.
    """
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {list(RESET_OPTIONS)}")
    spec = options.get("scenario")
    if spec is None:
        if cfg.scenario.kind == "paper":
            scenario = paper_scenario(cfg.task.l_max)
        else:
            scenario = procedural_scenario(rng, cfg.scenario, cfg.task, cfg.robot.radius)
    else:
        scenario = _scenario_of(spec, cfg.task.l_max)
        scenario.validate(cfg.robot.radius, cfg.task.goal_tolerance)
    start = options.get("start_pose")
    return scenario, None if start is None else _start_pose(start)


def _scenario_of(spec, l_max: float) -> Scenario:
    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, Mapping):
        keys = {"waypoints", "centres", "radii"}
        if keys - set(spec):
            raise ValueError(f"scenario mapping lacks {sorted(keys - set(spec))}")
        if set(spec) - keys:
            raise ValueError(
                f"unknown scenario key(s) {sorted(set(spec) - keys)}; known: {sorted(keys)}"
            )
        path = Path.from_waypoints(spec["waypoints"])
        radii = np.asarray(spec["radii"], dtype=float)
        oversize = tuple(int(i) for i in np.flatnonzero(radii > l_max))
        centres = np.asarray(spec["centres"], dtype=float).reshape(-1, 2)
        return Scenario(path, centres, radii, "custom", oversize)
    raise ValueError(
        f"reset option 'scenario' must be a Scenario or a mapping, got {type(spec).__name__}"
    )


def _start_pose(start) -> tuple[float, float, float]:
    """``(x, y, psi)`` of a ``start_pose`` reset option as floats; ValueError unless it is three
    finite numbers."""
    try:
        pose = tuple(float(v) for v in start)
    except (TypeError, ValueError):
        pose = ()
    if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
        raise ValueError(
            f"reset option 'start_pose' must be three finite numbers (x, y, psi), got {start!r}"
        )
    return pose
