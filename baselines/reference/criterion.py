"""Collision criterion, Eqs. (4)-(5), and its planned-path extension (ALGORITHMS.md section 4).

Eq. (4) puts two points on the line through the obstacle centre perpendicular to the robot's velocity,

    P1 = -(Px - x) sin psi + (Py - y) cos psi + R_d,
    P2 = -(Px - x) sin psi + (Py - y) cos psi - R_d,

i.e. the lateral coordinate of the centre in the body frame (positive to the left) plus or minus the
danger radius. Eq. (5) predicts a collision when the obstacle is within the sensor range ``R_s`` and
``sign(P1) != sign(P2)``: the heading ray crosses the danger disc. Read literally this also fires for
obstacles behind the robot; :func:`literal_criterion` by default also requires the obstacle to be ahead
(positive along-track coordinate) and keeps the literal reading behind ``ahead_only=False``.

:func:`path_criterion` evaluates the same question on the planned path instead of the heading ray: does
the path ahead enter a danger disc? On a curved path the heading ray and the path disagree.

Every input is the agent's estimate (estimated centres, Eq. 27, and danger radii, Eq. 31); the agent
never sees the true obstacles.
"""

from __future__ import annotations

import math

import numpy as np

from vision_avoid_env.paths import Path

#: Arclength between path samples checked by :func:`path_criterion` (m).
SAMPLE_SPACING = 0.1


def _obstacle_arrays(centres, r_d):
    """Validate ``centres`` (m, 2) and broadcast ``r_d`` to (m,)."""
    centres = np.asarray(centres, dtype=float)
    if centres.ndim != 2 or centres.shape[1] != 2:
        raise ValueError(f"centres must have shape (m, 2), got {centres.shape}")
    r_d = np.asarray(r_d, dtype=float)
    if r_d.shape != (centres.shape[0],):
        r_d = np.broadcast_to(r_d, (centres.shape[0],))
    return centres, r_d


def literal_criterion(x, y, psi, centres, r_d, z, sensor_range, *, ahead_only=True) -> np.ndarray:
    """Collision criterion of Eqs. (4)-(5) for each obstacle, shape (m,) of bool.

    Parameters
    ----------
    x, y, psi : robot pose (m, m, rad).
    centres : estimated obstacle centres, shape (m, 2) (m).
    r_d : estimated danger radii ``R_d_hat``, scalar or shape (m,) (m).
    z : estimated ranges to the obstacles, scalar or shape (m,) (m).
    sensor_range : ``R_s`` (m); obstacles with ``z > R_s`` never violate the criterion.
    ahead_only : also require the centre to be ahead of the robot, ``(P - p) . (cos psi, sin psi) > 0``.
        ``False`` is the literal Eq. (5), which also fires for obstacles behind the robot.

    Returns
    -------
    violated : True where Eq. (5) predicts a collision. ``np.sign`` semantics: a centre exactly
        ``R_d`` to the side gives ``P2 = 0`` or ``P1 = 0``, a sign different from the other point's,
        so the criterion fires (the heading ray touches the disc).
    """
    centres, r_d = _obstacle_arrays(centres, r_d)
    z = np.broadcast_to(np.asarray(z, dtype=float), r_d.shape)
    c, s = np.cos(psi), np.sin(psi)
    dx, dy = centres[:, 0] - x, centres[:, 1] - y
    lateral = -dx * s + dy * c
    violated = (z <= sensor_range) & (np.sign(lateral + r_d) != np.sign(lateral - r_d))
    if ahead_only:
        violated &= dx * c + dy * s > 0.0
    return violated


def path_criterion(path: Path, s_from: float, s_to: float, centres, r_d) -> np.ndarray:
    """Whether the planned path between abscissae ``s_from`` and ``s_to`` enters each danger disc.

    The path is sampled on its table (grid points in ``[s_from, s_to]`` every :data:`SAMPLE_SPACING`
    of arclength or every point of a coarser table, plus both end points, interpolated); an intrusion
    between two samples is missed only if shallower than ``spacing^2 / (8 r_d)`` (under 1 mm for
    ``r_d >= 1.25 m``); obstacle ``i`` is flagged when some sample lies strictly inside its disc,
    ``|p(s) - P_i| < r_d_i``. Shape (m,) of bool. ``s_from`` and ``s_to`` are clipped to the path.
    """
    centres, r_d = _obstacle_arrays(centres, r_d)
    lo, hi = max(0.0, float(s_from)), min(path.length, float(s_to))
    if hi < lo:
        raise ValueError(f"path_criterion needs s_from <= s_to, got {s_from} > {s_to}")
    k0 = math.ceil(lo / path.ds)
    k1 = math.floor(hi / path.ds) + 1
    stride = max(1, int(SAMPLE_SPACING / path.ds))
    table = slice(k0, k1, stride)
    n = len(range(k0, k1, stride))
    px, py = np.empty(n + 2), np.empty(n + 2)  # the table samples, then both end points
    px[:n], py[:n] = path.x[table], path.y[table]
    px[n], py[n] = path.at(lo)[:2]
    px[n + 1], py[n + 1] = path.at(hi)[:2]
    # Rows are obstacles: the reduction runs along contiguous memory (numpy's axis-0 any is slow);
    # np.logical_or.reduce is ndarray.any without its Python wrapper.
    dx = px - centres[:, :1]
    dy = py - centres[:, 1:]
    return np.logical_or.reduce(dx * dx + dy * dy < (r_d * r_d)[:, None], axis=1)
