"""The quintic path table: arclength of chained quintic segments and their samples on a grid.

A path (:meth:`vision_avoid_env.paths.Path.from_waypoints`) is a chain of ``m`` quintic
segments; ``rows`` (6 powers, 6 rows, m) holds the coefficients of ``x, y, x', y', x'', y''`` of
each segment in its parameter ``u in [0, 1]``, powers first (Horner's order). These kernels are
the table's two loops: the arclength ``S_i(u)`` of each segment by Simpson's rule on a uniform
``u`` grid (:func:`arclength_nodes`), and the grid arclengths' parameters, found by linear
inversion of ``S`` along the chain, with the six rows evaluated there (:func:`tabulate`). They
repeat the operations of NumPy's vectorised form one sample at a time (``np.interp``'s rule
included), so paths come out the same to the last bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def arclength_nodes(rows, u, intervals):
    """Cumulative arclength ``S_i(u_j)`` (m, intervals + 1) of each segment at ``u_j = u[2 j]``.

    ``u`` is the Simpson grid ``k / (2 intervals)``: the speed ``|c'(u)|`` at an interval's ends
    and midpoint gives its length (error ``O(h^5)``). Returns an empty array when the speed
    vanishes at a sample (a cusp). The speeds of a segment are one loop without a branch (the
    cusp check follows it), which the compiler vectorises; each lane rounds as the scalar
    Horner scheme does, so the nodes are the same to the last bit.
    """
    m = rows.shape[2]
    s = np.zeros((m, intervals + 1))
    speed = np.empty(u.shape[0])
    for i in range(m):
        a, b = rows[:, 2, i], rows[:, 3, i]  # the coefficients of x' and y', powers first
        for k in range(u.shape[0]):  # (Horner's order)
            x = u[k]
            dx = (((a[4] * x + a[3]) * x + a[2]) * x + a[1]) * x + a[0]
            dy = (((b[4] * x + b[3]) * x + b[2]) * x + b[1]) * x + b[0]
            speed[k] = math.sqrt(dx * dx + dy * dy)
        cusp = False
        for k in range(u.shape[0]):
            cusp |= speed[k] < 1e-9
        if cusp:
            return np.zeros((0, 0))
        total = 0.0
        for j in range(intervals):
            total += (speed[2 * j] + 4.0 * speed[2 * j + 1] + speed[2 * j + 2]) / (6.0 * intervals)
            s[i, j + 1] = total
    return s


@njit(cache=True)
def tabulate(rows, starts, s_nodes, u_nodes, grid):
    """Rows ``x, y, x', y', x'', y''`` (6, len(grid)) of the chain at the grid arclengths.

    Along the chain the parameter ``i + u`` of segment ``i`` grows with the arclength
    ``starts[i] + S_i(u)``; each grid arclength is mapped to its parameter by linear
    interpolation between these nodes (``np.interp``: the last node at or below it), then the
    owning segment's rows are evaluated there.
    """
    m, nodes = s_nodes.shape
    size = m * nodes
    xp = np.empty(size)
    fp = np.empty(size)
    for i in range(m):
        for j in range(nodes):
            xp[i * nodes + j] = starts[i] + s_nodes[i, j]
            fp[i * nodes + j] = i + u_nodes[j]
    count = grid.shape[0]
    owners = np.empty(count, dtype=np.int64)
    params = np.empty(count)
    j = 0
    for k in range(count):
        g = grid[k]
        while j + 1 < size and xp[j + 1] <= g:
            j += 1
        if g >= xp[size - 1]:
            chain = fp[size - 1]
        elif g <= xp[0] and not xp[0] == g:
            chain = fp[0]
        elif xp[j] == g:
            chain = fp[j]
        else:
            slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
            chain = slope * (g - xp[j]) + fp[j]
        owners[k] = owner = min(int(chain), m - 1)
        params[k] = chain - owner
    # Each row on each owner's run of grid points, the six coefficients held (Horner's order).
    out = np.empty((6, count))
    for row in range(6):
        k = 0
        while k < count:
            owner = owners[k]
            c0, c1, c2 = rows[0, row, owner], rows[1, row, owner], rows[2, row, owner]
            c3, c4, c5 = rows[3, row, owner], rows[4, row, owner], rows[5, row, owner]
            end = k
            while end < count and owners[end] == owner:
                end += 1
            for q in range(k, end):
                u = params[q]
                out[row, q] = ((((c5 * u + c4) * u + c3) * u + c2) * u + c1) * u + c0
            k = end
    return out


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
    """The rows of the chain of segments through ``waypoints`` ((m + 1, 4): x, y, psi, kappa):
    ``(rows, longest)`` with ``rows`` (6 powers, 6 rows x, y, x', y', x'', y'', m) as the module
    docstring describes and ``longest`` the longest chord (m); ``rows`` is empty (m = 0) when two
    consecutive waypoints coincide."""
    m = waypoints.shape[0] - 1
    rows = np.zeros((6, 6, m))
    coeffs = np.empty((2, 6))
    longest = 0.0
    for i in range(m):
        a, b = waypoints[i], waypoints[i + 1]
        if not segment_coefficients(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], coeffs):
            return np.zeros((6, 6, 0)), 0.0
        longest = max(longest, chord_length(b[0] - a[0], b[1] - a[1]))
        for k in range(6):
            rows[k, 0, i], rows[k, 1, i] = coeffs[0, k], coeffs[1, k]
        for k in range(5):  # first derivative: (k + 1) a_{k+1}
            rows[k, 2, i] = coeffs[0, k + 1] * (k + 1.0)
            rows[k, 3, i] = coeffs[1, k + 1] * (k + 1.0)
        for k in range(4):  # second derivative: (k + 2) (k + 1) a_{k+2}
            factor = (k + 2.0) * (k + 1.0)
            rows[k, 4, i] = coeffs[0, k + 2] * factor
            rows[k, 5, i] = coeffs[1, k + 2] * factor
    return rows, longest


#: Fewest Simpson intervals per segment in :func:`chain_table`.
MIN_INTERVALS = 16


@njit(cache=True)
def chain_table(rows, longest, ds, length):
    """The chain's table on a uniform arclength grid of spacing about ``ds``: ``(table, step)``
    with ``table`` (6, size) the rows ``x, y, x', y', x'', y''`` at the grid points and ``step``
    the exact spacing (the total arclength over a whole number of steps); only the first
    ``length`` metres (rounded to the grid) when ``length >= 0``. ``table`` is empty when the
    path has a cusp (zero tangent).

    Each segment's arclength is Simpson-integrated with about one interval per ``ds`` of its
    longest chord (at least :data:`MIN_INTERVALS`), then inverted by :func:`tabulate`.
    """
    intervals = max(MIN_INTERVALS, math.ceil(longest / ds))
    u = np.arange(2 * intervals + 1) / (2.0 * intervals)
    s_nodes = arclength_nodes(rows, u, intervals)
    if s_nodes.size == 0:
        return np.zeros((6, 0)), 0.0
    m = rows.shape[2]
    starts = np.zeros(m + 1)
    for i in range(m):
        starts[i + 1] = starts[i] + s_nodes[i, intervals]
    total = starts[m]
    n = max(2, int(np.rint(total / ds)) + 1)
    step = total / (n - 1)
    kept = n if length < 0.0 else min(n, max(2, int(np.rint(length / step)) + 1))
    grid = np.arange(kept) * step
    if kept == n:
        grid[kept - 1] = total
    return tabulate(rows, starts, s_nodes, u[::2].copy(), grid), step


@njit(cache=True)
def curvature(table, out) -> None:
    """Signed curvature (1/m) at each column of a :func:`chain_table` table into ``out``:
    ``(x' y'' - y' x'') / |c'|^3``."""
    for k in range(table.shape[1]):
        dx, dy, ddx, ddy = table[2, k], table[3, k], table[4, k], table[5, k]
        speed2 = dx * dx + dy * dy
        out[k] = (dx * ddy - dy * ddx) / (speed2 * math.sqrt(speed2))


@njit(cache=True)
def headings(dx, dy):
    """Unwrapped headings ``atan2(dy, dx)`` (rad) of a table's tangents: each step between
    neighbours wrapped to (-pi, pi] as ``numpy.unwrap`` does (the steps' sum from the first
    heading), the headings as they are when no step leaves (-pi, pi)."""
    size = dx.shape[0]
    out = np.empty(size)
    continuous = True
    for k in range(size):
        out[k] = math.atan2(dy[k], dx[k])
        if k and not (-math.pi < out[k] - out[k - 1] < math.pi):
            continuous = False
    if continuous:
        return out
    first, total = out[0], 0.0
    previous = first
    for k in range(1, size):
        step = out[k] - previous
        previous = out[k]
        step -= 2.0 * math.pi * np.round(step / (2.0 * math.pi))
        total += step
        out[k] = first + total
    return out
