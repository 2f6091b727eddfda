"""The procedural scenario generator's draws and checks, as kernels on the episode's PCG64 stream.

:func:`draw_scenario` makes attempts until one passes (or gives up, with the reason the attempts
broke most), each attempt two steps:

1. :func:`draw_attempt`: the obstacle count ``n``, the true radii ``L_i`` (some drawn oversize,
   above ``L_max``), each danger zone's slack and so the abscissae ``s_i`` the zones are placed
   beside; then the path, a random walk of waypoints (chords and heading changes) long enough for
   the zones, the lead-in and the lead-out, joined by G2 quintic segments
   (:mod:`~vision_avoid_env.core.quintic`) and kept over its first ``length`` metres; the
   attempt is refused when the path's curvature, at the nodes of its arclength, exceeds the
   generator's bound.
2. :func:`place_obstacles`: each centre offset from the path point at ``s_i`` along the normal
   by a uniform fraction (at most :data:`MAX_OFFSET`) of ``L_i + d``, so that the undeformed
   path crosses every danger zone (at ``s_i``), then the layout checks (:func:`layout_fault`):
   danger zones apart by ``gap``, start and goal outside every zone.

The draws are those of the generator of the ``-v0`` ids, in the same order; the path is no
longer tabulated when it is drawn (the env samples it as the robot advances), its arclength has
:data:`~vision_avoid_env.core.quintic.INTERVALS` Simpson intervals per segment and the curvature
bound is checked at their nodes, so scenarios differ from ``-v0``'s (the ids are ``-v1``;
``tests/test_scenarios.py`` checks recorded scenarios).

Parameters travel in ``gp`` (float64, :data:`N_GP`, built by
:func:`vision_avoid_env.scenarios.generator_parameters`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .pcg64 import bounded, next_double, uniform
from .quintic import ARC, INTERVALS, N_NODE, chain_nodes, chain_point, chain_rows, curviest, grid

# gp: the generator's parameters
(
    N_MIN,
    N_MAX,
    RADIUS_MIN,
    RADIUS_MAX,
    P_OVERSIZE,
    OVERSIZE_LOW,
    OVERSIZE_HIGH,
    SAFETY,
    LEAD_IN,
    LEAD_OUT,
    GAP,
    SEGMENT_MIN,
    SEGMENT_MAX,
    MAX_TURN,
    DS,
    MAX_CURVATURE,
    ROBOT_RADIUS,
    GOAL_TOLERANCE,
) = range(18)
N_GP = 18
#: Largest centre offset from the path, as a fraction of the danger radius ``L_i + d``.
MAX_OFFSET = 0.8
#: Outcomes of :func:`draw_attempt` besides a path to place obstacles on.
DRAWN, CURVED, CUSP = 0, 1, 2
#: Outcomes of :func:`layout_fault`: the layout passes, or the first rule it breaks.
LAYOUT_OK, FAULT_GAP, FAULT_ENDS = 0, 1, 2
#: Outcomes of :func:`draw_scenario`: a scenario, a cusp, paths too long to draw (over the
#: table points allowed), no valid attempt in the attempts allowed, or a path whose nodes are
#: not finite.
SCENARIO, SCENARIO_CUSP, TOO_LONG, NO_SCENARIO, NOT_FINITE = 0, 1, 2, 3, 4
#: Columns of :func:`draw_scenario`'s refusal counts: too curved, then the layout faults.
REFUSED_CURVED = 0


@njit(cache=True)
def draw_obstacles(stream, gp):
    """``(radii, oversize, danger_radii, s_obs, length)`` of one attempt: the count, the true
    radii (oversize ones redrawn above ``L_max``), the zones' abscissae along the path and the
    path length they need."""
    n = bounded(stream, int(gp[N_MIN]), int(gp[N_MAX]) + 1)
    radii = np.empty(n)
    for j in range(n):
        radii[j] = uniform(stream, gp[RADIUS_MIN], gp[RADIUS_MAX])
    oversize = np.empty(n, dtype=np.bool_)
    for j in range(n):
        oversize[j] = next_double(stream) < gp[P_OVERSIZE]
    for j in range(n):
        if oversize[j]:
            radii[j] = uniform(stream, gp[OVERSIZE_LOW], gp[OVERSIZE_HIGH])
    r_d = radii + gp[SAFETY]
    s_obs = np.empty(n)
    total = 0.0
    for j in range(n):
        slack = uniform(stream, 0.0, 2.0)
        spacing = gp[LEAD_IN] + r_d[0] if j == 0 else r_d[j - 1] + gp[GAP] + r_d[j]
        total += spacing + slack
        s_obs[j] = total
    length = (s_obs[n - 1] + r_d[n - 1] if n else gp[LEAD_IN]) + gp[LEAD_OUT]
    return radii, oversize, r_d, s_obs, length


@njit(cache=True)
def random_waypoints(stream, gp, length):
    """Waypoints ((m + 1, 4): x, y, psi, kappa = 0) of a random walk of chords totalling at least
    ``length`` metres: a uniform initial heading, then per chord its length and (from the
    second) a heading change; each inner waypoint's heading is the mean of its chords'."""
    heading = uniform(stream, -math.pi, math.pi)
    cap = 8
    xs, ys, directions = np.zeros(cap + 1), np.zeros(cap + 1), np.zeros(cap)
    m = 0
    travelled = 0.0
    while travelled < length:
        chord = uniform(stream, gp[SEGMENT_MIN], gp[SEGMENT_MAX])
        if m:
            heading += uniform(stream, -gp[MAX_TURN], gp[MAX_TURN])
        if m == cap:
            cap *= 2
            xs, ys, directions = _grown(xs, cap + 1), _grown(ys, cap + 1), _grown(directions, cap)
        directions[m] = heading
        xs[m + 1] = xs[m] + chord * math.cos(heading)
        ys[m + 1] = ys[m] + chord * math.sin(heading)
        travelled += chord
        m += 1
    waypoints = np.zeros((m + 1, 4))
    for k in range(m + 1):
        waypoints[k, 0], waypoints[k, 1] = xs[k], ys[k]
    waypoints[0, 2], waypoints[m, 2] = directions[0], directions[m - 1]
    for k in range(1, m):
        waypoints[k, 2] = 0.5 * (directions[k - 1] + directions[k])
    return waypoints


@njit(cache=True)
def _grown(a, size):
    out = np.zeros(size)
    out[: a.shape[0]] = a
    return out


@njit(cache=True)
def draw_attempt(stream, gp):
    """Step 1 of an attempt (module docstring): ``(outcome, radii, oversize, danger_radii, s_obs,
    segments, nodes, step, size)``, the path's chain (:mod:`~vision_avoid_env.core.quintic`) and
    its table's spacing and size. ``outcome`` is ``DRAWN``, ``CURVED`` (refused: too curved) or
    ``CUSP`` (the waypoints gave a cusp)."""
    radii, oversize, r_d, s_obs, length = draw_obstacles(stream, gp)
    segments = chain_rows(random_waypoints(stream, gp, length))
    nodes = chain_nodes(segments)
    if nodes.shape[0] == 0:
        return CUSP, radii, oversize, r_d, s_obs, segments, nodes, 0.0, 0
    step, size = grid(nodes, gp[DS], length)
    curved = not curviest(nodes, (size - 1) * step) <= gp[MAX_CURVATURE]
    outcome = CURVED if curved else DRAWN
    return outcome, radii, oversize, r_d, s_obs, segments, nodes, step, size


@njit(cache=True)
def place_obstacles(stream, segments, nodes, step, size, r_d, s_obs, gp):
    """Step 2 of an attempt (module docstring): ``(fault, centres)``, the centres (n, 2) offset
    from the path at ``s_obs`` and :func:`layout_fault` of the layout."""
    n, m = r_d.shape[0], nodes.shape[0]
    centres = np.empty((n, 2))
    for j in range(n):
        px, py, heading = chain_point(segments[None], nodes[None], 0, m, s_obs[j])
        offset = uniform(stream, -MAX_OFFSET, MAX_OFFSET) * r_d[j]
        centres[j, 0] = px - offset * math.sin(heading)
        centres[j, 1] = py + offset * math.cos(heading)
    start = chain_point(segments[None], nodes[None], 0, m, 0.0)
    goal = chain_point(segments[None], nodes[None], 0, m, (size - 1) * step)
    return layout_fault(start, goal, centres, r_d, gp), centres


@njit(cache=True)
def layout_fault(start, goal, centres, r_d, gp) -> int:
    """``LAYOUT_OK`` if danger zones (radii ``r_d``) are apart by ``gap`` (else ``FAULT_GAP``) and
    the ``start`` and the ``goal`` (points ``(x, y, ...)``) outside every zone by the robot
    radius plus the goal tolerance (else ``FAULT_ENDS``)."""
    n = r_d.shape[0]
    for i in range(n):
        for j in range(n):
            if i != j:
                dist = math.hypot(centres[i, 0] - centres[j, 0], centres[i, 1] - centres[j, 1])
                if dist < r_d[i] + r_d[j] + gp[GAP]:
                    return FAULT_GAP
    for end in (start, goal):
        for j in range(n):
            to_end = math.hypot(centres[j, 0] - end[0], centres[j, 1] - end[1])
            if to_end <= r_d[j] + gp[ROBOT_RADIUS] + gp[GOAL_TOLERANCE]:
                return FAULT_ENDS
    return LAYOUT_OK


@njit(cache=True)
def draw_scenario(stream, gp, max_attempts, max_points):
    """Attempts (:func:`draw_attempt`, :func:`place_obstacles`) until one passes:
    ``(outcome, segments, nodes, step, size, centres, radii, oversize, refused, longest)``.

    ``segments`` and ``nodes`` are the path's chain, ``step`` and ``size`` its table's spacing
    and size; ``refused`` (3,) counts the attempts refused, too curved (:data:`REFUSED_CURVED`)
    and by layout fault; ``longest`` is the last table's length (m, for ``TOO_LONG``). The
    outcome is ``SCENARIO``, ``SCENARIO_CUSP``, ``TOO_LONG`` (more than ``max_points`` table
    points over the attempts: it binds only for kilometre-long paths), ``NO_SCENARIO`` (after
    ``max_attempts``) or ``NOT_FINITE`` (a scenario whose path's nodes are not finite); the
    arrays are empty unless ``SCENARIO`` or ``NOT_FINITE``."""
    refused = np.zeros(3, dtype=np.int64)
    points = 0
    none_s, none_n = np.zeros((0, 6, 6)), np.zeros((0, INTERVALS + 1, N_NODE))
    for _ in range(max_attempts):
        outcome, radii, oversize, r_d, s_obs, segments, nodes, step, size = draw_attempt(stream, gp)
        points += size  # (a cusp's is 0)
        if outcome == CUSP or points > max_points:
            code, longest = (SCENARIO_CUSP, 0.0) if outcome == CUSP else (TOO_LONG, size * step)
            none2 = np.zeros((0, 2))
            return code, none_s, none_n, step, 0, none2, radii, oversize, refused, longest
        if outcome == CURVED:
            refused[REFUSED_CURVED] += 1
            continue
        fault, centres = place_obstacles(stream, segments, nodes, step, size, r_d, s_obs, gp)
        if fault == LAYOUT_OK:
            finite = math.isfinite(nodes[nodes.shape[0] - 1, INTERVALS, ARC])  # (any speed: sum)
            outcome = SCENARIO if finite else NOT_FINITE
            return outcome, segments, nodes, step, size, centres, radii, oversize, refused, 0.0
        refused[fault] += 1
    return (
        NO_SCENARIO, none_s, none_n, 0.0, 0, np.zeros((0, 2)), np.zeros(0),
        np.zeros(0, np.bool_), refused, 0.0,
    )  # fmt: skip
