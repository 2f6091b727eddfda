"""Monocular camera: bearing and subtended angle of obstacles (Eq. 14), noise, Eq. (33) drop-outs.

The camera is the environment's only sensor. Per frame it turns the true robot pose and the obstacle
field into what the image processing of a calibrated pinhole camera gives (Sec. III): for each
obstacle the bearing ``beta`` and the subtended angle ``alpha``, corrupted by measurement noise and
interrupted by out-of-frame events (``s = 0`` in Eq. 33). It never gives range or size.

Pieces, each usable on its own:

- :func:`true_angles`: Eq. (14), ``beta = wrap(psi - lambda)``, ``alpha = 2 atan(L / z)`` ("paper"
  geometry) or the exact tangent-line angle ``2 asin(L / z)`` ("circle").
- :func:`natural_visibility`: sensor range (Eq. 5, ``z <= R_s``), field of view, occlusion by a
  nearer obstacle.
- :func:`apply_noise`: multiplicative noise (Sec. IV "1% uniform").
- Drop-out models (image processing loses a visible target): :class:`PeriodicDropout` (Sec. IV: 10%
  of every 2 s), :class:`BernoulliDropout`, :class:`MarkovDropout`, :class:`NoDropout`, built by
  :func:`make_dropout`.
- :class:`TrackSlots`: a fixed number of track slots so an agent can associate measurements over
  time without being told which obstacle is which.
- :class:`Camera` wires them; :func:`frame_to_array` packs a frame into the ``(n_slots, 5)``
  observation with columns :data:`CAMERA_COLUMNS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.special import ndtri

from vision_avoid_env.unicycle import wrap_angle

#: Reason codes, one per obstacle and frame (priority: out of range, out of FOV, occluded).
VISIBLE = 0
OUT_OF_RANGE = 1
OUT_OF_FOV = 2
OCCLUDED = 3
#: Naturally visible but lost by the image processing (drop-out model, ``s = 0`` in Eq. 33).
DROPPED = 4

GEOMETRIES = ("paper", "circle")
NOISE_MODELS = ("none", "uniform", "gaussian")
DROPOUT_KINDS = ("none", "periodic", "bernoulli", "markov")
#: Column order of :func:`frame_to_array` (the env observation ``camera``).
CAMERA_COLUMNS = ("s", "alpha", "beta", "time_since_seen", "track_age")

#: Slack (s) when comparing accumulated frame times with a timeout.
_TIME_SLACK = 1e-9
#: Half the spacing of ``Generator.random`` outputs: shifts them to the open interval (0, 1).
_HALF_ULP = 2.0**-54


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
    zx = centres[:, 0] - x
    zy = centres[:, 1] - y
    z = np.hypot(zx, zy)
    beta = wrap_angle(psi - np.arctan2(zy, zx))
    if geometry == "paper":
        alpha = 2.0 * np.arctan2(radii, z)
    elif geometry == "circle":
        alpha = 2.0 * np.arcsin(radii / np.maximum(z, radii))
    else:
        raise ValueError(f"unknown camera geometry {geometry!r}; expected one of {GEOMETRIES}")
    return alpha, beta, z


def natural_visibility(beta, z, radii, sensor_range: float, fov: float, occlusion: bool):
    """Which obstacles the camera could see this frame, before image-processing drop-outs.

    Parameters
    ----------
    beta, z, radii : ndarray, shape (n,)
        Bearing (rad, wrapped to (-pi, pi]), centre distance (m) and radius (m) of each obstacle.
    sensor_range : float
        ``R_s`` (m); in range means ``z <= R_s`` (centre distance, as in Eq. 5).
    fov : float
        Full horizontal field of view (rad), in (0, 2 pi]; in view means ``|beta| <= fov / 2``,
        so ``2 pi`` is omnidirectional.
    occlusion : bool
        If true, obstacle ``j`` is occluded when a nearer obstacle ``k`` (``z_k < z_j``) that is in
        range and in view covers the direction of ``j``'s centre:
        ``|wrap(lambda_j - lambda_k)| < asin(min(L_k / z_k, 1))`` (the exact circle half-angle,
        whatever the camera geometry). ``lambda_j - lambda_k = beta_k - beta_j``.

    Returns
    -------
    visible : ndarray of bool, shape (n,)
    reason : ndarray of int8, shape (n,)
        :data:`VISIBLE`, :data:`OUT_OF_RANGE`, :data:`OUT_OF_FOV` or :data:`OCCLUDED`, the first
        that applies in that order.
    """
    in_range = z <= sensor_range
    reason = (~in_range).view(np.int8)  # OUT_OF_RANGE = 1 where out of range, else VISIBLE = 0
    if fov >= 2.0 * math.pi:
        candidate = in_range
    else:
        in_fov = np.abs(beta) <= 0.5 * fov
        candidate = in_range & in_fov
        reason[in_range & ~in_fov] = OUT_OF_FOV
    if occlusion:
        index = np.flatnonzero(candidate)
        if index.shape[0] > 1:  # only obstacles in range and view occlude or are occluded
            b, zc, ratio = beta[index], z[index], radii[index] / np.maximum(z[index], radii[index])
            # |wrap(d)| < asin(ratio) <=> cos d > cos(asin(ratio)) = sqrt(1 - ratio^2), with
            # d = lambda_j - lambda_k = beta_k - beta_j; entry [j, k] asks "does k cover j".
            cos_sep = np.cos(b[:, None] - b)
            covers = (cos_sep > np.sqrt(1.0 - ratio * ratio)) & (zc < zc[:, None])
            reason[index[covers.any(axis=1)]] = OCCLUDED
    return reason == VISIBLE, reason


def apply_noise(alpha, beta, rng: np.random.Generator, model: str, level: float):
    """Measured angles: multiplicative noise (Sec. IV), then ``alpha`` clipped and ``beta`` wrapped.

    Parameters
    ----------
    alpha, beta : ndarray, shape (n,)
        True subtended angle and bearing (rad).
    rng : numpy.random.Generator
        Source of the noise. Every model, ``"none"`` included, draws exactly ``2 n`` uniform numbers
        in one call (row 0 for alpha, row 1 for beta), so the random stream that follows (the
        drop-out model) is the same whichever noise model is chosen.
    model : {"none", "uniform", "gaussian"}
        ``"uniform"``: ``m (1 + U(-level, level))`` (Sec. IV's "1% uniform" is ``level = 0.01``);
        ``"gaussian"``: ``m (1 + N(0, level^2))`` (standard deviation ``level``), independently for
        alpha and beta.
    level : float
        Relative noise level (dimensionless).

    Returns
    -------
    alpha_m, beta_m : ndarray, shape (n,)
        ``alpha_m`` clipped to [0, pi], ``beta_m`` wrapped to (-pi, pi].
    """
    # Uniforms on [0, 1) shifted by half their spacing: open interval (0, 1), symmetric about 1/2.
    factor = rng.random((2, alpha.shape[0]))
    if model == "uniform":  # 1 + level (2 (u + h) - 1), in two in-place operations
        factor *= 2.0 * level
        factor += 1.0 - level + 2.0 * level * _HALF_ULP
    elif model == "gaussian":
        factor += _HALF_ULP
        factor = ndtri(factor)
        factor *= level
        factor += 1.0
    elif model == "none":
        return alpha.copy(), beta.copy()
    else:
        raise ValueError(f"unknown noise model {model!r}; expected one of {NOISE_MODELS}")
    alpha_m = alpha * factor[0]
    np.minimum(alpha_m, math.pi, out=alpha_m)
    np.maximum(alpha_m, 0.0, out=alpha_m)
    return alpha_m, wrap_angle(beta * factor[1])


class DropoutModel(Protocol):
    """Interface of the out-of-frame models (Eq. 33): a boolean ``lost`` per obstacle and frame."""

    dt: float

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Start a new episode with ``n`` obstacles (random initial phase or state)."""

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Advance one frame; return ``lost``, bool of shape (n,)."""


def _check_dt(dt: float) -> float:
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"frame period dt must be a positive finite number of seconds, got {dt!r}")
    return float(dt)


def _check_probability(name: str, value: float) -> float:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
    return float(value)


class NoDropout:
    """The image processing never loses a visible target (``s = 1`` whenever visible)."""

    def __init__(self, dt: float):
        self.dt = _check_dt(dt)
        self._n = 0

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Start an episode with ``n`` obstacles (draws nothing)."""
        self._n = n

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Return ``lost``: all False."""
        return np.zeros(self._n, dtype=bool)


class PeriodicDropout:
    """Target lost for a fixed fraction of every period (Sec. IV: 10% of every 2 s interval).

    Obstacle ``i`` is lost at frame ``k`` (counted from reset) when
    ``((k dt + phase_i) mod period) < fraction * period``, with a random phase per obstacle drawn at
    reset. In frames: with ``P = round(period / dt)`` frames per period and
    ``m = round(fraction * P)`` lost frames, obstacle ``i`` is lost when
    ``(k + k_i) mod P < m``, ``k_i`` uniform on ``{0, ..., P - 1}`` (the phase ``k_i dt``). Exactly
    ``m`` of every ``P`` consecutive frames are lost, in one burst. The effective period is ``P dt``
    (equal to ``period`` when it is a multiple of ``dt``).
    """

    def __init__(self, dt: float, period: float = 2.0, fraction: float = 0.1):
        self.dt = _check_dt(dt)
        if not period >= dt:
            raise ValueError(f"period must be at least one frame (dt = {dt} s), got {period!r}")
        _check_probability("fraction", fraction)
        self.frames_per_period = round(period / self.dt)
        self.lost_frames_per_period = round(fraction * self.frames_per_period)
        self._offset = np.zeros(0, dtype=np.int64)
        self._k = 0

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Draw the phase of each of ``n`` obstacles (``n`` integers)."""
        self._offset = rng.integers(0, self.frames_per_period, size=n)
        self._k = 0

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Return ``lost`` for the current frame and advance (draws nothing)."""
        lost = (self._offset + self._k) % self.frames_per_period < self.lost_frames_per_period
        self._k = (self._k + 1) % self.frames_per_period
        return lost


class BernoulliDropout:
    """Target lost independently with probability ``p`` in every frame."""

    def __init__(self, dt: float, p: float = 0.1):
        self.dt = _check_dt(dt)
        self.p = _check_probability("p", p)
        self._n = 0

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Start an episode with ``n`` obstacles (draws nothing)."""
        self._n = n

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Return ``lost`` (draws ``n`` uniforms)."""
        return rng.random(self._n) < self.p


class MarkovDropout:
    """Bursty target loss: a two-state (tracking / lost) Markov chain per obstacle and frame.

    ``p_recover = dt / mean_burst`` makes lost bursts geometric with mean ``mean_burst`` seconds;
    ``p_lose = p_recover f / (1 - f)`` makes the stationary lost fraction
    ``p_lose / (p_lose + p_recover)`` equal to ``f = loss_fraction``. The initial state is drawn
    from the stationary distribution, so the lost fraction is ``f`` at every frame.
    """

    def __init__(self, dt: float, loss_fraction: float = 0.3, mean_burst: float = 0.5):
        self.dt = _check_dt(dt)
        if not 0.0 <= loss_fraction < 1.0:
            raise ValueError(f"loss_fraction must be in [0, 1), got {loss_fraction!r}")
        if not mean_burst > 0.0:
            raise ValueError(f"mean_burst must be positive (s), got {mean_burst!r}")
        self.loss_fraction = float(loss_fraction)
        self.mean_burst = float(mean_burst)
        self.p_recover = _check_probability("p_recover = dt / mean_burst", self.dt / mean_burst)
        self.p_lose = self.p_recover * loss_fraction / (1.0 - loss_fraction)
        if self.p_lose > 1.0:
            raise ValueError(
                f"loss_fraction {loss_fraction} with mean_burst {mean_burst} s needs "
                f"p_lose = {self.p_lose:.3g} > 1; lower loss_fraction or raise mean_burst"
            )
        self._lost = np.zeros(0, dtype=bool)

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Draw each of ``n`` chains' state from the stationary distribution (``n`` uniforms)."""
        self._lost = rng.random(n) < self.loss_fraction

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Advance every chain one frame and return the new ``lost`` state (``n`` uniforms)."""
        u = rng.random(self._lost.shape[0])
        self._lost = np.where(self._lost, u >= self.p_recover, u < self.p_lose)
        return self._lost.copy()


_DROPOUTS = {
    "none": NoDropout,
    "periodic": PeriodicDropout,
    "bernoulli": BernoulliDropout,
    "markov": MarkovDropout,
}


def make_dropout(kind: str, dt: float, **params) -> DropoutModel:
    """Build a drop-out model by name: ``"none"``, ``"periodic"``, ``"bernoulli"``, ``"markov"``.

    ``params`` are the model's keyword arguments (e.g. ``period``, ``fraction`` for "periodic").
    """
    try:
        cls = _DROPOUTS[kind]
    except KeyError:
        allowed = ", ".join(DROPOUT_KINDS)
        raise ValueError(f"unknown dropout kind {kind!r}; expected one of: {allowed}") from None
    try:
        return cls(dt, **params)
    except TypeError as err:
        raise ValueError(f"bad parameters for dropout {kind!r}: {err}") from None


class TrackSlots:
    """Fixed track slots, so an agent can associate measurements over time without obstacle ids.

    An obstacle gets the lowest free slot on the first frame it is detected (naturally visible and
    not dropped) and keeps it while bound; the slot is released when its obstacle has not been
    detected for more than ``timeout`` seconds, after which the obstacle can get a new slot. When
    all slots are busy a newly detected obstacle is not tracked (lower obstacle index first); it is
    bound on a later frame where it is detected and a slot is free.

    Per slot it keeps ``time_since_seen`` (s; 0 on a frame where its obstacle is detected, growing
    by ``dt`` otherwise, ``max_time_since_seen`` for a free slot, always clipped to that cap) and
    ``track_age`` (s since the slot was bound; 0 on the binding frame and for free slots).
    """

    def __init__(self, n_slots: int, timeout: float, max_time_since_seen: float = 10.0):
        if int(n_slots) != n_slots or n_slots < 1:
            raise ValueError(f"n_slots must be a positive integer, got {n_slots!r}")
        if not 0.0 <= timeout < max_time_since_seen:
            raise ValueError(
                f"track timeout must be in [0, max_time_since_seen = {max_time_since_seen}) s, "
                f"got {timeout!r}"
            )
        self.n_slots = int(n_slots)
        self.timeout = float(timeout)
        self.max_time_since_seen = float(max_time_since_seen)
        # 1 ns of slack: a sum of k frames of dt that equals the timeout in exact arithmetic
        # (20 x 0.05 s = 1.0000000000000002 s) must not release the slot a frame early.
        self._release_after = self.timeout + _TIME_SLACK
        self.reset(0)

    def reset(self, n_obstacles: int) -> None:
        """Free every slot for an episode with ``n_obstacles`` obstacles."""
        self._slot_obstacle = np.full(self.n_slots, -1, dtype=np.intp)
        self._obstacle_slot = np.full(n_obstacles, -1, dtype=np.intp)
        # One extra False entry: indexing with a free slot's -1 reads "not detected".
        self._detected = np.zeros(n_obstacles + 1, dtype=bool)
        self._time_since_seen = np.full(self.n_slots, self.max_time_since_seen)
        self._track_age = np.zeros(self.n_slots)

    @property
    def time_since_seen(self) -> np.ndarray:
        """Seconds since each slot's obstacle was last detected (cap for free slots), copy."""
        return self._time_since_seen.copy()

    @property
    def track_age(self) -> np.ndarray:
        """Seconds since each slot was bound (0 for free slots), copy."""
        return self._track_age.copy()

    def update(self, detected: np.ndarray, dt: float) -> np.ndarray:
        """Advance one frame of ``dt`` seconds given ``detected`` (bool per obstacle).

        Returns
        -------
        slot_obstacle : ndarray of int, shape (n_slots,)
            Obstacle index bound to each slot, -1 for a free slot.
        """
        n = self._obstacle_slot.shape[0]
        if detected.shape != (n,):
            raise ValueError(f"detected must have shape ({n},), got {detected.shape}")
        self._detected[:n] = detected
        obs = self._slot_obstacle
        free = obs < 0
        tss = self._time_since_seen
        tss += dt
        tss[self._detected[obs]] = 0.0
        np.minimum(tss, self.max_time_since_seen, out=tss)
        age = self._track_age
        age += dt
        age[free] = 0.0
        expired = tss > self._release_after
        expired &= ~free
        if expired.any():
            self._obstacle_slot[obs[expired]] = -1
            obs[expired] = -1
            tss[expired] = self.max_time_since_seen
            age[expired] = 0.0
        new = detected & (self._obstacle_slot < 0)
        if new.any():
            # zip stops at the shorter list: obstacles beyond the free slots stay untracked.
            for obstacle, slot in zip(np.flatnonzero(new), np.flatnonzero(obs < 0), strict=False):
                obs[slot] = obstacle
                self._obstacle_slot[obstacle] = slot
                tss[slot] = 0.0
                age[slot] = 0.0
        return obs.copy()


@dataclass(slots=True)
class CameraFrame:
    """One camera frame.

    Per-slot arrays (shape ``(n_slots,)``) are what an agent may see; per-obstacle arrays (shape
    ``(n,)``) are privileged ground truth for evaluation and oracles.

    Attributes
    ----------
    s : float 0/1 per slot, Eq. (33): 1 when the slot's obstacle is detected this frame.
    alpha, beta : measured subtended angle and bearing per slot (rad), 0 where ``s == 0``.
    time_since_seen, track_age : per slot (s), see :class:`TrackSlots`.
    slot_obstacle : obstacle index per slot, -1 for a free slot (privileged: it names obstacles).
    alpha_true, beta_true, z_true : noise-free Eq. (14) angles and range per obstacle.
    reason : int8 per obstacle: :data:`VISIBLE`, :data:`OUT_OF_RANGE`, :data:`OUT_OF_FOV`,
        :data:`OCCLUDED` or :data:`DROPPED`.
    detected : bool per obstacle: naturally visible and not dropped.
    """

    s: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    time_since_seen: np.ndarray
    track_age: np.ndarray
    slot_obstacle: np.ndarray
    alpha_true: np.ndarray
    beta_true: np.ndarray
    z_true: np.ndarray
    reason: np.ndarray
    detected: np.ndarray


def frame_to_array(frame: CameraFrame) -> np.ndarray:
    """Pack a frame's per-slot fields into a fresh ``(n_slots, 5)`` float32 array.

    Columns are :data:`CAMERA_COLUMNS`: ``[s, alpha, beta, time_since_seen, track_age]``.
    """
    out = np.empty((frame.s.shape[0], 5), dtype=np.float32)
    out[:, 0] = frame.s
    out[:, 1] = frame.alpha
    out[:, 2] = frame.beta
    out[:, 3] = frame.time_since_seen
    out[:, 4] = frame.track_age
    return out


class Camera:
    """Monocular camera sensor: Eq. (14) angles, visibility, noise, drop-outs (Eq. 33), track slots.

    Each :meth:`frame` computes the true angles of every obstacle, decides natural visibility
    (range, field of view, occlusion), draws the noise for every obstacle (``2 n`` numbers, visible
    or not) and steps the drop-out model (always), so a seed gives the same frames whatever the
    robot sees. The frame period is the drop-out model's ``dt``.

    Parameters
    ----------
    dropout : DropoutModel
        Out-of-frame model (see :func:`make_dropout`); its ``dt`` is the camera's frame period.
    geometry : {"paper", "circle"}
        Subtended-angle model, see :func:`true_angles`.
    sensor_range : float
        ``R_s`` (m).
    fov : float
        Full field of view (rad) in (0, 2 pi].
    occlusion : bool
        Whether nearer obstacles hide farther ones.
    noise_model : {"none", "uniform", "gaussian"}
        See :func:`apply_noise`.
    noise_level : float
        Relative noise level (0.01 is Sec. IV's 1%).
    n_slots : int
        Number of track slots.
    track_timeout : float
        Seconds without detection after which a slot is released.
    max_time_since_seen : float
        Cap (s) of ``time_since_seen``.
    """

    def __init__(
        self,
        *,
        dropout: DropoutModel,
        geometry: str = "paper",
        sensor_range: float = 5.0,
        fov: float = 2.0 * math.pi,
        occlusion: bool = True,
        noise_model: str = "uniform",
        noise_level: float = 0.01,
        n_slots: int = 8,
        track_timeout: float = 1.0,
        max_time_since_seen: float = 10.0,
    ):
        if geometry not in GEOMETRIES:
            raise ValueError(f"unknown camera geometry {geometry!r}; expected one of {GEOMETRIES}")
        if not (math.isfinite(sensor_range) and sensor_range > 0.0):
            raise ValueError(f"sensor_range must be positive and finite (m), got {sensor_range!r}")
        if not 0.0 < fov <= 2.0 * math.pi:
            raise ValueError(f"fov must be in (0, 2 pi] rad, got {fov!r}")
        if noise_model not in NOISE_MODELS:
            raise ValueError(f"unknown noise model {noise_model!r}; expected one of {NOISE_MODELS}")
        if not (math.isfinite(noise_level) and noise_level >= 0.0):
            raise ValueError(f"noise_level must be non-negative and finite, got {noise_level!r}")
        self.dropout = dropout
        self.dt = _check_dt(dropout.dt)
        self.geometry = geometry
        self.sensor_range = float(sensor_range)
        self.fov = float(fov)
        self.occlusion = bool(occlusion)
        self.noise_model = noise_model
        self.noise_level = float(noise_level)
        self.slots = TrackSlots(n_slots, track_timeout, max_time_since_seen)
        self.n_slots = self.slots.n_slots
        self.reset(np.random.default_rng(0), np.zeros((0, 2)), np.zeros(0))

    def reset(self, rng: np.random.Generator, centres, radii) -> None:
        """Start an episode with obstacles ``centres`` (n, 2) and ``radii`` (n,), in metres."""
        centres = np.array(centres, dtype=float)
        if centres.size == 0:
            centres = centres.reshape(0, 2)
        radii = np.array(radii, dtype=float)
        if centres.ndim != 2 or centres.shape[1] != 2:
            raise ValueError(f"centres must have shape (n, 2), got {centres.shape}")
        if radii.shape != (centres.shape[0],):
            raise ValueError(f"radii must have shape ({centres.shape[0]},), got {radii.shape}")
        if not (np.all(np.isfinite(centres)) and np.all(np.isfinite(radii)) and np.all(radii > 0)):
            raise ValueError("obstacle centres must be finite and radii positive and finite")
        n = radii.shape[0]
        self._centres = centres
        self._radii = radii
        # Row 0 detected, row 1 alpha_m, row 2 beta_m; the extra last column stays 0 so that a
        # free slot (obstacle -1) gathers s = alpha = beta = 0.
        self._gather = np.zeros((3, n + 1))
        self.dropout.reset(rng, n)
        self.slots.reset(n)

    def frame(self, x: float, y: float, psi: float, rng: np.random.Generator) -> CameraFrame:
        """Take one frame from robot pose ``(x, y, psi)``; advances drop-outs and track slots."""
        alpha, beta, z = true_angles(x, y, psi, self._centres, self._radii, self.geometry)
        visible, reason = natural_visibility(
            beta, z, self._radii, self.sensor_range, self.fov, self.occlusion
        )
        alpha_m, beta_m = apply_noise(alpha, beta, rng, self.noise_model, self.noise_level)
        dropped = visible & self.dropout.step(rng)
        detected = visible ^ dropped
        reason[dropped] = DROPPED
        slot_obstacle = self.slots.update(detected, self.dt)
        n = alpha.shape[0]
        gather = self._gather
        gather[0, :n] = detected
        gather[1, :n] = alpha_m
        gather[2, :n] = beta_m
        gather[1:, :n] *= gather[0, :n]
        per_slot = gather[:, slot_obstacle]
        return CameraFrame(
            s=per_slot[0],
            alpha=per_slot[1],
            beta=per_slot[2],
            time_since_seen=self.slots.time_since_seen,
            track_age=self.slots.track_age,
            slot_obstacle=slot_obstacle,
            alpha_true=alpha,
            beta_true=beta,
            z_true=z,
            reason=reason,
            detected=detected,
        )
