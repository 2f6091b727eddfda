"""Prescribed paths: quintic segments tabulated by arclength (ALGORITHMS.md section 6).

Sec. IV of the paper builds its desired path from "two fifth-order polynomial curves". A path here is a
chain of quintic segments, each of ``x`` and ``y`` a quintic in a segment parameter ``u in [0, 1]``, joined
with matching position, tangent and curvature (G2), then tabulated on a uniform arclength grid
``s -> (x, y, psi, kappa)``. Linear interpolation on the grid keeps the error below ``kappa ds^2 / 8``
(well under 1 mm for the default ``ds``). The same :class:`Path` type holds paths built from poses (the
reference agent's deformed paths, which are integrated from inputs, Eq. 2), so agents receive and
produce one public type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Default arclength spacing of the table (m); interpolation error <= kappa ds^2 / 8.
DEFAULT_DS = 0.02
#: Parameter samples per metre of chord used to integrate a segment's arclength.
_SAMPLES_PER_METRE = 400


@dataclass(frozen=True)
class Waypoint:
    """A pose the path passes through: position (m), heading (rad) and curvature (1/m)."""

    x: float
    y: float
    psi: float
    kappa: float = 0.0


@dataclass(frozen=True)
class Projection:
    """Closest point of a path to a query point.

    Attributes
    ----------
    s : arclength of the closest point (m).
    cross_track : signed lateral offset of the query point in the path's Serret-Frenet frame (m,
        positive to the left of the path direction).
    heading : path heading at ``s`` (rad, unwrapped as in the table).
    """

    s: float
    cross_track: float
    heading: float


def quintic_segment(start: Waypoint, end: Waypoint) -> np.ndarray:
    """Coefficients (2, 6) of a G2 quintic Hermite segment from ``start`` to ``end``.

    Each coordinate ``c(u) = sum_k a_k u^k`` matches position, first derivative ``sigma t`` and second
    derivative ``sigma^2 kappa n`` at both ends (tangent ``t``, normal ``n``, parameter speed
    ``sigma`` = chord length), so consecutive segments join with continuous position, tangent and
    curvature. Rows are x and y, columns the powers 0..5.
    """
    chord = math.hypot(end.x - start.x, end.y - start.y)
    if chord <= 0.0:
        raise ValueError("consecutive waypoints coincide: a path segment needs a positive length")
    p0, p1 = np.array([start.x, start.y]), np.array([end.x, end.y])
    t0 = np.array([math.cos(start.psi), math.sin(start.psi)])
    t1 = np.array([math.cos(end.psi), math.sin(end.psi)])
    n0, n1 = np.array([-t0[1], t0[0]]), np.array([-t1[1], t1[0]])
    d0, d1 = chord * t0, chord * t1
    a0, a1 = chord**2 * start.kappa * n0, chord**2 * end.kappa * n1
    coeffs = np.stack(
        (
            p0,
            d0,
            a0 / 2.0,
            10 * (p1 - p0) - 6 * d0 - 4 * d1 - 1.5 * a0 + 0.5 * a1,
            -15 * (p1 - p0) + 8 * d0 + 7 * d1 + 1.5 * a0 - a1,
            6 * (p1 - p0) - 3 * d0 - 3 * d1 - 0.5 * a0 + 0.5 * a1,
        ),
        axis=1,
    )
    return coeffs


def _eval_quintic(coeffs: np.ndarray, u: np.ndarray):
    """Position, first and second derivatives of a quintic segment at parameters ``u``."""
    powers = np.arange(6)
    basis = u[:, None] ** powers
    d1 = np.zeros_like(basis)
    d1[:, 1:] = powers[1:] * u[:, None] ** (powers[1:] - 1)
    d2 = np.zeros_like(basis)
    d2[:, 2:] = powers[2:] * (powers[2:] - 1) * u[:, None] ** (powers[2:] - 2)
    return basis @ coeffs.T, d1 @ coeffs.T, d2 @ coeffs.T


class Path:
    """A planar path tabulated on a uniform arclength grid ``s_k = k ds``, ``k = 0..N-1``.

    Attributes ``s``, ``x``, ``y``, ``psi`` (unwrapped heading, rad) and ``kappa`` (curvature, 1/m) are
    read-only arrays of the table; ``length`` (m) and ``ds`` (m) its extent and spacing. Build one with
    :meth:`from_waypoints` (quintic segments) or :meth:`from_poses` (a sampled admissible curve).
    """

    def __init__(self, x, y, psi, kappa, ds: float):
        arrays = [np.array(a, dtype=float) for a in (x, y, psi, kappa)]
        n = arrays[0].size
        if n < 2 or any(a.shape != (n,) for a in arrays):
            raise ValueError("a path table needs at least two samples of x, y, psi, kappa")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise ValueError("a path table must be finite")
        if not ds > 0.0:
            raise ValueError(f"path spacing ds must be positive, got {ds}")
        for a in arrays:
            a.setflags(write=False)
        self.x, self.y, self.psi, self.kappa = arrays
        self.ds = float(ds)
        self.length = (n - 1) * self.ds
        self.s = np.arange(n) * self.ds
        self.s.setflags(write=False)
        self._cos = np.cos(self.psi)
        self._sin = np.sin(self.psi)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_waypoints(cls, waypoints, ds: float = DEFAULT_DS) -> Path:
        """Chain G2 quintic segments through ``waypoints`` (sequence of :class:`Waypoint` or tuples
        ``(x, y, psi[, kappa])``) and tabulate the result by arclength."""
        wps = [w if isinstance(w, Waypoint) else Waypoint(*w) for w in waypoints]
        if len(wps) < 2:
            raise ValueError("a path needs at least two waypoints")
        points, firsts, seconds = [], [], []
        for a, b in zip(wps[:-1], wps[1:], strict=True):
            coeffs = quintic_segment(a, b)
            chord = math.hypot(b.x - a.x, b.y - a.y)
            n = max(200, int(chord * _SAMPLES_PER_METRE))
            u = np.linspace(0.0, 1.0, n + 1)
            p, d1, d2 = _eval_quintic(coeffs, u)
            sl = slice(0, None) if not points else slice(1, None)
            points.append(p[sl])
            firsts.append(d1[sl])
            seconds.append(d2[sl])
        p, d1, d2 = (np.concatenate(a) for a in (points, firsts, seconds))
        speed = np.hypot(d1[:, 0], d1[:, 1])
        if np.any(speed < 1e-9):
            raise ValueError(
                "the waypoints give a path with a cusp (zero tangent): move or reorient them"
            )
        # Arclength as the chord length of the dense polyline (error O(kappa^2 h^3) per chord).
        seg = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
        s_dense = np.concatenate(([0.0], np.cumsum(seg)))
        psi_dense = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
        kappa_dense = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
        return cls._resample(s_dense, p[:, 0], p[:, 1], psi_dense, kappa_dense, ds)

    @classmethod
    def from_poses(cls, x, y, psi, ds: float = DEFAULT_DS) -> Path:
        """Tabulate a densely sampled curve given by poses (e.g. integrated from inputs, Eq. 2).

        Arclength is the cumulative chord length; curvature is ``d psi / d s`` by central differences.
        """
        x, y, psi = (np.asarray(a, dtype=float) for a in (x, y, psi))
        seg = np.hypot(np.diff(x), np.diff(y))
        if np.any(seg <= 0.0):
            raise ValueError(
                "poses must be distinct consecutive points (a path cannot stop or cusp)"
            )
        s_dense = np.concatenate(([0.0], np.cumsum(seg)))
        psi = np.unwrap(psi)
        kappa = np.gradient(psi, s_dense)
        return cls._resample(s_dense, x, y, psi, kappa, ds)

    @classmethod
    def _resample(cls, s_dense, x, y, psi, kappa, ds: float) -> Path:
        n = max(2, int(round(s_dense[-1] / ds)) + 1)
        grid = np.linspace(0.0, s_dense[-1], n)
        step = grid[1] - grid[0]
        return cls(*(np.interp(grid, s_dense, a) for a in (x, y, psi, kappa)), ds=step)

    # ------------------------------------------------------------------ queries
    def at(self, s):
        """Interpolated ``(x, y, psi, kappa)`` at arclength ``s`` (scalar or array, clipped to the path)."""
        if np.ndim(s) == 0:
            u = min(max(float(s), 0.0), self.length) / self.ds
            k = min(int(u), self.x.size - 2)
            w = u - k
            return tuple(
                float(a[k] + w * (a[k + 1] - a[k])) for a in (self.x, self.y, self.psi, self.kappa)
            )
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return tuple(np.interp(s, self.s, a) for a in (self.x, self.y, self.psi, self.kappa))

    def frenet_errors(self, x: float, y: float, s: float):
        """Along-track and cross-track errors ``(s1, y1) = R(psi_P)^T (p - p_d(s))`` at abscissa ``s``.

        This is the error of a point relative to a virtual target at ``s`` (ALGORITHMS.md section 5).
        """
        px, py, psi, _ = self.at(s)
        c, sn = math.cos(psi), math.sin(psi)
        dx, dy = x - px, y - py
        return c * dx + sn * dy, -sn * dx + c * dy

    def project(
        self, x: float, y: float, s_hint: float | None = None, window: float = 5.0
    ) -> Projection:
        """Closest point of the path to ``(x, y)``.

        With ``s_hint`` the search is local, over ``[s_hint - window, s_hint + window]`` (m): the right
        choice while following a path, where a global search could jump to another branch of a winding
        path. Without it the whole table is searched. The grid minimum is refined on the neighbouring
        table segments by orthogonal projection.
        """
        if s_hint is None:
            lo, hi = 0, self.x.size
        else:
            lo = max(0, int((s_hint - window) / self.ds))
            hi = min(self.x.size, int((s_hint + window) / self.ds) + 2)
        dx = self.x[lo:hi] - x
        dy = self.y[lo:hi] - y
        k = lo + int(np.argmin(dx * dx + dy * dy))
        best_s, best_d2 = self.s[k], math.inf
        for j in (k - 1, k):
            if 0 <= j < self.x.size - 1:
                ax, ay = self.x[j], self.y[j]
                ex, ey = self.x[j + 1] - ax, self.y[j + 1] - ay
                t = min(max(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0), 1.0)
                qx, qy = ax + t * ex - x, ay + t * ey - y
                d2 = qx * qx + qy * qy
                if d2 < best_d2:
                    best_s, best_d2 = (j + t) * self.ds, d2
        _, cross = self.frenet_errors(x, y, best_s)
        return Projection(s=float(best_s), cross_track=cross, heading=self.at(best_s)[2])

    def preview(
        self, x: float, y: float, psi: float, s: float, distances: np.ndarray
    ) -> np.ndarray:
        """Path points at ``s + distances`` (clipped to the end) in the robot frame, shape (len, 2)."""
        px, py, _, _ = self.at(s + distances)
        dx, dy = px - x, py - y
        c, sn = math.cos(psi), math.sin(psi)
        return np.stack((c * dx + sn * dy, -sn * dx + c * dy), axis=-1)

    @property
    def start(self) -> Waypoint:
        """Pose and curvature at ``s = 0``."""
        return Waypoint(self.x[0], self.y[0], self.psi[0], self.kappa[0])

    @property
    def end(self) -> Waypoint:
        """Pose and curvature at ``s = length``."""
        return Waypoint(self.x[-1], self.y[-1], self.psi[-1], self.kappa[-1])
