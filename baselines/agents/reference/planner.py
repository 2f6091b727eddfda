"""The reference agent's planner: collision criterion -> path deformation -> path following, with reverts.

It consumes *beliefs* about obstacles (an estimated centre and danger radius per tracked obstacle,
from any estimator: the fast estimator, an EKF, or privileged truth for the oracle) and the robot's
odometry pose, and returns the speed and yaw rate to command. Per frame:

1. Criterion. The planned path ahead (``lookahead`` metres from the follower's virtual target) is
   checked against every believed danger disc (:func:`~baselines.agents.reference.criterion.path_criterion`
   through a :class:`~baselines.agents.reference.criterion.PathCriterion`, which skips the discs the path
   provably clears); with ``criterion="literal"`` the trigger is Eqs. (4)-(5) on the heading ray
   instead (the literal reading, obstacles ahead only).
2. Deformation. On a violation the window of the current path covering the entered discs is deformed
   (Eqs. 6-12) against all believed obstacles near the robot; the new path rejoins the current one at
   the window's end, so the path stays continuous (Remark 2). A failed deformation is logged and its
   best iterate is used only if it clears the discs better than the current path; retries wait
   ``retry_interval``. Where the discs inflated by ``hysteresis`` leave no passage (the deformation
   fails), the discs themselves are planned on; where the spread discs (below) leave none either,
   the estimates alone are. Re-planning is event-driven with hysteresis
   (:meth:`Planner.replan_due`): an obstacle the current plan was not made for deforms the path as
   soon as the criterion fires for it. The deformation clears ``R_d_hat + hysteresis``, so for an
   obstacle the plan was made for the criterion fires again only once its estimate moved more than
   ``hysteresis`` towards the path; the plan is then remade no sooner than ``replan_interval`` after
   the last plan, unless the path enters the disc within ``imminent_distance`` ahead of the robot
   (a collision is imminent), and then no sooner than ``imminent_interval``. The deformation
   clears each disc along its bearing ray over the belief's ``spread`` (:func:`spread_discs`):
   the bearing is measured but the range follows the size estimate, so while a young estimate
   converges its centre slides along the ray, and a plan that clears only the current centre is
   violated a few frames later (the re-planning chatter after a first detection). The criterion
   still checks the estimate itself.
3. Revert. Once every obstacle the current deformation was made for is out of the sensor range (by
   its estimated centre) and the original path ahead is clear of all believed discs, the robot goes
   back to the original path (Sec. IV: "reverts back to the original path when the vehicle is outside
   the sensor range"). The original path is checked against every believed disc over the whole
   ``lookahead``, so an obstacle in range that the original path would enter (a deformation within
   the next ``lookahead / v_d`` seconds, 12 s by default) holds the revert: the deformation made for
   it then starts from the current path, one plan for both obstacles rather than a revert and a
   new deformation at once. Every switch is logged with its time (Fig. 3b's discontinuities).
4. Following: the globally convergent virtual-target follower on the current path.

Beliefs of obstacles no longer measured are kept (static obstacles) until they are out of sensor range
and behind the robot, so a narrow field of view does not make the robot forget what it passes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from vision_avoid_env.paths import Path

from .criterion import PathCriterion, literal_criterion, path_criterion
from .deformation import choose_window, deform_path
from .follower import FollowerGains, PathFollower

#: Largest danger radius handed to the deformation (m): Eq. (31) can be infinite (``|f| = 0``).
PLANNING_RADIUS_CAP = 1.0e3
#: Deformation settings of the agent: a 10 cm input grid and up to 10 cm of point motion per
#: iteration halve the cost of a deformation against the library defaults at no loss in success.
DEFORMATION_DEFAULTS = {"step": 0.1, "max_displacement": 0.1}
#: When the robot is inside a believed disc, the disc planned on ends this far (m) from the robot.
INSIDE_MARGIN = 0.3
#: Largest spacing of the discs along a bearing ray (:func:`spread_discs`), as a fraction of their
#: radius: the union of discs ``R / 3`` apart is within ``0.014 R`` of their capsule.
SPREAD_SPACING = 1.0 / 3.0


@dataclass
class Belief:
    """What the agent believes about one obstacle: estimated centre (m) and danger radius (m)."""

    centre: np.ndarray
    r_d: float
    measured: bool
    t_seen: float
    #: ``(lo, hi)``: the ranges along the bearing ray, as fractions of the estimated one, that the
    #: track's recent estimates took (:func:`spread_discs`); ``(1, 1)``: the estimate alone.
    spread: tuple[float, float] = (1.0, 1.0)


@dataclass
class PlannerSettings:
    """Tuning of the planner.

    Attributes
    ----------
    sensor_range : R_s (m): beyond it an obstacle is "out of range" for the revert.
    lookahead : length of the planned path checked by the criterion (m).
    criterion : ``"path"`` (planned path, default) or ``"literal"`` (Eqs. 4-5 on the heading ray).
    retry_interval : seconds before a failed deformation is retried.
    hysteresis : a deformation clears ``R_d_hat + hysteresis`` (m), while the criterion fires on
        ``R_d_hat``: the plan is remade for an obstacle it was made for only once that obstacle's
        estimate moved more than this towards the path (the re-planning margin).
    replan_interval, imminent_distance, imminent_interval : such a re-plan waits
        ``replan_interval`` (s) after the last plan unless the path enters the disc within
        ``imminent_distance`` (m of arclength) ahead of the robot, and then ``imminent_interval``
        (s): estimates keep improving, so a far violation is best re-planned once on a better
        estimate than on every frame of the refinement, and an imminent one is not chased frame
        after frame while a young estimate still swings (0.1 s is 0.1 m of travel at 1 m/s, a
        tenth of ``imminent_distance``).
    speed : desired speed profile v_d (m/s), 1 m/s as in Sec. IV.
    deformation : keyword arguments for :func:`~baselines.agents.reference.deformation.deform_path`.
    """

    sensor_range: float
    lookahead: float = 12.0
    criterion: str = "path"
    retry_interval: float = 0.5
    hysteresis: float = 0.3
    replan_interval: float = 1.0
    imminent_distance: float = 1.0
    imminent_interval: float = 0.1
    speed: float = 1.0
    deformation: dict = field(default_factory=lambda: dict(DEFORMATION_DEFAULTS))

    def __post_init__(self):
        if self.criterion not in ("path", "literal"):
            raise ValueError(f"criterion must be 'path' or 'literal', got {self.criterion!r}")


def forget_passed(released: dict, x: float, y: float, psi: float, sensor_range: float) -> None:
    """Drop remembered beliefs (in place) whose disc is out of sensor range and not ahead of the robot."""
    if not released:
        return
    c, s = math.cos(psi), math.sin(psi)
    for key in list(released):
        belief = released[key]
        cx, cy = belief.centre.tolist()
        dx, dy = cx - x, cy - y
        if math.hypot(dx, dy) > sensor_range + belief.r_d and dx * c + dy * s < 0:
            del released[key]


def seen_again(released: dict, x: float, y: float, psi: float, alpha: float, beta: float) -> bool:
    """Whether a measurement ``(alpha, beta)`` from the pose ``(x, y, psi)`` sees a remembered
    obstacle again: some remembered centre lies within the subtended angle, its bearing from the
    robot within ``alpha / 2`` of ``psi - beta`` (the bearing of Eq. 27)."""
    for belief in released.values():
        cx, cy = belief.centre.tolist()
        off = math.atan2(cy - y, cx - x) - (psi - beta)
        if abs(math.remainder(off, math.tau)) <= 0.5 * alpha:
            return True
    return False


def planning_discs(beliefs: dict, x: float, y: float) -> list[tuple[float, float, float]]:
    """``(x, y, radius)`` of the believed discs as planned on, in the order of ``beliefs``.

    ``R_d_hat`` is capped at :data:`PLANNING_RADIUS_CAP`. When the robot at ``(x, y)`` is already
    inside a believed disc (it grew, or moved with a new estimate), the disc is shrunk to end
    :data:`INSIDE_MARGIN` from the robot: plan to leave it rather than demand the impossible. In
    Python floats: there are one or two beliefs at a time.
    """
    discs = []
    for belief in beliefs.values():
        cx, cy = belief.centre.tolist()
        room = _room(math.hypot(cx - x, cy - y))
        discs.append((cx, cy, min(belief.r_d, PLANNING_RADIUS_CAP, room)))
    return discs


def _room(distance: float) -> float:
    """The largest radius a disc centred ``distance`` from the robot is planned with: it ends
    :data:`INSIDE_MARGIN` from the robot."""
    return max(distance - INSIDE_MARGIN, 1e-3)


def spread_discs(
    beliefs: dict, discs: list, x: float, y: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The discs a deformation clears: each believed disc (:func:`planning_discs`) repeated along
    its bearing ray from the robot at ``(x, y)`` over the belief's ``spread`` (centres at
    ``p + lam (P - p)`` for ``lam`` in ``[lo, hi]``, at most ``SPREAD_SPACING`` radii apart, the
    believed disc among them), each shrunk as in :func:`planning_discs` where the robot is inside.

    Returns centres (k, 2), radii (k,), the index of the believed disc each belongs to (k,) and
    whether it is the believed disc itself (k,).
    """
    centres, radii, owner, own = [], [], [], []
    for i, (belief, (cx, cy, r)) in enumerate(zip(beliefs.values(), discs)):
        lo, hi = belief.spread
        reach = math.hypot(cx - x, cy - y)
        n = math.ceil((hi - lo) * reach / (SPREAD_SPACING * r))
        for lam in sorted({1.0, *(lo + (hi - lo) * k / max(n, 1) for k in range(n + 1))}):
            if lam == 1.0:
                centres.append((cx, cy))
                radii.append(r)
            else:
                centres.append((x + lam * (cx - x), y + lam * (cy - y)))
                radii.append(min(r, _room(lam * reach)))
            owner.append(i)
            own.append(lam == 1.0)
    return np.array(centres), np.array(radii), np.array(owner), np.array(own)


def _disc_arrays(discs: list) -> tuple[np.ndarray, np.ndarray]:
    """Centres (m, 2) and radii (m,) of ``discs`` (:func:`planning_discs`)."""
    return np.array([(cx, cy) for cx, cy, _ in discs]), np.array([r for _, _, r in discs])


class Planner:
    """Criterion, deformation, revert and following on top of obstacle beliefs (module docstring)."""

    def __init__(
        self, settings: PlannerSettings, follower_gains: FollowerGains, v_max, r_max, v_min=0.0
    ):
        self.settings = settings
        self.follower_gains = follower_gains
        self.limits = (v_max, r_max, v_min)
        self.events: list[dict] = []

    def reset(self, path: Path, x: float, y: float, psi: float) -> None:
        """Start on the prescribed ``path`` from the robot pose."""
        v_max, r_max, v_min = self.limits
        self.original = path
        self.path = path
        self.follower = PathFollower(
            path, self.follower_gains, v_max, r_max, v_min, speed=self.settings.speed
        )
        self.follower.reset(x, y, psi)
        self.deformed_for: set = set()
        self._criterion = PathCriterion()
        self.events = []
        self.replan_time = 0.0
        self._retry_at = -math.inf
        self._planned_at = -math.inf

    # ------------------------------------------------------------------ per frame
    def command(self, t: float, x: float, y: float, psi: float, v: float, dt: float, beliefs: dict):
        """Speed and yaw rate for this frame given ``beliefs`` (key -> :class:`Belief`)."""
        discs = planning_discs(beliefs, x, y)
        if beliefs:
            self._plan(t, x, y, psi, beliefs, discs)
        if self.deformed_for and self.may_revert(x, y, beliefs, discs):
            self._switch(self.original, x, y, psi)
            self.events.append(
                {"t": t, "kind": "revert", "obstacles": sorted(self.deformed_for, key=str)}
            )
            self.deformed_for = set()
        return self.follower.command(x, y, psi, v, dt)

    def violations(self, x, y, psi, discs) -> list:
        """Whether the planned path ahead enters each disc (and, ``literal``, Eq. 5 fires)."""
        s = self.follower.s
        ahead = self._criterion(self.path, s, s + self.settings.lookahead, discs)
        if self.settings.criterion == "path":
            return ahead
        centres, r_d = _disc_arrays(discs)
        z = np.hypot(centres[:, 0] - x, centres[:, 1] - y)
        literal = literal_criterion(x, y, psi, centres, r_d, z, self.settings.sensor_range)
        return (literal & np.array(ahead)).tolist()

    def _plan(self, t, x, y, psi, beliefs, discs) -> None:
        """Deform the path when it enters a disc (module docstring, step 2); arrays from here on."""
        keys = list(beliefs)
        entered = self.violations(x, y, psi, discs)
        if not any(entered) or t < self._retry_at:
            return
        if not self.replan_due(t, keys, discs, entered):
            return
        hysteresis = self.settings.hysteresis
        centres, r_d, owner, own = spread_discs(beliefs, discs, x, y)
        violated = np.array(entered)[owner]
        near = np.hypot(centres[:, 0] - x, centres[:, 1] - y) - r_d < self.settings.lookahead

        # Inflated by the hysteresis, then (a gap too narrow for it) not: the spread discs, then
        # (where they leave no passage) the estimates alone. A failure keeps the first attempt's
        # best iterate (judged against the current path below).
        def attempts():  # (window, discs kept, inflation): a window once per set of discs
            for discs_used in (every,) if own.all() else (every, own):
                entered_used = violated & discs_used
                window = choose_window(
                    self.path, self.follower.s, centres[entered_used], r_d[entered_used]
                )
                if window is not None:
                    for extra in (hysteresis, 0.0):
                        yield window, near & discs_used, extra

        every = np.ones_like(own)
        tried = []
        t0 = time.perf_counter()
        for window, keep, extra in attempts():
            radii = r_d[keep] + extra
            result = deform_path(
                self.path, *window, centres[keep], radii, **self.settings.deformation
            )
            tried.append((result, window, keep, radii))
            if result.converged:
                break
        else:
            if not tried:
                return
            result, window, keep, radii = tried[0]
        self._planned_at = t
        self.replan_time += time.perf_counter() - t0
        event = {
            "t": t,
            "status": result.status,
            "iterations": result.iterations,
            "wall_time": result.wall_time,
            "min_margin": result.min_margin,
            "obstacles": [keys[i] for i in np.flatnonzero(entered)],
        }
        current_margin = _margin(self.path, window, centres[keep], radii)
        if result.converged or result.min_margin > current_margin + 1e-3:
            self._switch(result.path, x, y, psi)
            self.deformed_for |= set(event["obstacles"])
            event["kind"] = "deform"
        else:
            event["kind"] = "deform_failed"
        if not result.converged:
            self._retry_at = t + self.settings.retry_interval
        self.events.append(event)

    def replan_due(self, t, keys, discs, entered) -> bool:
        """Whether the violations ``entered`` call for a plan now (module docstring, step 2).

        Yes for an obstacle the current plan was not made for. For one it was made for (the plan
        cleared ``R_d_hat + hysteresis``, so its estimate moved more than ``hysteresis`` towards
        the path): once ``replan_interval`` has passed since the last plan, or once
        ``imminent_interval`` has when the path enters the disc within ``imminent_distance`` ahead
        of the robot.
        """
        violated = np.flatnonzero(entered)
        if any(keys[i] not in self.deformed_for for i in violated.tolist()):
            return True
        since = t - self._planned_at
        if since >= self.settings.replan_interval:
            return True
        if since < self.settings.imminent_interval - 1e-9:
            return False
        centres, r_d = _disc_arrays([discs[i] for i in violated.tolist()])
        s = self.follower.s
        soon = path_criterion(self.path, s, s + self.settings.imminent_distance, centres, r_d)
        return bool(soon.any())

    def may_revert(self, x, y, beliefs, discs=None) -> bool:
        """Obstacles of the deformation out of range, and the original path ahead clear of the
        believed discs (``discs``: :func:`planning_discs` of ``beliefs`` at ``(x, y)``, when the
        caller has them)."""
        rs = self.settings.sensor_range
        for key in self.deformed_for:
            b = beliefs.get(key)
            if b is not None:
                cx, cy = b.centre.tolist()
                if math.hypot(cx - x, cy - y) <= rs:
                    return False
        if not beliefs:
            return True
        centres, r_d = _disc_arrays(planning_discs(beliefs, x, y) if discs is None else discs)
        s0 = self.original.project(x, y).s
        return not path_criterion(
            self.original, s0, s0 + self.settings.lookahead, centres, r_d
        ).any()

    def _switch(self, path: Path, x: float, y: float, psi: float) -> None:
        self.path = path
        self.follower.set_path(path, x, y, psi, window=None if path is self.original else 5.0)


def _margin(path: Path, window, centres, r_d) -> float:
    """Smallest ``|p(s) - P_i| - r_d_i`` over the window's table points."""
    k0, k1 = int(window[0] / path.ds), int(window[1] / path.ds) + 1
    px, py = path.x[k0:k1, None], path.y[k0:k1, None]
    return float(np.min(np.hypot(px - centres[:, 0], py - centres[:, 1]) - r_d))
