"""Unicycle kinematics, Eq. (3): ``x' = v cos psi``, ``y' = v sin psi``, ``psi' = r``.

For inputs ``(v, r)`` held constant over a step ``dt`` the motion is an exact circular arc (a straight
line when ``r == 0``), so the step is integrated in closed form rather than with Euler.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

#: Below this ``|r dt|`` (rad) the arc formulas switch to their series expansion (no 0/0).
SMALL_TURN = 1e-6
TWO_PI = 2.0 * math.pi


def mod_two_pi(x):
    """``x mod 2 pi`` in ``[0, 2 pi)``, NumPy's ``np.mod`` (a float or an array)."""
    return np.mod(x, TWO_PI)


@overload(mod_two_pi, jit_options={"cache": True})
def _compiled_mod_two_pi(x):
    """Inside kernels, a float's :func:`mod_two_pi` skips the ``fmod`` call where ``|x| < 4 pi``
    (angles near the wrap; a tenth of a step's time went into that call): there ``fmod`` is ``x``
    or ``x - 2 pi``, exactly (Sterbenz), and NumPy adds ``2 pi`` to a negative remainder, so the
    result is ``np.mod``'s to the last bit (``tests/test_unicycle.py``)."""
    if isinstance(x, types.Float):

        def float_mod(x):
            if 0.0 < x < TWO_PI:
                return x
            if TWO_PI <= x < 2.0 * TWO_PI:
                return x - TWO_PI
            if -TWO_PI < x < 0.0:
                return x + TWO_PI
            return np.mod(x, TWO_PI)

        return float_mod
    return lambda x: np.mod(x, TWO_PI)


@njit(cache=True)
def wrap_angle(angle):
    """Wrap an angle (a float or an array, rad) to (-pi, pi]: ``pi - ((pi - a) mod 2 pi)``."""
    return np.pi - mod_two_pi(np.pi - angle)


def wrap_angle_in_place(a: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle` of a float64 array, written into it; returns it."""
    a[...] = wrap_angle(a)
    return a


@njit(cache=True)
def arc_step(x: float, y: float, psi: float, v: float, r: float, dt: float):
    """Exact solution of Eq. (3) after ``dt`` seconds with constant speed ``v`` and yaw rate ``r``.

    Scalars in SI units (m, rad, m/s, rad/s, s). Returns ``(x, y, psi)`` with ``psi`` unwrapped
    (``psi + r dt``). With ``h = r dt``, ``dx = v (sin(psi + h) - sin psi) / r`` and
    ``dy = v (cos psi - cos(psi + h)) / r``, written as ``v dt [cos(psi + h/2), sin(psi + h/2)] S``
    with ``S = sin(h/2) / (h/2)``, so that ``r -> 0`` is the straight line (series below
    :data:`SMALL_TURN`).
    """
    half = 0.5 * r * dt
    if abs(half) < SMALL_TURN:
        scale = 1.0 - half * half / 6.0
    else:
        scale = math.sin(half) / half
    chord = v * dt * scale
    mid = psi + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), psi + 2.0 * half
