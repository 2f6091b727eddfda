"""Path tracking on a path's table: the robot's projection followed step by step, and the preview.

Segment ``k`` of a table joins points ``q_k`` and ``q_{k+1}`` (vector ``e_k``). :func:`track` is
the env's projection: from the segment under the previous abscissa it projects the robot ``p``
onto the segment's line, ``t = (p - q_k) . e_k / |e_k|^2``; while ``t`` falls outside [0, 1) it
moves to segment ``k + floor(t)`` (at most :data:`TRACK_JUMPS` times), then clamps ``t`` to
[0, 1]. The abscissa is ``(k + t) ds``, the cross-track error the signed distance to the segment's
line (positive to the left), the heading the table's, interpolated. The projection follows the
robot (no jump to another branch of a winding path) for a few multiplications a step.

A procedural path's table is computed as the robot reads it: its samples start as NaN, a read
that meets one returns the sample missing, and the caller computes it from the episode's quintic
chain (:func:`fill`) and reads again (the result is the same as on a table computed whole). A
tabulated path is written whole when it is loaded.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import DS, FILLED, LAST, N_SEGMENTS, TPSI, TX, TY
from .quintic import ARC, INTERVALS, clipped, interval_samples, locate

#: Corrective moves of :func:`track` after its first projection.
TRACK_JUMPS = 2


def path_table(x: np.ndarray, y: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """The (size, 3) table of a path's samples (columns ``TX``, ``TY``, ``TPSI``)."""
    table = np.empty((x.size, 3))
    if not write_table(x, y, psi, table):
        raise ValueError(DISTINCT)
    return table


#: Why a table cannot be tracked (:func:`write_table` refused it).
DISTINCT = "a path table needs distinct consecutive points to be tracked"


@njit(cache=True)
def write_table(x, y, psi, table) -> bool:
    """Write a path's samples into the first rows of ``table``; False when two consecutive
    points coincide (or one is NaN): such a table cannot be tracked."""
    for k in range(x.shape[0]):
        if k:
            ex, ey = x[k] - x[k - 1], y[k] - y[k - 1]
            if not ex * ex + ey * ey > 0.0:
                return False
        table[k, TX], table[k, TY], table[k, TPSI] = x[k], y[k], psi[k]
    return True


@njit(cache=True)
def at(a, ds, length, s):
    """Linear interpolation of a table column ``a`` (spacing ``ds``) at abscissa ``s`` clipped
    to ``[0, length]``."""
    u = min(max(s, 0.0), length) / ds
    k = min(int(u), a.shape[0] - 2)
    w = u - k
    return a[k] + w * (a[k + 1] - a[k])


@njit(cache=True)
def project_window(x, y, psi, ds, length, qx, qy, lo, hi):
    """``(s, cross_track, heading)`` of the closest point of a path (columns ``x, y, psi`` of
    spacing ``ds``) to ``(qx, qy)`` among the samples ``lo:hi``, refined by orthogonal projection
    on the two table segments beside the nearest sample; the cross-track error is the Frenet
    lateral error at that abscissa (positive to the left), the heading the table's there."""
    if hi <= lo:
        raise ValueError("attempt to get argmin of an empty sequence")
    k, best = lo, math.inf
    for j in range(lo, hi):
        dx, dy = x[j] - qx, y[j] - qy
        d2 = dx * dx + dy * dy
        if d2 < best:
            k, best = j, d2
    best_s, best_d2 = k * ds, math.inf
    for j in (k - 1, k):
        if 0 <= j < x.shape[0] - 1:
            ax, ay = x[j], y[j]
            ex, ey = x[j + 1] - ax, y[j + 1] - ay
            t = min(max(((qx - ax) * ex + (qy - ay) * ey) / (ex * ex + ey * ey), 0.0), 1.0)
            rx, ry = ax + t * ex - qx, ay + t * ey - qy
            d2 = rx * rx + ry * ry
            if d2 < best_d2:
                best_s, best_d2 = (j + t) * ds, d2
    heading = at(psi, ds, length, best_s)
    c, sn = math.cos(heading), math.sin(heading)
    dx, dy = qx - at(x, ds, length, best_s), qy - at(y, ds, length, best_s)
    return best_s, -sn * dx + c * dy, heading


#: Samples :func:`fill` computes at most, from the one missing (across node intervals: a read
#: that meets a missing sample is retried, so a run ahead of the robot saves retries).
FILL_RUN = 32


@njit(cache=True)
def fill(table, segments, nodes, counts, pose, i, k) -> None:
    """Compute samples ``k`` to ``k + FILL_RUN - 1`` of episode ``i``'s table, node interval by
    node interval of its chain from the one holding sample ``k``
    (:func:`~vision_avoid_env.core.quintic.interval_samples`)."""
    m, ds = counts[i, N_SEGMENTS], pose[i, DS]
    size = counts[i, LAST] + 2
    end = min(k + FILL_RUN, size)
    counts[i, FILLED] = max(counts[i, FILLED], end)
    a, b = locate(nodes, i, m, clipped(nodes, i, m, k * ds))
    while a < m and nodes[i, a, b, ARC] < end * ds:
        interval_samples(segments, nodes, i, m, a, b, ds, size, k, end, table, i)
        b += 1
        if b == INTERVALS:
            a, b = a + 1, 0


@njit(cache=True, inline="always")
def segment(table, i: int, k: int):
    """Segment ``k``'s vector ``e_k = q_{k+1} - q_k`` of episode ``i``'s table, and
    ``1 / |e_k|^2``: NaN when a sample is not computed yet."""
    ex = table[i, k + 1, TX] - table[i, k, TX]
    ey = table[i, k + 1, TY] - table[i, k, TY]
    return ex, ey, 1.0 / (ex * ex + ey * ey)


@njit(cache=True, inline="always")
def track(table, i: int, last: int, ds: float, x: float, y: float, s: float):
    """``(s, cross_track, heading, missing)`` of the projection of ``(x, y)`` tracked from
    abscissa ``s`` on episode ``i``'s table (``last`` its last segment index, size - 2);
    ``missing`` is -1, or the first sample it read that is not computed yet (the rest is then
    undefined: :func:`fill` it and track again)."""
    k = min(int(s / ds), last)
    t = dx = dy = ex = ey = inv = 0.0
    for jump in range(TRACK_JUMPS + 1):
        ex, ey, inv = segment(table, i, k)
        if math.isnan(ex):
            return 0.0, 0.0, 0.0, k if math.isnan(table[i, k, TX]) else k + 1
        dx, dy = x - table[i, k, TX], y - table[i, k, TY]
        t = (dx * ex + dy * ey) * inv
        if (0.0 <= t and t < 1.0) or jump == TRACK_JUMPS:
            break
        k = min(max(k + int(math.floor(t)), 0), last)
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    cross = (dy * ex - dx * ey) * math.sqrt(inv)
    heading = table[i, k, TPSI] + t * (table[i, k + 1, TPSI] - table[i, k, TPSI])
    return (k + t) * ds, cross, heading, -1


@njit(cache=True, inline="always")
def preview(table, i, last, ds, length, x, y, cos_psi, sin_psi, s, distances, out, at) -> int:
    """Path points of episode ``i``'s table at ``s + distances`` (clipped to the end) in the robot
    frame, written into ``out[i, at:]`` as ``[x_1, y_1, x_2, y_2, ...]`` (the robot at ``(x, y)``
    heading ``psi``). Returns -1, or the first sample it read that is not computed yet (as
    :func:`track`)."""
    for j in range(distances.shape[0]):
        u = s + distances[j]
        if u > length:
            u = length
        u /= ds
        k = int(u)
        if k > last:
            k = last
        w = u - k
        ex, ey, _ = segment(table, i, k)
        if math.isnan(ex):
            return k if math.isnan(table[i, k, TX]) else k + 1
        px = table[i, k, TX] + w * ex - x
        py = table[i, k, TY] + w * ey - y
        out[i, at + 2 * j] = cos_psi * px + sin_psi * py
        out[i, at + 2 * j + 1] = cos_psi * py - sin_psi * px
    return -1
