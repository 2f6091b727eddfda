"""The camera frame of one episode: Eq. (14) angles, sensor range, field of view, occlusion, noise.

Per obstacle ``j`` with relative position ``z_j = P_j - p`` and range ``z = |z_j|``:

* Eq. (14): bearing ``beta = wrap(psi - lambda)`` (positive for obstacles to the right) and
  subtended angle ``alpha = 2 atan(L / z)`` ("paper" geometry) or the exact tangent-line angle
  ``2 asin(min(L / z, 1))`` ("circle", ``pi`` inside the disc): :func:`eq14`.
* Natural visibility (:func:`visibility`): in range when ``z <= R_s`` (Eq. 5), in view when
  ``|beta| <= fov / 2``; with occlusion on, an obstacle in range and in view is hidden when a
  nearer obstacle ``k`` in range (in view or not: a disc whose centre lies just outside the view
  still covers directions inside it) covers the direction of its centre,
  ``z_j . z_k > z_j z_k sqrt(1 - (L_k / z_k)^2)`` (the circle half-angle ``asin(L_k / z_k)``,
  whatever the geometry). Partial hiding: only the centre direction is tested, so a disc partly
  behind a nearer one stays visible while its centre is uncovered, and is measured whole (its
  full ``alpha``, its centre's ``beta``).
* Measurement (:func:`measure`): ``alpha (1 + e_a)`` clipped to [0, pi], ``beta (1 + e_b)``
  wrapped, with the frame's noise factors ``1 + e``.

Reason codes (:mod:`~vision_avoid_env.core.layout`): ``VISIBLE``, ``OUT_OF_RANGE``,
``OUT_OF_FOV``, ``OCCLUDED`` (the first that applies, in that order), ``DROPPED`` (visible but lost
by the drop-out model, Eq. 33).
"""

from __future__ import annotations

import math

from numba import njit

from .layout import (
    ALPHA,
    BETA,
    CX,
    CY,
    OCCLUDED,
    OUT_OF_FOV,
    OUT_OF_RANGE,
    PSI,
    RADIUS,
    REASON,
    VISIBLE,
    X,
    Y,
    Z,
)
from .unicycle import wrap_angle


@njit(cache=True)
def eq14(zx: float, zy: float, psi: float, radius: float, z: float, geometry: int):
    """Eq. (14) for one obstacle: ``(alpha, beta)`` from its relative position and range.

    ``geometry`` 0: ``alpha = 2 atan(L / z)`` ("paper"); 1: ``2 asin(L / max(z, L))`` ("circle").
    """
    beta = wrap_angle(psi - math.atan2(zy, zx))
    if geometry == 0:
        alpha = math.atan2(radius, z)
    else:
        alpha = math.asin(radius / max(z, radius))
    return alpha + alpha, beta


@njit(cache=True, inline="always")
def true_frames(episodes, pose, n, obstacles, geometry, sensor_range, truth):
    """Range of the first ``n[i]`` obstacles of each episode ``i`` of ``episodes`` into
    ``truth[i]``, and the noise-free Eq. (14) angles of those within ``sensor_range`` (the camera
    sees no other; :func:`angles_of` gives every obstacle's)."""
    for i in episodes:
        x, y, psi = pose[i, X], pose[i, Y], pose[i, PSI]
        for j in range(n[i]):
            zx, zy = obstacles[i, j, CX] - x, obstacles[i, j, CY] - y
            truth[i, Z, j] = z = math.sqrt(zx * zx + zy * zy)
            if z <= sensor_range:
                alpha, beta = eq14(zx, zy, psi, obstacles[i, j, RADIUS], z, geometry)
                truth[i, ALPHA, j], truth[i, BETA, j] = alpha, beta


@njit(cache=True, inline="always")
def visibilities(episodes, pose, n, obstacles, sensor_range, half_fov, occlusion, truth) -> None:
    """Reason code of each of the first ``n[i]`` obstacles of each episode ``i`` of ``episodes``
    (range, field of view, occlusion) into ``truth[i, REASON]``, from the ranges and bearings
    :func:`true_frames` wrote."""
    for i in episodes:
        x, y = pose[i, X], pose[i, Y]
        in_range = 0
        candidates = 0
        for j in range(n[i]):
            if truth[i, Z, j] > sensor_range:
                truth[i, REASON, j] = OUT_OF_RANGE
            else:
                in_range += 1
                if abs(truth[i, BETA, j]) <= half_fov:
                    truth[i, REASON, j] = VISIBLE
                    candidates += 1
                else:
                    truth[i, REASON, j] = OUT_OF_FOV
        if not occlusion or candidates == 0 or in_range < 2:
            continue
        for j in range(n[i]):
            if truth[i, REASON, j] != VISIBLE:
                continue
            zx, zy, z = obstacles[i, j, CX] - x, obstacles[i, j, CY] - y, truth[i, Z, j]
            for k in range(n[i]):
                z_k = truth[i, Z, k]
                if truth[i, REASON, k] == OUT_OF_RANGE or not z_k < z:
                    continue
                radius = obstacles[i, k, RADIUS]
                ratio = radius / max(z_k, radius)
                reach = math.sqrt(1.0 - ratio * ratio) * z_k  # z_k cos(asin(L_k / z_k))
                if zx * (obstacles[i, k, CX] - x) + zy * (obstacles[i, k, CY] - y) > z * reach:
                    truth[i, REASON, j] = OCCLUDED
                    break


@njit(cache=True)
def measure(alpha: float, beta: float, alpha_factor: float, beta_factor: float):
    """Measured angles: ``alpha (1 + e_a)`` clipped to [0, pi] and ``beta (1 + e_b)`` wrapped."""
    alpha_m = max(min(alpha * alpha_factor, math.pi), 0.0)
    return alpha_m, wrap_angle(beta * beta_factor)


@njit(cache=True)
def angles_of(x, y, psi, centres, radii, geometry, out) -> None:
    """:func:`eq14` and the range of every obstacle of ``centres`` (n, 2): rows of ``out`` (3, n)
    are ``alpha``, ``beta``, ``z``."""
    for j in range(radii.shape[0]):
        zx, zy = centres[j, 0] - x, centres[j, 1] - y
        z = math.sqrt(zx * zx + zy * zy)
        out[0, j], out[1, j] = eq14(zx, zy, psi, radii[j], z, geometry)
        out[2, j] = z


@njit(cache=True)
def measure_all(alpha, beta, alpha_factor, beta_factor, out) -> None:
    """:func:`measure` of every entry: rows of ``out`` (2, n) are ``alpha_m`` and ``beta_m``."""
    for j in range(alpha.shape[0]):
        out[0, j], out[1, j] = measure(alpha[j], beta[j], alpha_factor[j], beta_factor[j])
