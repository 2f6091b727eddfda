"""Monocular camera: bearing and subtended angle of obstacles (Eq. 14), noise, Eq. (33) drop-outs.

The camera is the environment's only sensor. Per frame it turns the true robot pose and the obstacle
field into what the image processing of a calibrated pinhole camera gives (Sec. III): for each
obstacle the bearing ``beta`` and the subtended angle ``alpha``, corrupted by measurement noise and
interrupted by out-of-frame events (``s = 0`` in Eq. 33). It never gives range or size.

The frame's rules (Eq. 14, sensor range, field of view, occlusion, measurement) are the core's
(:mod:`vision_avoid_env.core.camera`), and so are its random numbers and the noise model
(:mod:`vision_avoid_env.core.noise`); drop-out models are in :mod:`vision_avoid_env.dropout`,
track slots in :mod:`vision_avoid_env.core.slots`. This module gives them to callers outside the
env (estimator studies, tests) on arrays: :func:`true_angles`, :func:`apply_noise`; and the noise
model, :func:`noise_factors`, which turns uniforms into the multiplicative factors ``1 + e``.

Randomness. A camera frame uses ``3 n`` uniform numbers (``n`` obstacles): two noise factors and one
drop-out number per obstacle (a model that needs no number per frame ignores its row), whatever the
models and whatever is visible, in blocks of :data:`FRAMES_PER_DRAW` frames
(:func:`draw_frame_uniforms`), see :mod:`vision_avoid_env.core`.
"""

from __future__ import annotations

import numpy as np

from .core.camera import angles_of, measure_all
from .core.layout import (
    DROPPED,
    FRAMES_PER_DRAW,
    GEOMETRY_CODES,
    OCCLUDED,
    OUT_OF_FOV,
    OUT_OF_RANGE,
    VISIBLE,
)
from .core.noise import NOISE_CODES, frame_uniforms, noise_factors_into, noise_parameters
from .core.pcg64 import restore, stream_of

__all__ = [
    "CAMERA_COLUMNS",
    "DROPPED",
    "FRAMES_PER_DRAW",
    "GEOMETRIES",
    "NOISE_MODELS",
    "OCCLUDED",
    "OUT_OF_FOV",
    "OUT_OF_RANGE",
    "VISIBLE",
    "apply_noise",
    "draw_frame_uniforms",
    "noise_factors",
    "true_angles",
]

GEOMETRIES = tuple(GEOMETRY_CODES)
NOISE_MODELS = tuple(NOISE_CODES)
#: Columns of the ``camera`` observation, one row per track slot.
CAMERA_COLUMNS = ("s", "alpha", "beta", "time_since_seen", "track_age")


def true_angles(x: float, y: float, psi: float, centres, radii, geometry: str = "paper"):
    """Noise-free subtended angle, bearing and range of every obstacle, Eq. (14).

    Parameters
    ----------
    x, y, psi : float
        Robot pose (m, m, rad).
    centres : ndarray, shape (n, 2)
        Obstacle centres ``P`` (m).
    radii : ndarray, shape (n,)
        Obstacle radii ``L`` (m), positive.
    geometry : {"paper", "circle"}
        ``"paper"``: ``alpha = 2 atan(L / z)`` (Eq. 14, a segment of half-length L seen face on).
        ``"circle"``: ``alpha = 2 asin(min(L / z, 1))``, the exact angle between the two tangent
        lines of the circle (``pi`` inside it).

    Returns
    -------
    alpha, beta, z : ndarray, shape (n,)
        Subtended angle in [0, pi], bearing ``beta = wrap(psi - lambda)`` in (-pi, pi] (an obstacle
        on the robot's left has ``beta < 0``), and centre distance ``z = |P - p|``.
    """
    if geometry not in GEOMETRY_CODES:
        raise ValueError(f"unknown camera geometry {geometry!r}; expected one of {GEOMETRIES}")
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    out = np.empty((3, radii.shape[0]))
    angles_of(float(x), float(y), float(psi), centres, radii, GEOMETRY_CODES[geometry], out)
    return out[0], out[1], out[2]


def noise_factors(u: np.ndarray, model: str, level: float) -> np.ndarray:
    """Turn uniforms ``u`` on [0, 1) into multiplicative noise factors ``1 + e``, in place.

    ``"uniform"``: ``1 + level (2 (u + h) - 1)`` (``h`` half the spacing of the uniforms, so the
    factor is symmetric about 1 on an open interval); ``"gaussian"``: ``1 + level ndtri(u + h)``;
    ``"none"``: ``u`` is left as is (the caller skips the noise); the core's
    :func:`~vision_avoid_env.core.noise.noise_factor`. Returns ``u``.
    """
    code, scale, shift = noise_parameters(model, level)
    flat = np.array(u, dtype=float).reshape(-1)
    noise_factors_into(flat, code, scale, shift)
    u[...] = flat.reshape(u.shape)
    return u


def draw_frame_uniforms(rng: np.random.Generator, n: int, noise_model: str, level: float):
    """The random numbers of :data:`FRAMES_PER_DRAW` frames with ``n`` obstacles, shape (K, 3, n),
    as the env's camera draws them (:func:`~vision_avoid_env.core.noise.frame_uniforms`).

    Row 0 and 1 of each frame are the noise factors of alpha and beta (:func:`noise_factors`), row
    2 the uniforms of the drop-out model: ``3 n K`` numbers of ``rng``, in the order of
    ``rng.random((K, 3, n))``.
    """
    code, scale, shift = noise_parameters(noise_model, level)
    block = np.empty((FRAMES_PER_DRAW, 3, n))
    stream = stream_of(rng)
    for frame in range(FRAMES_PER_DRAW):
        frame_uniforms(stream, n, code, scale, shift, block, frame)
    restore(rng, stream)
    return block


def apply_noise(alpha, beta, rng: np.random.Generator, model: str, level: float):
    """Measured angles: multiplicative noise (Sec. IV), then ``alpha`` clipped and ``beta`` wrapped.

    Parameters
    ----------
    alpha, beta : ndarray, shape (n,)
        True subtended angle and bearing (rad).
    rng : numpy.random.Generator
        Source of the noise. Every model, ``"none"`` included, draws exactly ``2 n`` uniform numbers
        in one call (row 0 for alpha, row 1 for beta).
    model : {"none", "uniform", "gaussian"}
        ``"uniform"``: ``m (1 + U(-level, level))`` (Sec. IV's "1% uniform" is ``level = 0.01``);
        ``"gaussian"``: ``m (1 + N(0, level^2))`` (standard deviation ``level``), independently for
        alpha and beta. See :func:`noise_factors`.
    level : float
        Relative noise level (dimensionless).

    Returns
    -------
    alpha_m, beta_m : ndarray, shape (n,)
        ``alpha_m`` clipped to [0, pi], ``beta_m`` wrapped to (-pi, pi].
    """
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    factor = noise_factors(rng.random((2, alpha.shape[0])), model, level)
    if model == "none":
        return alpha.copy(), beta.copy()
    out = np.empty((2, alpha.shape[0]))
    measure_all(alpha, beta, factor[0], factor[1], out)
    return out[0], out[1]
