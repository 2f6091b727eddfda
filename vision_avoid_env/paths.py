"""Prescribed paths: quintic segments tabulated by arclength (docs/conventions.md, section 6).

Sec. IV of the paper builds its desired path from "two fifth-order polynomial curves". A path here is a
chain of quintic segments, each of ``x`` and ``y`` a quintic in a segment parameter ``u in [0, 1]``, joined
with matching position, tangent and curvature (G2), then tabulated on a uniform arclength grid
``s -> (x, y, psi, kappa)`` (:mod:`~vision_avoid_env.core.quintic`; a procedural scenario's path
computes its table when it is first read). Linear interpolation on the grid keeps the error below
``kappa ds^2 / 8`` (well under 1 mm for the default ``ds``). The same :class:`Path` type holds paths
built from poses (the reference agent's deformed paths, which are integrated from inputs, Eq. 2), so
agents receive and produce one public type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .core.quintic import chain_nodes, chain_rows, chain_samples, grid, segment_coefficients
from .core.tracking import at, project_window

#: Default arclength spacing of the table (m); interpolation error <= kappa ds^2 / 8.
DEFAULT_DS = 0.02
#: The attributes of a path's table (computed on first read for a path on a chain).
_TABLE = ("x", "y", "psi", "kappa")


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


def _as_waypoint(w) -> Waypoint:
    """``w`` (a :class:`Waypoint` or ``(x, y, psi[, kappa])``) as a Waypoint of finite floats;
    a one-line ValueError for anything else."""
    fields = (w.x, w.y, w.psi, w.kappa) if isinstance(w, Waypoint) else w
    try:
        values = [float(v) for v in fields]
    except (TypeError, ValueError):
        values = []
    if len(values) not in (3, 4) or not all(math.isfinite(v) for v in values):
        raise ValueError(f"a waypoint is (x, y, psi[, kappa]) of finite numbers, got {w!r}")
    return w if isinstance(w, Waypoint) else Waypoint(*values)


def quintic_segment(start: Waypoint, end: Waypoint) -> np.ndarray:
    """Coefficients (2, 6) of a G2 quintic Hermite segment from ``start`` to ``end``.

    Each coordinate ``c(u) = sum_k a_k u^k`` matches position, first derivative ``sigma t`` and second
    derivative ``sigma^2 kappa n`` at both ends (tangent ``t``, normal ``n``, parameter speed
    ``sigma`` = chord length), so consecutive segments join with continuous position, tangent and
    curvature. Rows are x and y, columns the powers 0..5
    (:func:`~vision_avoid_env.core.quintic.segment_coefficients`).
    """
    out = np.empty((2, 6))
    ends = [float(v) for w in (start, end) for v in (w.x, w.y, w.psi, w.kappa)]
    if not segment_coefficients(*ends, out):
        raise ValueError(_COINCIDE)
    return out


_COINCIDE = "consecutive waypoints coincide: a path segment needs a positive length"
_CUSP = (
    "the waypoints give a path with a cusp (its tangent vanishes or reverses): move or reorient "
    "them"
)


class Path:
    """A planar path tabulated on a uniform arclength grid ``s_k = k ds``, ``k = 0..N-1``.

    Attributes ``s``, ``x``, ``y``, ``psi`` (unwrapped heading, rad) and ``kappa`` (curvature, 1/m) are
    read-only arrays of the table; ``size`` its number of samples, ``length`` (m) and ``ds`` (m) its
    extent and spacing. Build one with
    :meth:`from_waypoints` (quintic segments) or :meth:`from_poses` (a sampled admissible curve).
    """

    def __init__(self, x, y, psi, kappa, ds: float):
        arrays = [np.asarray(a, dtype=float) for a in (x, y, psi, kappa)]
        n = arrays[0].size
        if n < 2 or any(a.shape != (n,) for a in arrays):
            raise ValueError("a path table needs at least two samples of x, y, psi, kappa")
        table = np.array(arrays)  # a copy: the caller's arrays stay writeable
        if not np.isfinite(table).all():
            raise ValueError("a path table must be finite")
        if not ds > 0.0:
            raise ValueError(f"path spacing ds must be positive, got {ds}")
        table.setflags(write=False)
        self.x, self.y, self.psi, self.kappa = table
        self.ds = float(ds)
        self.size = n
        self.length = (n - 1) * self.ds

    @classmethod
    def of_chain(cls, chain, step: float, size: int) -> Path:
        """A path of ``size`` samples of spacing ``step`` on a quintic chain
        (:mod:`~vision_avoid_env.core.quintic`): ``chain`` is its ``(segments, nodes)``, or an
        object whose ``chain()`` gives them when first needed
        (:class:`~vision_avoid_env.scenarios.ScenarioDraw`). ``x``, ``y``, ``psi`` and ``kappa``
        are computed when one of them is first read (the vector env hands out a thousand paths
        that no learner reads)."""
        path = cls.__new__(cls)
        path._chain = chain
        path.ds = step
        path.size = size
        path.length = (size - 1) * step
        return path

    def __getattr__(self, name: str):
        """The table of a path on a chain (:meth:`of_chain`), computed on first read."""
        chain = self.__dict__.get("_chain")
        if name not in _TABLE or chain is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        segments, nodes = chain if isinstance(chain, tuple) else chain.chain()
        table = chain_samples(segments[None], nodes[None], self.ds, self.size)
        table.setflags(write=False)
        self.x, self.y, self.psi, self.kappa = table
        return getattr(self, name)

    def __eq__(self, other) -> bool:
        """Equal when the defining tables are: the same spacing ``ds`` and the same samples of
        ``x``, ``y``, ``psi`` and ``kappa`` (so Gymnasium's ``data_equivalence`` can compare reset
        infos)."""
        if not isinstance(other, Path):
            return NotImplemented
        return self.ds == other.ds and all(
            np.array_equal(a, b)
            for a, b in zip(
                (self.x, self.y, self.psi, self.kappa), (other.x, other.y, other.psi, other.kappa)
            )
        )

    #: Equality compares arrays, so a path is not hashable (as a numpy array is not).
    __hash__ = None

    @cached_property
    def s(self) -> np.ndarray:
        """The table's arclengths ``k ds`` (m, read-only), built on first use: the vector env holds
        a thousand paths whose abscissae the simulation never reads."""
        s = np.arange(self.x.size, dtype=float) * self.ds
        s.setflags(write=False)
        return s

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_waypoints(cls, waypoints, ds: float = DEFAULT_DS, length: float | None = None) -> Path:
        """Chain G2 quintic segments through ``waypoints`` (sequence of :class:`Waypoint` or tuples
        ``(x, y, psi[, kappa])``) and tabulate the result by arclength.

        Table points lie on the quintics, at the parameter of each grid arclength (the inverse of
        each segment's Simpson-integrated arclength, interpolated between its nodes:
        :func:`~vision_avoid_env.core.quintic.chain_point`); heading and curvature are those of
        the curve at the point. With ``length`` (m) only the table's first ``length``
        metres are kept (rounded to the grid), and only they are evaluated.
        """
        if not (ds > 0.0 and math.isfinite(ds)):
            raise ValueError(f"path spacing ds must be positive and finite, got {ds}")
        wps = [_as_waypoint(w) for w in waypoints]
        if len(wps) < 2:
            raise ValueError("a path needs at least two waypoints")
        segments = chain_rows(np.array([(w.x, w.y, w.psi, w.kappa) for w in wps]))
        if segments.shape[0] == 0:
            raise ValueError(_COINCIDE)
        nodes = chain_nodes(segments)
        if nodes.shape[0] == 0:
            raise ValueError(_CUSP)
        step, size = grid(nodes, ds, -1.0 if length is None else float(length))
        path = cls.of_chain((segments, nodes), step, size)
        if not np.isfinite(path.x + path.y + path.psi + path.kappa).all():
            raise ValueError("a path table must be finite")
        return path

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
        if type(s) is float or np.ndim(s) == 0:  # the float test first: np.ndim costs ~2 us
            s = float(s)
            return tuple(
                at(a, self.ds, self.length, s) for a in (self.x, self.y, self.psi, self.kappa)
            )
        s = np.asarray(s, dtype=float)
        s = np.minimum(np.maximum(s, 0.0), self.length)  # np.clip's result, without its overhead
        return tuple(np.interp(s, self.s, a) for a in (self.x, self.y, self.psi, self.kappa))

    def frenet_errors(self, x: float, y: float, s: float):
        """Along-track and cross-track errors ``(s1, y1) = R(psi_P)^T (p - p_d(s))`` at abscissa ``s``.

        This is the error of a point relative to a virtual target at ``s`` (docs/conventions.md, section 5).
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
        s, cross, heading = project_window(
            self.x, self.y, self.psi, self.ds, self.length, float(x), float(y), lo, hi
        )
        return Projection(s=s, cross_track=cross, heading=heading)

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
