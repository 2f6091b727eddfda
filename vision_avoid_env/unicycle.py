"""Unicycle kinematics, Eq. (3): ``x' = v cos psi``, ``y' = v sin psi``, ``psi' = r``.

For inputs ``(v, r)`` held constant over a step ``dt`` the motion is an exact circular arc (a straight
line when ``r == 0``), so the step is integrated in closed form rather than with Euler.
"""

from __future__ import annotations

import math

import numpy as np

#: Below this |r dt| (rad) the arc formulas switch to their series expansion (no 0/0).
_SMALL_TURN = 1e-6
_TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """Wrap an angle (scalar or array, rad) to the interval (-pi, pi]: ``pi - ((pi - a) mod 2 pi)``.

    A Python float takes a ``math``-only path whose IEEE operations equal numpy's (``%`` on floats
    is ``numpy.mod``), so scalar and array results agree bit for bit (the batched env relies on it).
    """
    if type(angle) is float:
        return math.pi - (math.pi - angle) % _TWO_PI
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), _TWO_PI)
    return float(wrapped) if wrapped.ndim == 0 else wrapped


def wrap_angle_in_place(a: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle` of a float64 array, written into it (the same operations); returns it."""
    np.subtract(math.pi, a, out=a)
    np.mod(a, _TWO_PI, out=a)
    np.subtract(math.pi, a, out=a)
    return a


def arc_step(x: float, y: float, psi: float, v: float, r: float, dt: float):
    """Exact solution of Eq. (3) after ``dt`` seconds with constant speed ``v`` and yaw rate ``r``.

    Parameters are scalars in SI units (m, rad, m/s, rad/s, s). Returns ``(x, y, psi)`` with ``psi``
    unwrapped (``psi + r dt``); wrap it where a bounded angle is needed.

    With ``h = r dt``: ``dx = v dt sinc-like terms``, i.e. ``dx = v (sin(psi + h) - sin psi) / r`` and
    ``dy = v (cos psi - cos(psi + h)) / r``, written as ``v dt [cos(psi + h/2), sin(psi + h/2)] S`` with
    ``S = sin(h/2) / (h/2)`` so that ``r -> 0`` is the straight line without a special case in the math.
    """
    half = 0.5 * r * dt
    if abs(half) < _SMALL_TURN:
        scale = 1.0 - half * half / 6.0
    else:
        scale = math.sin(half) / half
    chord = v * dt * scale
    mid = psi + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), psi + 2.0 * half


def arc_step_batch(x, y, psi, v, r, dt: float):
    """Vectorised :func:`arc_step` over arrays of robots (same formulas, same accuracy)."""
    half = 0.5 * np.asarray(r, dtype=float) * dt
    small = np.abs(half) < _SMALL_TURN
    safe = np.where(small, 1.0, half)
    scale = np.where(small, 1.0 - half * half / 6.0, np.sin(safe) / safe)
    chord = np.asarray(v, dtype=float) * dt * scale
    mid = psi + half
    return x + chord * np.cos(mid), y + chord * np.sin(mid), psi + 2.0 * half
