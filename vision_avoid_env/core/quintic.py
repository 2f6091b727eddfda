"""The quintic path: chained G2 quintic segments, their arclength nodes and their samples.

A path (:meth:`vision_avoid_env.paths.Path.from_waypoints`) is a chain of ``m`` quintic
segments. ``segments`` (m, 6 rows, 6 powers) holds the coefficients of ``x, y, x', y', x'', y''``
of each segment in its parameter ``u in [0, 1]``, powers first (Horner's order)
(:func:`chain_rows`). ``nodes`` (m, :data:`INTERVALS` + 1, :data:`N_NODE`) holds, at
``u_j = j / INTERVALS`` of each segment, the chain's arclength ``ARC``, the speed ``|c'(u_j)|``
(``SPEED``), the unwrapped heading (``NODE_PSI``) and the curvature (``NODE_KAPPA``)
(:func:`chain_nodes`: Simpson's rule on each interval).

A point of the chain at an arclength ``s`` (:func:`point`) lies in one node interval
(:func:`locate`): its parameter ``u(s)`` is the cubic Hermite interpolation of the inverse of
the arclength between the interval's nodes (slopes ``1 / |c'|``), its position the quintic at
``u``, its heading the cubic Hermite interpolation of the nodes' headings (slopes the
curvature). A path's table is its points at ``s_k = k ds``, each computed in its interval
(:func:`interval_samples`): all at once for a :class:`~vision_avoid_env.paths.Path`
(:func:`chain_samples`), or as the robot first reads them for an episode of the env
(:mod:`~vision_avoid_env.core.tracking`), so that a reset computes only the samples it reads.
The functions on points and samples take ``segments`` and ``nodes`` with a leading axis of paths
(the batch's episodes) and the path's index ``e``, so that one rule serves a path on its own (an
axis of one) and the batch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Simpson intervals per segment (:func:`chain_nodes`); nodes at their ends. On the generator's
#: paths (chords up to 14 m) the arclength is exact to about 1e-7 m and a sample lies within
#: 1e-6 m of its abscissa (against ``kappa ds^2 / 8 = 2e-5`` m, the table's interpolation error
#: at the generator's curvature bound; ``tests/test_paths.py`` checks both).
INTERVALS = 32
#: Columns of ``nodes``: chain arclength, speed, unwrapped heading, curvature.
ARC, SPEED, NODE_PSI, NODE_KAPPA = range(4)
N_NODE = 4


#: Veltkamp's splitting factor ``2^27 + 1`` (exact products of doubles, :func:`_exact_square`).
_SPLIT = 134217729.0


@njit(cache=True)
def _exact_square(x):
    """``(hi, lo)`` with ``hi = fl(x x)`` and ``hi + lo = x x`` exactly (Dekker)."""
    c = _SPLIT * x
    xh = c - (c - x)
    xl = x - xh
    hi = x * x
    lo = ((xh * xh - hi) + 2.0 * xh * xl) + xl * xl
    return hi, lo


@njit(cache=True)
def _exact_product(x, y):
    """``(hi, lo)`` with ``hi = fl(x y)`` and ``hi + lo = x y`` exactly (Dekker)."""
    c = _SPLIT * x
    xh = c - (c - x)
    xl = x - xh
    c = _SPLIT * y
    yh = c - (c - y)
    yl = y - yh
    hi = x * y
    lo = (((xh * yh - hi) + xh * yl) + xl * yh) + xl * yl
    return hi, lo


@njit(cache=True)
def chord_length(dx: float, dy: float) -> float:
    """``hypot(dx, dy)`` as CPython's ``math.hypot`` computes it (its ``vector_norm``: scaled
    compensated sum of squares, square root, one differential correction), so that the chords
    of a path are those of the pure-Python construction bit for bit (libm's ``hypot`` differs in
    the last bit for about 1 in 200 inputs)."""
    ax, ay = abs(dx), abs(dy)
    big = max(ax, ay)
    if math.isinf(big):
        return big
    if math.isnan(dx) or math.isnan(dy):
        return math.nan
    if big == 0.0:
        return big
    _, e = math.frexp(big)
    if e < -1023:  # (subnormal chords: no path has them)
        return math.hypot(dx, dy)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (ax, ay):
        hi, lo = _exact_square(v * scale)
        total = csum + hi
        frac2 += hi - (total - csum)
        csum = total
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _exact_product(-h, h)
    total = csum + hi
    frac2 += hi - (total - csum)
    csum = total
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return h / scale


@njit(cache=True)
def segment_coefficients(x0, y0, psi0, kappa0, x1, y1, psi1, kappa1, out) -> bool:
    """Coefficients of the G2 quintic Hermite segment between two waypoints into ``out``
    (2 rows x, y; powers 0..5); False (``out`` untouched) when the waypoints coincide.

    Each coordinate matches position, first derivative ``sigma t`` and second derivative
    ``sigma^2 kappa n`` at both ends (tangent ``t``, normal ``n``, ``sigma`` the chord length).
    """
    chord = chord_length(x1 - x0, y1 - y0)
    if not chord > 0.0:
        return False
    cos0, sin0 = math.cos(psi0), math.sin(psi0)
    cos1, sin1 = math.cos(psi1), math.sin(psi1)
    chord2 = chord * chord
    for row in range(2):
        if row == 0:
            p0, p1, t0, t1, n0, n1 = x0, x1, cos0, cos1, -sin0, -sin1
        else:
            p0, p1, t0, t1, n0, n1 = y0, y1, sin0, sin1, cos0, cos1
        d0, d1 = chord * t0, chord * t1
        a0, a1 = chord2 * kappa0 * n0, chord2 * kappa1 * n1
        dp = p1 - p0
        out[row, 0] = p0
        out[row, 1] = d0
        out[row, 2] = a0 / 2.0
        out[row, 3] = 10 * dp - 6 * d0 - 4 * d1 - 1.5 * a0 + 0.5 * a1
        out[row, 4] = -15 * dp + 8 * d0 + 7 * d1 + 1.5 * a0 - a1
        out[row, 5] = 6 * dp - 3 * d0 - 3 * d1 - 0.5 * a0 + 0.5 * a1
    return True


@njit(cache=True)
def chain_rows(waypoints):
    """The ``segments`` (m, 6, 6) of the chain through ``waypoints`` ((m + 1, 4): x, y, psi,
    kappa) as the module docstring describes; empty (m = 0) when two consecutive waypoints
    coincide."""
    m = waypoints.shape[0] - 1
    segments = np.zeros((m, 6, 6))
    coeffs = np.empty((2, 6))
    for i in range(m):
        a, b = waypoints[i], waypoints[i + 1]
        if not segment_coefficients(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], coeffs):
            return np.zeros((0, 6, 6))
        for k in range(6):
            segments[i, 0, k], segments[i, 1, k] = coeffs[0, k], coeffs[1, k]
        for k in range(5):  # first derivative: (k + 1) a_{k+1}
            segments[i, 2, k] = coeffs[0, k + 1] * (k + 1.0)
            segments[i, 3, k] = coeffs[1, k + 1] * (k + 1.0)
        for k in range(4):  # second derivative: (k + 2) (k + 1) a_{k+2}
            factor = (k + 2.0) * (k + 1.0)
            segments[i, 4, k] = coeffs[0, k + 2] * factor
            segments[i, 5, k] = coeffs[1, k + 2] * factor
    return segments


@njit(cache=True, inline="always")
def _horner(segments, e, i, row, u, degree):
    """Row ``row`` of segment ``i`` of path ``e`` at ``u`` (its ``degree + 1`` coefficients,
    Horner's scheme; scalar reads, no row views, in the kernels' hot loops)."""
    value = segments[e, i, row, degree]
    for k in range(degree - 1, -1, -1):
        value = value * u + segments[e, i, row, k]
    return value


@njit(cache=True, inline="always")
def _curvature(segments, e, i, u, dx, dy):
    """The curvature ``(x' y'' - y' x'') / |c'|^3`` of segment ``i`` of path ``e`` at ``u``
    where ``c' = (dx, dy)``."""
    ddx, ddy = _horner(segments, e, i, 4, u, 3), _horner(segments, e, i, 5, u, 3)
    speed2 = dx * dx + dy * dy
    return (dx * ddy - dy * ddx) / (speed2 * math.sqrt(speed2))


@njit(cache=True, inline="always")
def _wrapped(angle):
    """``angle`` wrapped to [-pi, pi) (a few turns at most: a step between neighbouring nodes)."""
    while angle >= math.pi:
        angle -= 2.0 * math.pi
    while angle < -math.pi:
        angle += 2.0 * math.pi
    return angle


@njit(cache=True)
def chain_nodes(segments):
    """The chain's ``nodes`` (module docstring) of its ``segments`` (m, 6, 6).

    Each interval's length and turn by Simpson's rule (error ``O(h^5)``) on the speed ``|c'|``
    and the turn rate ``d psi / du = (x' y'' - y' x'') / |c'|^2`` at its ends and midpoint; a
    segment's heading starts at ``atan2`` of its tangent (within pi of the chain's heading so
    far) and goes on by the turns; a node's curvature is its turn rate over its speed. Empty
    (m = 0) when the tangent vanishes at a Simpson point or reverses between two (a cusp).
    """
    m, k = segments.shape[0], INTERVALS
    nodes = np.empty((m, k + 1, N_NODE))
    speed, turn = np.empty(2 * k + 1), np.empty(2 * k + 1)
    tx, ty = np.empty(2 * k + 1), np.empty(2 * k + 1)
    chain = segments[None]
    total = heading = 0.0
    for i in range(m):
        for q in range(2 * k + 1):  # (no branch: the compiler vectorises it)
            u = q / (2.0 * k)
            dx, dy = _horner(chain, 0, i, 2, u, 4), _horner(chain, 0, i, 3, u, 4)
            ddx, ddy = _horner(chain, 0, i, 4, u, 3), _horner(chain, 0, i, 5, u, 3)
            speed2 = dx * dx + dy * dy
            speed[q], turn[q] = math.sqrt(speed2), (dx * ddy - dy * ddx) / speed2
            tx[q], ty[q] = dx, dy
        for q in range(2 * k + 1):
            if not speed[q] >= 1e-9 or (q and tx[q] * tx[q - 1] + ty[q] * ty[q - 1] <= 0.0):
                return np.zeros((0, k + 1, N_NODE))
        start = math.atan2(ty[0], tx[0])
        heading = start if i == 0 else heading + _wrapped(start - heading)
        nodes[i, 0, ARC], nodes[i, 0, NODE_PSI] = total, heading
        for j in range(k):
            total += (speed[2 * j] + 4.0 * speed[2 * j + 1] + speed[2 * j + 2]) / (6.0 * k)
            heading += (turn[2 * j] + 4.0 * turn[2 * j + 1] + turn[2 * j + 2]) / (6.0 * k)
            nodes[i, j + 1, ARC], nodes[i, j + 1, NODE_PSI] = total, heading
        for j in range(k + 1):
            nodes[i, j, SPEED] = speed[2 * j]
            nodes[i, j, NODE_KAPPA] = turn[2 * j] / speed[2 * j]
    return nodes


@njit(cache=True)
def grid(nodes, ds, length):
    """``(step, size)`` of the chain's table: the spacing closest to ``ds`` that divides its
    arclength into whole steps, and the number of samples over the first ``length`` metres
    (rounded to the grid; the whole chain when ``length < 0``)."""
    total = nodes[nodes.shape[0] - 1, INTERVALS, ARC]
    n = max(2, int(np.rint(total / ds)) + 1)
    step = total / (n - 1)
    size = n if length < 0.0 else min(n, max(2, int(np.rint(length / step)) + 1))
    return step, size


@njit(cache=True, inline="always")
def clipped(nodes, e, m, s):
    """Arclength ``s`` clipped to path ``e``'s chain (``m`` segments)."""
    return min(max(s, 0.0), nodes[e, m - 1, INTERVALS, ARC])


@njit(cache=True, inline="always")
def locate(nodes, e, m, s):
    """``(i, j)``: the segment and node interval of path ``e`` (``m`` segments) holding
    arclength ``s`` (clipped), by bisection: the last node at or below ``s``."""
    i = 0
    while i + 1 < m and nodes[e, i + 1, 0, ARC] <= s:
        i += 1
    lo, hi = 0, INTERVALS
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if nodes[e, i, mid, ARC] <= s:
            lo = mid
        else:
            hi = mid
    return i, lo


@njit(cache=True, inline="always")
def _hermite(t, f0, f1, slope0, slope1):
    """The cubic on [0, 1] with values ``f0, f1`` and slopes ``slope0, slope1`` at ``t``."""
    return (
        f0 + t * t * (3.0 - 2.0 * t) * (f1 - f0) + t * (1.0 - t) * ((1.0 - t) * slope0 - t * slope1)
    )


@njit(cache=True, inline="always")
def interval(nodes, e, i, j):
    """What :func:`point` reads of node interval ``j`` of segment ``i`` of path ``e``: its start
    ``s0`` and length ``h``, the slopes ``h K / |c'|`` of ``u`` and ``h kappa`` of the heading
    at its two nodes (``K`` = :data:`INTERVALS`), and the two headings; computed once for the
    samples of an interval."""
    s0 = nodes[e, i, j, ARC]
    h = nodes[e, i, j + 1, ARC] - s0
    k = INTERVALS
    return (
        s0, h, h * k / nodes[e, i, j, SPEED], h * k / nodes[e, i, j + 1, SPEED],
        nodes[e, i, j, NODE_PSI], nodes[e, i, j + 1, NODE_PSI], h * nodes[e, i, j, NODE_KAPPA],
        h * nodes[e, i, j + 1, NODE_KAPPA],
    )  # fmt: skip


@njit(cache=True, inline="always")
def point(segments, e, i, j, at, s):
    """``(x, y, psi, u)`` at arclength ``s`` in node interval ``j`` of segment ``i`` (``at`` its
    :func:`interval`): the parameter ``u``, the inverse of the arclength by cubic Hermite
    interpolation between the nodes (slopes ``du/ds = 1 / |c'|``); the position on the quintic
    at ``u``; the heading, cubic Hermite between the nodes' headings with their curvatures as
    slopes (``d psi / ds = kappa``)."""
    s0, h, du0, du1, psi0, psi1, dpsi0, dpsi1 = at
    t = (s - s0) / h
    u = (j + _hermite(t, 0.0, 1.0, du0, du1)) / INTERVALS
    psi = _hermite(t, psi0, psi1, dpsi0, dpsi1)
    return _horner(segments, e, i, 0, u, 5), _horner(segments, e, i, 1, u, 5), psi, u


@njit(cache=True)
def chain_point(segments, nodes, e, m, s):
    """``(x, y, psi)`` of path ``e`` (``m`` segments) at arclength ``s`` (clipped to the chain):
    :func:`point` in the interval :func:`locate` finds."""
    s = clipped(nodes, e, m, s)
    i, j = locate(nodes, e, m, s)
    x, y, psi, _ = point(segments, e, i, j, interval(nodes, e, i, j), s)
    return x, y, psi


@njit(cache=True, inline="always")
def _first_sample(a, step):
    """The first grid index ``q`` with ``q step >= a``."""
    q = max(int(math.ceil(a / step)), 0)
    while q > 0 and (q - 1) * step >= a:
        q -= 1
    while q * step < a:
        q += 1
    return q


@njit(cache=True)
def interval_samples(segments, nodes, e, m, i, j, step, size, first, end, out, o) -> None:
    """The samples ``first <= q < end`` of path ``e``'s table (``size`` samples of spacing
    ``step``; ``m`` segments) whose abscissae lie in node interval ``j`` of segment ``i`` (the
    chain's last interval also takes the abscissae past its end, clipped), each :func:`point`,
    into ``out[o, q]``: ``x, y, psi``, and ``kappa`` where ``out`` has a fourth column. Every
    sample is computed in its interval, so the env, which computes samples as the robot first
    reads them (:func:`~vision_avoid_env.core.tracking.fill`), and a path, which computes all of
    them at once (:func:`chain_samples`), have the same table to the last bit."""
    k = INTERVALS
    total = nodes[e, m - 1, k, ARC]
    q0 = 0 if i == 0 and j == 0 else _first_sample(nodes[e, i, j, ARC], step)
    last = i == m - 1 and j == k - 1
    q1 = size if last else _first_sample(nodes[e, i, j + 1, ARC], step)
    at = interval(nodes, e, i, j)
    for q in range(max(q0, first), min(q1, end, size)):
        s = min(q * step, total)
        x, y, psi, u = point(segments, e, i, j, at, s)
        out[o, q, 0], out[o, q, 1], out[o, q, 2] = x, y, psi
        if out.shape[2] > 3:
            dx, dy = _horner(segments, e, i, 2, u, 4), _horner(segments, e, i, 3, u, 4)
            out[o, q, 3] = _curvature(segments, e, i, u, dx, dy)


@njit(cache=True)
def chain_samples(segments, nodes, step, size):
    """The table (4, size) of a chain (``segments`` and ``nodes`` of one path, leading axis
    one): rows ``x, y, psi, kappa`` at ``s_k = k step`` (:func:`interval_samples` of every
    interval; the curvature that of the quintic at ``u(s_k)``)."""
    out = np.empty((1, size, 4))
    m = nodes.shape[1]
    for i in range(m):
        for j in range(INTERVALS):
            interval_samples(segments, nodes, 0, m, i, j, step, size, 0, size, out, 0)
    return out[0].T.copy()


@njit(cache=True)
def curviest(nodes, length):
    """The largest ``|kappa|`` (1/m) at the nodes within the chain's first ``length`` metres
    (NaN when a curvature is)."""
    largest = 0.0
    for i in range(nodes.shape[0]):
        for j in range(INTERVALS + 1):
            if nodes[i, j, ARC] > length:
                return largest
            bend = abs(nodes[i, j, NODE_KAPPA])
            if not bend <= largest:
                largest = bend
    return largest
