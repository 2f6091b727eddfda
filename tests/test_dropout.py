"""Out-of-frame models, Eq. (33): lost fractions, bursts, phases, validation."""

from __future__ import annotations

import numpy as np
import pytest

from vision_avoid_env.dropout import (
    BernoulliDropout,
    MarkovDropout,
    NoDropout,
    PeriodicDropout,
    make_dropout,
)

# ---------------------------------------------------------------------------------------------
# Out-of-frame models (Eq. 33)


def _run(model, n, frames, seed):
    rng = np.random.default_rng(seed)
    model.reset(rng, n)
    return np.array([model.step(rng) for _ in range(frames)])  # (frames, n)


def test_periodic_dropout_exactly_4_of_40():
    model = PeriodicDropout(0.05, period=2.0, fraction=0.1)
    assert (model.frames_per_period, model.lost_frames_per_period) == (40, 4)
    lost = _run(model, n=300, frames=400, seed=0).astype(int)
    window = np.cumsum(np.vstack([np.zeros((1, 300), int), lost]), axis=0)
    per_window = window[40:] - window[:-40]  # every 40 consecutive frames
    assert np.all(per_window == 4)
    # one burst of 4 per period: 10 rising edges in 400 frames (cyclically)
    rises = np.sum(lost & ~np.roll(lost, 1, axis=0), axis=0)
    assert np.all(rises == 10)
    assert lost.mean() == 0.1


def test_periodic_dropout_matches_time_formula_and_phases_are_uniform():
    dt, period, fraction = 0.05, 2.0, 0.1
    model = PeriodicDropout(dt, period, fraction)
    n = 4000
    lost = _run(model, n=n, frames=40, seed=1)
    first = np.argmax(lost & ~np.roll(lost, 1, axis=0), axis=0)  # start of the (cyclic) burst
    # lost at frame k <=> ((k dt + phase) mod period) < fraction period with phase = -first dt
    phase = np.mod(-first * dt, period)
    k = np.arange(40)[:, None]
    expected = np.mod(k * dt + phase + 1e-9, period) < fraction * period
    np.testing.assert_array_equal(lost, expected)
    counts = np.bincount(first, minlength=40)
    assert counts.min() > 60 and counts.max() < 140  # ~100 each: U(0, period)


def test_periodic_dropout_non_multiple_period():
    model = PeriodicDropout(0.03, period=2.0, fraction=0.1)
    assert (model.frames_per_period, model.lost_frames_per_period) == (67, 7)
    lost = _run(model, n=10, frames=67 * 3, seed=0)
    np.testing.assert_array_equal(lost.sum(axis=0), 21)


def test_bernoulli_dropout_fraction_and_independence():
    lost = _run(BernoulliDropout(0.05, p=0.1), n=200, frames=2000, seed=2)
    assert lost.mean() == pytest.approx(0.1, abs=0.005)
    lag1 = np.corrcoef(lost[1:].ravel(), lost[:-1].ravel())[0, 1]
    assert abs(lag1) < 0.01


def _lost_bursts(lost):
    """Lengths (frames) of complete runs of True in each column, runs touching the ends excluded."""
    lengths = []
    for col in lost.T.astype(int):
        edges = np.diff(np.concatenate([[0], col, [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        ok = (starts > 0) & (stops < col.size)
        lengths.append(stops[ok] - starts[ok])
    return np.concatenate(lengths)


def test_markov_dropout_fraction_and_burst_length():
    dt = 0.05
    model = MarkovDropout(dt, loss_fraction=0.3, mean_burst=0.5)
    assert model.p_recover == pytest.approx(0.1)
    assert model.p_lose == pytest.approx(0.1 * 0.3 / 0.7)
    lost = _run(model, n=200, frames=3000, seed=3)
    assert lost.mean() == pytest.approx(0.3, abs=0.01)
    bursts = _lost_bursts(lost)
    assert bursts.size > 10_000
    assert bursts.mean() * dt == pytest.approx(0.5, rel=0.03)
    tracking = _lost_bursts(~lost)
    assert tracking.mean() == pytest.approx(1 / model.p_lose, rel=0.03)


def test_markov_initial_state_is_stationary():
    model = MarkovDropout(0.05, loss_fraction=0.3, mean_burst=0.5)
    lost = _run(model, n=20_000, frames=1, seed=4)
    assert lost.mean() == pytest.approx(0.3, abs=0.015)


def test_dropout_validation():
    with pytest.raises(ValueError, match="mean_burst"):
        MarkovDropout(0.05, loss_fraction=0.3, mean_burst=0.01)  # p_recover = 5
    with pytest.raises(ValueError, match="loss_fraction"):
        MarkovDropout(0.05, loss_fraction=0.95, mean_burst=0.5)  # p_lose = 1.9
    with pytest.raises(ValueError, match="loss_fraction"):
        MarkovDropout(0.05, loss_fraction=1.0)
    with pytest.raises(ValueError, match="fraction"):
        PeriodicDropout(0.05, fraction=1.5)
    with pytest.raises(ValueError, match="period"):
        PeriodicDropout(0.05, period=0.01)
    with pytest.raises(ValueError, match="p must"):
        BernoulliDropout(0.05, p=-0.1)
    with pytest.raises(ValueError, match="dt"):
        NoDropout(0.0)


def test_make_dropout():
    assert isinstance(make_dropout("none", 0.05), NoDropout)
    periodic = make_dropout("periodic", 0.05, period=1.0, fraction=0.2)
    assert isinstance(periodic, PeriodicDropout) and periodic.lost_frames_per_period == 4
    assert make_dropout("bernoulli", 0.1, p=0.3).p == 0.3
    assert make_dropout("markov", 0.05, loss_fraction=0.2).loss_fraction == 0.2
    with pytest.raises(ValueError, match="none, periodic, bernoulli, markov"):
        make_dropout("gilbert", 0.05)
    with pytest.raises(ValueError, match="periodic"):
        make_dropout("periodic", 0.05, probability=0.1)
    assert not _run(NoDropout(0.05), n=5, frames=10, seed=0).any()
