"""Out-of-frame events, Eq. (33): the image processing loses a target it could see (``s = 0``).

Sec. IV's signal loses the target for 10% of every 2 s (:class:`PeriodicDropout`); the benchmark
adds per-frame Bernoulli losses (:class:`BernoulliDropout`) and bursty losses from a two-state Markov
chain (:class:`MarkovDropout`), built by name with :func:`make_dropout`. Each model is independent per
obstacle and advances once per camera frame, consuming exactly one uniform number per obstacle and
frame (:meth:`~DropoutModel.advance`), so the camera's random stream does not depend on the model.
The natural losses (out of range, out of the field of view, occluded) are the camera's
(:mod:`vision_avoid_env.camera`).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

DROPOUT_KINDS = ("none", "periodic", "bernoulli", "markov")


class DropoutModel(Protocol):
    """Interface of the out-of-frame models (Eq. 33): a boolean ``lost`` per obstacle and frame."""

    dt: float

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Start a new episode with ``n`` obstacles (random initial phase or state)."""

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Advance one frame; return ``lost``, bool of shape (n,)."""

    def advance(self, u: np.ndarray) -> np.ndarray:
        """Advance one frame using the frame's ``n`` uniforms ``u``; return ``lost`` (not to be
        written to)."""


def periodic_phase(offset, frame, frames_per_period: int):
    """:class:`PeriodicDropout`'s phase ``(frame + offset) mod P`` (integers): lost while ``< m``."""
    return (offset + frame) % frames_per_period


def markov_step(lost, u, p_recover: float, p_lose: float):
    """:class:`MarkovDropout`'s transition: a lost target recovers when ``u < p_recover``, a tracked
    one is lost when ``u < p_lose``; returns the new ``lost`` state."""
    return np.where(lost, u >= p_recover, u < p_lose)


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

    def advance(self, u: np.ndarray) -> np.ndarray:
        """Return ``lost``: all False (ignores ``u``)."""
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
        self.reset(np.random.default_rng(0), 0)

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Draw the phase of each of ``n`` obstacles (``n`` integers)."""
        self._offset = rng.integers(0, self.frames_per_period, size=n)
        self._k = 0
        # One period of the pattern, row k = frame k (read-only: advance() returns its rows).
        frames = np.arange(self.frames_per_period)[:, None]
        phase = periodic_phase(self._offset, frames, self.frames_per_period)
        self._pattern = phase < self.lost_frames_per_period
        self._pattern.setflags(write=False)

    @property
    def offset(self) -> np.ndarray:
        """Phase of each obstacle in frames, ``k_i`` (copy)."""
        return self._offset.copy()

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Return ``lost`` for the current frame and advance (draws nothing)."""
        return self.advance(None).copy()

    def advance(self, u: np.ndarray | None) -> np.ndarray:
        """Return ``lost`` for the current frame (read-only) and advance (ignores ``u``)."""
        lost = self._pattern[self._k]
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
        return self.advance(rng.random(self._n))

    def advance(self, u: np.ndarray) -> np.ndarray:
        """Return ``lost = u < p`` for the frame's ``n`` uniforms ``u``."""
        return u < self.p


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

    @property
    def lost(self) -> np.ndarray:
        """Current state of each chain (copy)."""
        return self._lost.copy()

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Advance every chain one frame and return the new ``lost`` state (``n`` uniforms)."""
        return self.advance(rng.random(self._lost.shape[0])).copy()

    def advance(self, u: np.ndarray) -> np.ndarray:
        """Advance every chain with the frame's ``n`` uniforms ``u``; return the state (read-only
        use)."""
        self._lost = markov_step(self._lost, u, self.p_recover, self.p_lose)
        return self._lost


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
