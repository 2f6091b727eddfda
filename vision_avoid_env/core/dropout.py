"""Out-of-frame events, Eq. (33): per obstacle and frame, whether the image processing loses it.

One transition per model (codes of :data:`~vision_avoid_env.core.layout.DROPOUT_CODES`); each
advances once per frame for every obstacle, visible or not, and reads the frame's drop-out
uniform ``u`` of the obstacle (the models that need none ignore it), so the random stream does
not depend on the model:

* none: never lost;
* periodic (Sec. IV): lost while the phase ``(k + k_i) mod P < m`` (``P`` frames per period,
  ``m`` lost frames, ``k_i`` the obstacle's random phase); the state is the phase;
* Bernoulli: lost when ``u < p``;
* Markov (bursts): a lost target recovers when ``u < p_recover``, a tracked one is lost when
  ``u < p_lose``; the state is ``lost``.

The initial states at reset (:func:`initial_dropout`) come from the episode's generator: the
periodic phases ``k_i`` are ``n`` integers on ``{0, ..., P - 1}`` (``Generator.integers``), the
Markov states ``n`` uniforms below the stationary lost fraction (``Generator.random``); the other
models draw nothing. Parameters are the models' in :mod:`vision_avoid_env.dropout`.
"""

from __future__ import annotations

from numba import njit

from .layout import BERNOULLI, LOST, MARKOV, NO_DROPOUT, PERIODIC, STATE
from .pcg64 import bounded, next_double


@njit(cache=True)
def initial_dropout(kind, stream, n, frames_per_period, loss_fraction, state):
    """Draw the first ``n`` obstacles' initial ``state[:, STATE]`` of the model from ``stream``
    (module docstring); ``state[:, LOST]`` starts False."""
    for j in range(n):
        if kind == PERIODIC:
            state[j, STATE] = bounded(stream, 0, frames_per_period)
        elif kind == MARKOV:
            state[j, STATE] = next_double(stream) < loss_fraction
        else:
            state[j, STATE] = 0
        state[j, LOST] = 0


@njit(cache=True, inline="always")
def advance_dropouts(
    episodes, kind, n, state, u, row, frames_per_period, lost_frames, p_loss, p_recover, p_lose
):
    """Advance the model of the first ``n[i]`` obstacles of each episode ``i`` of ``episodes``
    one frame: ``state[i, :, LOST]`` says which are lost (``state`` int64 (N, n_max, 2),
    ``u[i, row]`` the frame's uniforms)."""
    for i in episodes:
        for j in range(n[i]):
            if kind == NO_DROPOUT:
                lost = False
            elif kind == PERIODIC:
                phase = state[i, j, STATE]
                lost = phase < lost_frames
                state[i, j, STATE] = 0 if phase + 1 == frames_per_period else phase + 1
            elif kind == BERNOULLI:
                lost = u[i, row, j] < p_loss
            else:
                lost = u[i, row, j] >= p_recover if state[i, j, STATE] else u[i, row, j] < p_lose
                state[i, j, STATE] = lost
            state[i, j, LOST] = lost
