"""Out-of-frame models, Eq. (33): the image processing loses a target it could see (``s = 0``).

Sec. IV's signal loses the target for 10% of every 2 s (:class:`PeriodicDropout`); the benchmark
adds per-frame Bernoulli losses (:class:`BernoulliDropout`) and bursty losses from a two-state Markov
chain (:class:`MarkovDropout`), built by name with :func:`make_dropout`. Each model is independent per
obstacle and advances once per camera frame, consuming exactly one uniform number per obstacle and
frame, so the camera's random stream does not depend on the model. A model here holds its
parameters (validated), draws its initial state at reset (:meth:`~DropoutModel.initial_state`)
and can be stepped on its own (:meth:`~DropoutModel.step`, for studies); the per-frame transition
is the core's :func:`~vision_avoid_env.core.dropout.advance_dropouts`, which the envs run.
"""

from __future__ import annotations

import math

import numpy as np

from .core.dropout import advance_dropouts, initial_dropout
from .core.layout import DROPOUT_CODES, LOST, STATE
from .core.pcg64 import restore, stream_of

DROPOUT_KINDS = tuple(DROPOUT_CODES)


def _check_dt(dt: float) -> float:
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"frame period dt must be a positive finite number of seconds, got {dt!r}")
    return float(dt)


def _check_probability(name: str, value: float) -> float:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
    return float(value)


class DropoutModel:
    """Base of the out-of-frame models: a boolean ``lost`` per obstacle and frame (Eq. 33).

    Attributes read by the core's transition: ``kind`` (a key of ``DROPOUT_CODES``),
    ``frames_per_period`` and ``lost_frames_per_period`` (periodic), ``p`` (Bernoulli),
    ``p_recover`` and ``p_lose`` (Markov); the others keep their neutral defaults.
    """

    kind = "none"
    frames_per_period = 1
    lost_frames_per_period = 0
    p = 0.0
    p_recover = 0.0
    p_lose = 0.0

    def __init__(self, dt: float):
        self.dt = _check_dt(dt)
        self._state = np.zeros((0, 2), dtype=np.int64)

    #: The stationary lost fraction the Markov chains start from (the other models: unused).
    loss_fraction = 0.0

    def initial_state(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """The model's state of ``n`` obstacles at reset (int64), drawn from ``rng`` by the core's
        :func:`~vision_avoid_env.core.dropout.initial_dropout` (periodic: the phases, ``n``
        integers; Markov: the chains' states, ``n`` uniforms; the others draw nothing)."""
        state = np.zeros((n, 2), dtype=np.int64)
        stream = stream_of(rng)
        initial_dropout(
            DROPOUT_CODES[self.kind], stream, n, self.frames_per_period, self.loss_fraction, state
        )
        restore(rng, stream)
        return state[:, STATE].copy()

    def reset(self, rng: np.random.Generator, n: int) -> None:
        """Start stepping ``n`` obstacles on their own (see :meth:`step`)."""
        self._state = np.zeros((n, 2), dtype=np.int64)
        self._state[:, STATE] = self.initial_state(rng, n)

    #: Whether a frame reads its uniforms (in the env every model is handed them all the same).
    reads_uniforms = False

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Advance one frame (with ``n`` uniforms from ``rng`` for the models that read them);
        return ``lost`` (bool, (n,))."""
        n = self._state.shape[0]
        return self.advance(rng.random(n) if self.reads_uniforms else np.zeros(n))

    def advance(self, u: np.ndarray) -> np.ndarray:
        """Advance one frame with the frame's ``n`` uniforms ``u``; return ``lost`` (fresh)."""
        n = self._state.shape[0]
        advance_dropouts(
            np.zeros(1, dtype=np.int64), DROPOUT_CODES[self.kind], np.array([n]),
            self._state[None], np.asarray(u, dtype=float).reshape(1, 1, -1), 0,
            self.frames_per_period, self.lost_frames_per_period, self.p, self.p_recover,
            self.p_lose,
        )  # one episode, its frame's uniforms as row 0  # fmt: skip
        return self._state[:, LOST].astype(bool)


class NoDropout(DropoutModel):
    """Never loses a target."""


class PeriodicDropout(DropoutModel):
    """Target lost for a fixed fraction of every period (Sec. IV: 10% of every 2 s interval).

    Obstacle ``i`` is lost at frame ``k`` (counted from reset) when
    ``((k dt + phase_i) mod period) < fraction * period``, with a random phase per obstacle drawn at
    reset. In frames: with ``P = round(period / dt)`` frames per period and
    ``m = round(fraction * P)`` lost frames, obstacle ``i`` is lost when
    ``(k + k_i) mod P < m``, ``k_i`` uniform on ``{0, ..., P - 1}`` (the phase ``k_i dt``). Exactly
    ``m`` of every ``P`` consecutive frames are lost, in one burst. The effective period is ``P dt``
    (equal to ``period`` when it is a multiple of ``dt``).
    """

    kind = "periodic"

    def __init__(self, dt: float, period: float = 2.0, fraction: float = 0.1):
        super().__init__(dt)
        if not period >= dt:
            raise ValueError(f"period must be at least one frame (dt = {dt} s), got {period!r}")
        _check_probability("fraction", fraction)
        self.frames_per_period = round(period / self.dt)
        self.lost_frames_per_period = round(fraction * self.frames_per_period)


class BernoulliDropout(DropoutModel):
    """Target lost independently with probability ``p`` in every frame."""

    kind = "bernoulli"
    reads_uniforms = True

    def __init__(self, dt: float, p: float = 0.1):
        super().__init__(dt)
        self.p = _check_probability("p", p)


class MarkovDropout(DropoutModel):
    """Bursty target loss: a two-state (tracking / lost) Markov chain per obstacle and frame.

    ``p_recover = dt / mean_burst`` makes lost bursts geometric with mean ``mean_burst`` seconds;
    ``p_lose = p_recover f / (1 - f)`` makes the stationary lost fraction
    ``p_lose / (p_lose + p_recover)`` equal to ``f = loss_fraction``. The initial state is drawn
    from the stationary distribution, so the lost fraction is ``f`` at every frame.
    """

    kind = "markov"
    reads_uniforms = True

    def __init__(self, dt: float, loss_fraction: float = 0.3, mean_burst: float = 0.5):
        super().__init__(dt)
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


def dropout_from_config(cfg, dt: float) -> DropoutModel:
    """The out-of-frame model of a camera's ``dropout`` config section (Eq. 33)."""
    params = {
        "none": {},
        "periodic": {"period": cfg.period, "fraction": cfg.fraction},
        "bernoulli": {"p": cfg.probability},
        "markov": {"loss_fraction": cfg.loss_fraction, "mean_burst": cfg.mean_burst},
    }[cfg.kind]
    return make_dropout(cfg.kind, dt, **params)
