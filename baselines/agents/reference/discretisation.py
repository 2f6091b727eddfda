"""The fast estimator's frame model: its exact zero-order-hold discretisation, Eqs. (21)-(24) over
one camera frame, and the gains that follow from it (re-acquisition, hold bias).

The camera delivers one measurement per frame of ``dt`` seconds; it is held over the frame. With
``A_m``, ``P`` diagonal, each axis is then a linear system in ``(x_tilde, omega_hat, omega_e)``
with constant forcing ``phi``, solved exactly by a zero-order-hold transition matrix
(:func:`zoh_transition`, one ``expm`` per ``(gains, dt)`` and tracking mode ``s``; :func:`zoh_axis`
applies it to one axis in Python floats). Forward Euler is unusable here: the error loop is an
oscillator of ``sqrt(Gamma p)`` = 38.7 rad/s with damping ratio 0.065 for the paper's gains
(docs/conventions.md, section 2). Re-acquisition after a drop-out uses the held-measurement form of
``x_hat(t_i) = x(t_i)`` (:func:`reacquisition_gain`).

Held-measurement bias. With the paper's gains at 20 Hz the frame is long compared with the error
loop (``38.7 rad/s x 0.05 s = 1.9 rad``), and ``omega_e`` sampled at the frame ends settles at
0.966 of a constant ``omega`` (3.5% low, so ``L_hat`` 3.6% high; :func:`hold_gain`); at 100 Hz the
factor is 0.99994. With :data:`~baselines.agents.reference.estimator.CAMERA_20HZ_GAINS`
(``Gamma = 500``, loop 10 rad/s) it is 0.998 at 20 Hz. The hold also treats the known input
``phi = [0, r]`` as if the measurement jumped by ``r dt`` at each frame start, a bias that grows
with the yaw rate. The known-input frame model of
:class:`~baselines.agents.reference.estimator.FastEstimator` (``known_input``) removes both: the
measurement is held plus the robot's own yaw rate over the frame, so ``phi`` leaves the error loop,
and Eq. (25) divides ``|omega_e|`` by :func:`hold_gain`.

:mod:`baselines.agents.reference.estimator` steps its estimators with these.
"""

from __future__ import annotations

import functools
import math
from typing import Protocol

import numpy as np
from scipy.linalg import expm


class FrameGains(Protocol):
    """What the frame model reads of the estimator's gains
    (:class:`~baselines.agents.reference.estimator.EstimatorGains` has it; hashable, for the
    cache): ``a_m`` of ``A_m`` and ``p`` of ``P`` (Eq. 21), ``gamma`` (Eq. 22), ``c`` of the
    low-pass filter (Eq. 24). A protocol rather than an import, so that the estimator imports
    this module and not the other way round."""

    a_m: float
    gamma: float
    c: float
    p: float


@functools.lru_cache(maxsize=32)
def zoh_transition(gains: FrameGains, dt: float) -> np.ndarray:
    """Exact one-frame transition of one axis of Eqs. (21)-(24), for ``s = 0`` and ``s = 1``.

    Per axis the state is ``w = [x_tilde, omega_hat, omega_e, phi]`` (``phi`` constant over the
    frame; with ``s = 0`` the first entry is ``x_hat`` itself, the predictor running open loop):

    - ``s = 1``: ``x_tilde' = a_m x_tilde + omega_hat + phi``, ``omega_hat' = -Gamma p x_tilde``,
      ``omega_e' = c (omega_hat - omega_e)`` (measurement held, so ``x_tilde' = x_hat'``);
    - ``s = 0`` (Eqs. 34-35): ``x_hat' = omega_hat + phi``, ``omega_hat' = 0``, filter unchanged.

    Returns
    -------
    ndarray, shape (2, 4, 4)
        ``[E0^T, E1^T]`` with ``E_s = expm(A_s dt)``, transposed so that a stack of row states
        advances as ``w @ E_s^T``. Projection inactive (it is applied after the step).
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"frame period dt must be a positive finite number of seconds, got {dt!r}")
    out = np.empty((2, 4, 4))
    for s in (0, 1):
        a = np.zeros((4, 4))
        a[0, 0] = s * gains.a_m
        a[0, 1] = 1.0
        a[0, 3] = 1.0
        a[1, 0] = -s * gains.gamma * gains.p
        a[2, 1] = gains.c
        a[2, 2] = -gains.c
        out[s] = expm(a * dt).T
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=32)
def reacquisition_gain(gains: FrameGains, dt: float) -> float:
    """``kappa`` of the re-acquisition rule ``x_hat = x + kappa (omega_hat + phi) dt``.

    The note under Eq. (34) sets ``x_hat(t_i) = x(t_i)`` on re-acquisition: restart the closed
    loop with no output error. With the measurement held over a frame the loop has no rest point
    but a periodic orbit: for a constant ``omega`` the frame-start state ``(x_tilde, omega_hat +
    phi)`` is proportional to ``(kappa dt, 1)`` (``x_tilde`` jumps by ``-(omega + phi) dt`` at
    each frame start, the orbit is linear in it and depends on ``omega_hat`` and ``phi`` only
    through ``u = omega_hat + phi``, since ``x_tilde' = a_m x_tilde + u``, ``u' = -Gamma p
    x_tilde``). Re-entering with ``x_tilde = kappa (omega_hat + phi) dt`` for the held
    ``omega_hat`` puts the loop back on that orbit, so a correct held ``omega_hat`` causes no
    transient. ``kappa -> -1/2`` (match the held measurement at mid-frame) as ``dt -> 0``; it is
    -0.786 for the paper's gains at 20 Hz. Plain ``x_hat = x`` there kicks ``omega_hat`` by about
    ``-Gamma p dt^2 / 2 = -1.9`` times itself (seen: ``L_hat`` 1.04 -> 5.3 for one obstacle).
    """
    e = zoh_transition(gains, dt)[1].T[:3, :3]  # column form on [x_tilde, omega_hat, omega_e]
    jump = np.array([dt, 0.0, 0.0])  # omega = 1, phi = 0
    end = np.linalg.solve(np.eye(3) - e, -e @ jump)  # periodic orbit at frame end
    start = end - jump
    return float(start[0] / (start[1] * dt))


@functools.lru_cache(maxsize=32)
def hold_gain(gains: FrameGains, dt: float) -> float:
    """``omega_e`` at the frame ends over ``omega`` on the held-measurement orbit of a constant
    ``omega`` (``phi = 0``): the factor by which the zero-order hold biases Eq. (25)'s numerator.

    The periodic orbit is the one of :func:`reacquisition_gain` (``x_tilde`` jumps by ``-omega dt``
    at each frame start). 0.966 for the paper's gains at 20 Hz, 0.998 for
    :data:`~baselines.agents.reference.estimator.CAMERA_20HZ_GAINS`, ``-> 1`` as ``dt -> 0``.
    """
    e = zoh_transition(gains, dt)[1].T[:3, :3]
    jump = np.array([dt, 0.0, 0.0])
    end = np.linalg.solve(np.eye(3) - e, -e @ jump)
    return float(end[2])


def zoh_axis(rows, x: float, omega_hat: float, omega_e: float, phi: float):
    """One axis over one frame, ``E_s [x, omega_hat, omega_e, phi]`` (:func:`zoh_transition`), for
    the three entries that evolve; ``rows`` are the first three rows of ``E_s``."""
    (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = rows
    return (
        a0 * x + a1 * omega_hat + a2 * omega_e + a3 * phi,
        b0 * x + b1 * omega_hat + b2 * omega_e + b3 * phi,
        c0 * x + c1 * omega_hat + c2 * omega_e + c3 * phi,
    )
