"""Tests of the fast estimator (baselines/agents/reference/estimator.py), Eqs. (20)-(27),
(33)-(35)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.agents.reference.discretisation import hold_gain, reacquisition_gain
from baselines.agents.reference.estimator import (
    CAMERA_20HZ_GAINS,
    PAPER_GAINS,
    EstimatorGains,
    FastEstimator,
    FastEstimatorBank,
    projection,
    regressor,
    regressor_norm,
)
from vision_avoid_env.camera import true_angles
from vision_avoid_env.dropout import PeriodicDropout
from vision_avoid_env.unicycle import arc_step, wrap_angle


def rk4_reference(gains, dt, frames, substeps=500):
    """Fine-step RK4 of the continuous Eqs. (21)-(24) / (34)-(35), measurement held per frame.

    ``frames`` is a list of ``(s, alpha, beta, v, r)`` for one slot, the first frame with ``s = 1``
    (where the track is initialised as in ``reset_slots``); re-acquisition uses the bank's rule
    ``x_hat = x + kappa (omega_hat + phi) dt`` (tested on its own below). Projection omitted (tests
    keep it inactive). Returns per frame the state ``(x_hat, omega_hat, omega_e)`` after the frame.
    """
    a, gp, c = gains.a_m, gains.gamma * gains.p, gains.c
    _, alpha0, beta0, _, _ = frames[0]
    x_hat = np.array([alpha0, beta0])
    w_hat = np.array(gains.omega0)
    w_e = w_hat.copy()
    tracking = True
    out = []
    h = dt / substeps
    for s, alpha, beta, _, r in frames:
        x = np.array([alpha, beta])
        phi = np.array([0.0, r])
        if s and not tracking:  # re-acquisition, note under Eq. (34), held-measurement form
            x_hat = x + reacquisition_gain(gains, dt) * (w_hat + phi) * dt

        def deriv(y, s=s, x=x, phi=phi):
            xh, wh, we = y[0:2], y[2:4], y[4:6]
            xt = xh - x
            return np.concatenate([s * a * xt + phi + wh, -s * gp * xt, c * (wh - we)])

        y = np.concatenate([x_hat, w_hat, w_e])
        for _ in range(substeps):
            k1 = deriv(y)
            k2 = deriv(y + 0.5 * h * k1)
            k3 = deriv(y + 0.5 * h * k2)
            k4 = deriv(y + h * k3)
            y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        x_hat, w_hat, w_e = y[0:2], y[2:4], y[4:6]
        tracking = bool(s)
        out.append((x_hat.copy(), w_hat.copy(), w_e.copy()))
    return out


def approach_stream(
    centre, radius, dt, t_end, v=1.0, sensor_range=5.0, pose=(0.0, 0.0, 0.0), r=0.0
):
    """True Eq. (14) measurements along a unicycle run with constant ``(v, r)``.

    Returns arrays ``t, alpha, beta, z, visible, x, y, psi`` per frame; visible means in sensor
    range and ahead (``|beta| < pi/2``).
    """
    x, y, psi = pose
    centres = np.array([centre], dtype=float)
    radii = np.array([radius], dtype=float)
    rows = []
    for k in range(int(round(t_end / dt))):
        alpha, beta, z = true_angles(x, y, psi, centres, radii)
        visible = z[0] <= sensor_range and abs(beta[0]) < 0.5 * math.pi
        rows.append((k * dt, alpha[0], beta[0], z[0], visible, x, y, psi))
        x, y, psi = arc_step(x, y, psi, v, r, dt)
    return [np.array(col) for col in zip(*rows)]


def run_bank(gains, dt, alpha, beta, s, v=1.0, r=0.0):
    """Run a one-slot bank over a stream, resetting at the first ``s = 1``; outputs per frame."""
    bank = FastEstimatorBank(gains, dt, 1)
    started = False
    out = {"l_hat": [], "z_hat": [], "omega_hat": [], "started": []}
    for k in range(alpha.shape[0]):
        if s[k] and not started:
            bank.reset_slots(np.array([True]), alpha[k : k + 1], beta[k : k + 1])
            started = True
        bank.step(s[k : k + 1], alpha[k : k + 1], beta[k : k + 1], v, r)
        out["l_hat"].append(bank.l_hat[0])
        out["z_hat"].append(bank.z_hat[0])
        out["omega_hat"].append(bank.omega_hat[0])
        out["started"].append(started)
    return {key: np.array(val) for key, val in out.items()}


def test_p_solves_lyapunov_equation():
    g = PAPER_GAINS
    a_m, q = g.a_m * np.eye(2), g.q * np.eye(2)
    p = g.p * np.eye(2)
    assert g.p == pytest.approx(0.2)
    np.testing.assert_allclose(a_m.T @ p + p @ a_m, -q)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"gamma": 0.0}, "gamma"),
        ({"c": -1.0}, "c"),
        ({"a_m": 1.0}, "a_m"),
        ({"q": float("nan")}, "q"),
        ({"l_min": 3.0}, "l_min"),
        ({"omega_max": 0.001}, "omega0"),
        ({"omega0": (0.1,)}, "omega0"),
        ({"eps": 0.0}, "eps"),
    ],
)
def test_gains_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        EstimatorGains(**kwargs)


def test_exact_zoh_matches_fine_step_rk4():
    """Exact discretisation == RK4 of Eqs. (21)-(24)/(34)-(35) with held measurement, to 1e-6."""
    gains = EstimatorGains(omega_max=1e3)  # projection inactive
    dt = 0.05
    t, alpha, beta, _, _, _, _, _ = approach_stream((6.0, 1.5), 1.0, dt, 1.5, v=1.2, r=0.15)
    s = np.ones(t.shape[0], dtype=bool)
    s[8:12] = False  # a drop-out and a re-acquisition
    s[20] = False
    r = 0.15
    frames = [(bool(s[k]), alpha[k], beta[k], 1.2, r) for k in range(t.shape[0])]
    reference = rk4_reference(gains, dt, frames)

    bank = FastEstimatorBank(gains, dt, 2)
    # Slot 1 sees the same stream offset in bearing, so both slots are checked together.
    beta2 = beta + 0.3
    frames2 = [(bool(s[k]), alpha[k], beta2[k], 1.2, r) for k in range(t.shape[0])]
    reference2 = rk4_reference(gains, dt, frames2)
    bank.reset_slots(
        np.array([True, True]), np.array([alpha[0]] * 2), np.array([beta[0], beta2[0]])
    )
    for k in range(t.shape[0]):
        a_k = np.array([alpha[k], alpha[k]])
        b_k = np.array([beta[k], beta2[k]]) if s[k] else np.array([np.nan, np.nan])
        bank.step(np.array([s[k], s[k]]), a_k, b_k, 1.2, r)
        for slot, ref in enumerate((reference, reference2)):
            x_ref, w_ref, we_ref = ref[k]
            np.testing.assert_allclose(bank.x_hat[slot], x_ref, atol=1e-6, rtol=0)
            np.testing.assert_allclose(bank.omega_hat[slot], w_ref, atol=1e-6, rtol=0)
            np.testing.assert_allclose(bank.omega_e[slot], we_ref, atol=1e-6, rtol=0)


@pytest.mark.parametrize(
    "gains",
    [PAPER_GAINS, CAMERA_20HZ_GAINS, EstimatorGains(omega_max=0.05)],
    ids=["paper", "20hz", "projection-active"],
)
def test_single_track_estimator_is_a_bank_slot(gains):
    """FastEstimator (one track in Python floats, the agent's form) runs the bank's estimator.

    Two slots of a bank against two single tracks, frame by frame, to rounding: a drop-out and
    re-acquisition, a lone lost frame, a bearing stream crossing +-pi (slot 1), frames at v = 0
    (|f| = 0, Remark 1) and, for the small ``omega_max``, the projection at work.
    """
    dt, r = 0.05, 0.05
    t, alpha, beta, _, visible, _, _, _ = approach_stream((8.0, 1.0), 1.0, dt, 9.0, r=r)
    s = visible.copy()
    s[80:84] = False
    s[100] = False
    v = np.where((t > 5.0) & (t < 5.3), 0.0, 1.0)
    betas = (beta, wrap_angle(beta + math.pi - 0.7))  # slot 1 crosses +-pi
    assert np.ptp(betas[1][s]) > math.pi
    bank = FastEstimatorBank(gains, dt, 2)
    tracks = [FastEstimator(gains, dt) for _ in range(2)]
    k0 = int(np.argmax(s))
    a0, b0 = np.full(2, alpha[k0]), np.array([betas[0][k0], betas[1][k0]])
    bank.reset_slots(np.ones(2, dtype=bool), a0, b0)
    for i, track in enumerate(tracks):
        track.reset(float(a0[i]), float(b0[i]))
    for k in range(k0, t.shape[0]):
        b_k = np.array([betas[0][k], betas[1][k]])
        bank.step(np.array([s[k], s[k]]), np.full(2, alpha[k]), b_k, v[k], r)
        for i, track in enumerate(tracks):
            track.step(bool(s[k]), float(alpha[k]), float(b_k[i]), float(v[k]), r)
            np.testing.assert_allclose(track.x_hat, bank.x_hat[i], rtol=0, atol=1e-12)
            np.testing.assert_allclose(track.omega_hat, bank.omega_hat[i], rtol=0, atol=1e-12)
            np.testing.assert_allclose(track.omega_e, bank.omega_e[i], rtol=0, atol=1e-12)
            assert track.theta_hat == pytest.approx(bank.theta_hat[i], rel=1e-12)
            assert track.l_hat == pytest.approx(bank.l_hat[i], rel=1e-12)
            assert (track.alpha, track.beta) == pytest.approx((bank.alpha[i], bank.beta[i]))
            assert track.age == pytest.approx(bank.age[i]) and track.tracking == bank.tracking[i]
    if gains.omega_max < 1.0:
        assert max(math.hypot(*tr.omega_hat) for tr in tracks) > 0.9 * gains.omega_max


def test_regressor_norm_is_the_norm_of_the_regressor():
    rng = np.random.default_rng(2)
    alpha, beta, v = rng.uniform(0.0, 3.0, 50), rng.uniform(-3.0, 3.0, 50), 1.3
    expected = np.hypot(*regressor(alpha, beta, v))
    got = [regressor_norm(float(a), float(b), v) for a, b in zip(alpha, beta, strict=True)]
    np.testing.assert_allclose(got, expected, rtol=1e-14)


@pytest.mark.parametrize(
    "gains, dt",
    [(PAPER_GAINS, 0.05), (PAPER_GAINS, 0.01), (PAPER_GAINS, 0.001), (CAMERA_20HZ_GAINS, 0.05)],
    ids=["paper-20hz", "paper-100hz", "paper-1000hz", "preset-20hz"],
)
def test_noise_free_approach_size_within_5_percent_after_2_s(gains, dt):
    """Acceptance: L = 1 at (8, 1), robot from the origin at 1 m/s heading 0, paper gains.

    Also checked for the 20 Hz preset, which the noise study selects under this constraint.

    First detection at range 5 m (t ~ 3.1 s). Window: from 2 s after first detection while the
    obstacle stays tracked, i.e. in range and ahead (|beta| < pi/2), which ends when it is abeam
    (t ~ 8 s, range 1 m). At 20 Hz the held-measurement bias of the paper's gains puts L_hat
    about 3.5% high (module docstring); it must still be within 5%.
    """
    t, alpha, beta, _, visible, _, _, _ = approach_stream((8.0, 1.0), 1.0, dt, 9.0)
    assert np.all(beta[visible] < 0.0)  # obstacle on the left: beta < 0, and never zero
    out = run_bank(gains, dt, alpha, beta, visible)
    t_detect = t[np.argmax(visible)]
    assert t_detect == pytest.approx(8.0 - math.sqrt(24.0), abs=dt)
    window = visible & (t >= t_detect + 2.0 - 1e-9)
    assert window.sum() * dt > 2.5  # the window is not trivially short
    # Tracked without a gap until abeam: the window is one contiguous run.
    assert np.all(np.diff(np.flatnonzero(window)) == 1)
    rel = np.abs(out["l_hat"][window] - 1.0)
    assert rel.max() < 0.05, f"max |L_hat - L| / L = {rel.max():.4f} at dt = {dt}"


def test_noise_free_centre_estimate_eq27():
    """Eq. (27): after convergence the centre estimate is within 5% of the range of the truth."""
    dt = 0.05
    t, alpha, beta, z, visible, xs, ys, psis = approach_stream((8.0, 1.0), 1.0, dt, 9.0)
    bank = FastEstimatorBank(PAPER_GAINS, dt, 1)
    k0 = int(np.argmax(visible))
    bank.reset_slots(np.array([True]), alpha[k0 : k0 + 1], beta[k0 : k0 + 1])
    for k in range(k0, t.shape[0]):
        if not visible[k]:
            break
        bank.step(visible[k : k + 1], alpha[k : k + 1], beta[k : k + 1], 1.0, 0.0)
        if t[k] >= t[k0] + 2.0:
            centre = bank.centres(xs[k], ys[k], psis[k])[0]
            assert np.hypot(centre[0] - 8.0, centre[1] - 1.0) < 0.05 * z[k]
            assert bank.z_hat[0] == pytest.approx(z[k], rel=0.05)


@pytest.mark.parametrize("gains", [PAPER_GAINS, CAMERA_20HZ_GAINS], ids=["paper", "20hz"])
def test_reacquisition_rule_restarts_on_the_steady_orbit(gains):
    """Constant omega: drop 4 frames, re-acquire; omega_hat then equals the no-drop run's.

    In steady state the held omega_hat is exact, so restarting with
    ``x_hat = x + kappa (omega_hat + phi) dt`` must cause no transient.
    """
    dt, n, r = 0.05, 240, 0.1
    omega = np.array([0.05, -0.08])
    k = np.arange(n)
    alpha = 0.4 + omega[0] * dt * k
    beta = 0.3 + (omega[1] + r) * dt * k
    s = np.ones(n, dtype=bool)
    s[200:204] = False
    runs = []
    for mask in (np.ones(n, dtype=bool), s):
        bank = FastEstimatorBank(gains, dt, 1)
        bank.reset_slots(np.array([True]), alpha[:1], beta[:1])
        hist = []
        for i in range(n):
            bank.step(mask[i : i + 1], alpha[i : i + 1], beta[i : i + 1], 1.0, r)
            hist.append(bank.omega_hat[0])
        runs.append(np.array(hist))
    full, dropped = runs
    np.testing.assert_allclose(dropped[204:], full[204:], atol=1e-9 * np.abs(omega).max())
    kappa = reacquisition_gain(gains, dt)
    assert -0.8 < kappa < -0.5
    assert reacquisition_gain(gains, 1e-4) == pytest.approx(-0.5, abs=1e-3)


def test_size_frozen_during_target_loss_and_prediction_used():
    """While s = 0: L_hat frozen (Fig. 3c), z_hat from the open-loop predictor, no NaN."""
    dt = 0.05
    t, alpha, beta, z, visible, _, _, _ = approach_stream((8.0, 1.0), 1.0, dt, 8.0)
    dropout = PeriodicDropout(dt, 2.0, 0.1)
    dropout.reset(np.random.default_rng(3), 1)
    lost = np.array([dropout.step(None)[0] for _ in t])
    s = visible & ~lost
    a_in = np.where(s, alpha, np.nan)  # whatever the camera gives while lost must not matter
    b_in = np.where(s, beta, np.nan)
    out = run_bank(PAPER_GAINS, dt, a_in, b_in, s)
    k0 = int(np.argmax(s))
    checked = 0
    last_alpha = alpha[k0]
    for k in range(k0 + 1, t.shape[0]):
        if s[k]:
            last_alpha = alpha[k]
        elif visible[k]:
            assert out["l_hat"][k] == out["l_hat"][k - 1]
            checked += 1
            if t[k] > t[k0] + 2.0:
                # The open-loop prediction of alpha (Eq. 34) beats reusing the last measurement.
                stale = out["l_hat"][k] / math.tan(0.5 * last_alpha)
                err = abs(out["z_hat"][k] - z[k])
                assert err < 0.1 * z[k]
                assert err < abs(stale - z[k]) or err < 0.01 * z[k]
    assert checked >= 8
    assert np.all(np.isfinite(out["l_hat"])) and np.all(np.isfinite(out["z_hat"]))


def test_projection_operator_properties():
    rng = np.random.default_rng(0)
    t_max, eps = 2.0, 0.2
    theta = rng.normal(size=(200, 2))
    theta *= (t_max * rng.uniform(0.0, 1.0, 200) / np.linalg.norm(theta, axis=1))[:, None]
    y = rng.normal(size=(200, 2))
    out = projection(theta, y, t_max, eps)
    inner = np.linalg.norm(theta, axis=1) <= t_max / math.sqrt(1.0 + eps)
    np.testing.assert_array_equal(out[inner], y[inner])  # inactive inside the inner ball
    # Never increases the outward component; on the boundary the radial part is removed.
    radial_in = np.sum(theta * y, axis=1)
    radial_out = np.sum(theta * out, axis=1)
    assert np.all(radial_out <= np.maximum(radial_in, 0.0) + 1e-12)
    edge = np.array([[t_max, 0.0]])
    np.testing.assert_allclose(
        projection(edge, np.array([[3.0, 1.0]]), t_max, eps), [[0.0, 1.0]], atol=1e-12
    )
    # Continuous time: theta' = Proj(theta, y) with a constant outward y stays in the ball.
    th = np.array([[1.5, 0.2]])
    h = 1e-3
    for _ in range(5000):
        k1 = projection(th, np.array([[4.0, 1.0]]), t_max, eps)
        th = th + h * k1
        assert np.linalg.norm(th) <= t_max * (1 + 1e-3)


def test_bank_projection_keeps_omega_hat_in_ball():
    """|omega_hat| <= omega_max every frame although the true |omega| exceeds it."""
    gains = EstimatorGains(omega_max=0.05, omega0=(0.008, 0.008))
    dt = 0.05
    t, alpha, beta, _, visible, _, _, _ = approach_stream((8.0, 1.0), 1.0, dt, 8.0)
    out = run_bank(gains, dt, alpha, beta, visible)
    norms = np.linalg.norm(out["omega_hat"], axis=1)
    assert norms.max() <= gains.omega_max * (1 + 1e-12)
    assert norms.max() > 0.9 * gains.omega_max  # the constraint was actually reached
    true = 1.0 * np.hypot(*regressor(alpha, beta, 1.0))
    assert true[visible].max() > 4 * gains.omega_max


def test_no_nan_when_f_vanishes():
    """Remark 1: v = 0, or beta = 0 with alpha = 0 (f = 0): theta_hat held, outputs finite."""
    dt = 0.05
    bank = FastEstimatorBank(PAPER_GAINS, dt, 3)
    alpha = np.array([0.4, 0.0, 0.3])
    beta = np.array([0.3, 0.0, 0.0])
    bank.reset_slots(np.ones(3, dtype=bool), alpha, beta)
    for _ in range(20):
        bank.step(np.ones(3, dtype=bool), alpha + 0.001, beta - 0.001, 1.0, 0.05)
    theta_before = bank.theta_hat.copy()
    for _ in range(20):
        bank.step(np.ones(3, dtype=bool), alpha, beta, 0.0, 0.0)  # v = 0: f = 0 everywhere
        np.testing.assert_array_equal(bank.theta_hat, theta_before)
    for _ in range(20):
        bank.step(np.ones(3, dtype=bool), np.array([0.4, 0.0, 0.0]), beta, 1.0, 0.0)
        assert bank.theta_hat[1] == theta_before[1]  # alpha = beta = 0: f = 0
    for arr in (bank.theta_hat, bank.l_hat, bank.z_hat, bank.x_hat, bank.omega_e):
        assert np.all(np.isfinite(arr))
    assert np.all(bank.theta_hat > 0.0)
    assert np.all(np.isfinite(bank.centres(0.0, 0.0, 0.0)))


def test_bearing_wrap_crossing_is_seamless():
    """A bearing stream crossing +-pi gives the same estimates as the same stream unwrapped."""
    dt = 0.05
    k = np.arange(60)
    alpha = 0.3 + 0.002 * k
    beta_unwrapped = math.pi - 0.05 + 0.004 * k
    outs = []
    for beta in (beta_unwrapped, wrap_angle(beta_unwrapped)):
        bank = FastEstimatorBank(PAPER_GAINS, dt, 1)
        bank.reset_slots(np.array([True]), alpha[:1], beta[:1])
        for i in range(k.shape[0]):
            bank.step(np.array([True]), alpha[i : i + 1], beta[i : i + 1], 1.0, 0.02)
        outs.append((bank.omega_e.copy(), bank.theta_hat.copy()))
    np.testing.assert_allclose(outs[0][0], outs[1][0], atol=1e-9)
    np.testing.assert_allclose(outs[0][1], outs[1][1], rtol=1e-9)


def test_reset_slots_and_shapes():
    bank = FastEstimatorBank(PAPER_GAINS, 0.05, 4)
    mask = np.array([False, True, False, True])
    bank.reset_slots(mask, np.full(4, 0.5), np.full(4, -0.2))
    np.testing.assert_array_equal(bank.tracking, mask)
    np.testing.assert_allclose(bank.x_hat[mask], [[0.5, -0.2], [0.5, -0.2]])
    np.testing.assert_allclose(bank.omega_e[mask], [PAPER_GAINS.omega0] * 2)
    np.testing.assert_allclose(bank.l_hat[mask], PAPER_GAINS.l_max)
    with pytest.raises(ValueError, match="alpha"):
        bank.step(np.ones(4, dtype=bool), np.zeros(3), np.zeros(4), 1.0, 0.0)
    with pytest.raises(ValueError, match="dt"):
        FastEstimatorBank(PAPER_GAINS, 0.0, 1)


def test_camera_20hz_preset_beats_paper_gains_under_noise():
    """The 20 Hz preset's size error under 1% noise is below the paper gains' (study's claim)."""
    dt = 0.05
    t, alpha, beta, _, visible, _, _, _ = approach_stream((8.0, 1.5), 1.0, dt, 9.0)
    rng = np.random.default_rng(7)
    errors = {}
    for name, gains in (("paper", PAPER_GAINS), ("tuned", CAMERA_20HZ_GAINS)):
        errs = []
        for _ in range(5):
            noise = 1.0 + rng.uniform(-0.01, 0.01, size=(2, t.shape[0]))
            out = run_bank(gains, dt, alpha * noise[0], beta * noise[1], visible)
            t_detect = t[np.argmax(visible)]
            window = visible & (t >= t_detect + 1.0)
            errs.append(np.abs(out["l_hat"][window] - 1.0))
        errors[name] = float(np.median(np.concatenate(errs)))
    assert errors["tuned"] < 0.5 * errors["paper"], errors


def test_projection_binds_on_a_noisy_stream_at_the_agents_own_bound():
    """Eq. (22)'s projection at the real ``omega_max = mu_omega`` (4 rad/s), not a shrunken ball:
    5% angle noise at 20 Hz with the paper's gains drives the unprojected ``|omega_hat|`` to twice
    the bound; the agent's single-track estimator keeps it in the ball every frame and reaches it."""
    dt, noise = 0.05, 0.05
    _, alpha, beta, _, visible, _, _, _ = approach_stream((8.0, 1.0), 1.0, dt, 8.0)
    rng = np.random.default_rng(0)
    alpha = alpha * (1.0 + rng.uniform(-noise, noise, alpha.shape))
    beta = beta + rng.uniform(-noise, noise, beta.shape)

    def norms(gains):
        track, out = FastEstimator(gains, dt), []
        for k in np.flatnonzero(visible).tolist():
            if not track.tracking:
                track.reset(alpha[k], beta[k])
            track.step(True, alpha[k], beta[k], 1.0, 0.0)
            out.append(math.hypot(*track.omega_hat))
            assert math.isfinite(track.l_hat)
        return np.array(out)

    bound = PAPER_GAINS.omega_max
    projected = norms(PAPER_GAINS)
    free = norms(EstimatorGains(omega_max=1e6))
    assert free.max() > 1.5 * bound  # the stream drives omega_hat out of the ball
    assert projected.max() <= bound * (1.0 + 1e-12)
    assert np.count_nonzero(projected > 0.99 * bound) >= 3  # held at the bound, more than once


def test_hold_gain_is_the_steady_ratio_of_a_constant_omega():

    dt, omega = 0.05, np.array([0.3, -0.2])
    track = FastEstimator(PAPER_GAINS, dt)
    track.reset(1.0, 0.0)
    for k in range(1, 400):  # x moves at the constant rate omega (phi = 0)
        track.step(True, 1.0 + omega[0] * k * dt, omega[1] * k * dt, 1.0, 0.0)
    ratio = np.array(track.omega_e) / omega
    np.testing.assert_allclose(ratio, hold_gain(PAPER_GAINS, dt), rtol=1e-6)
    assert hold_gain(PAPER_GAINS, dt) == pytest.approx(0.966, abs=5e-4)
    assert hold_gain(PAPER_GAINS, 0.001) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("r", [0.5, 1.0])
def test_known_input_removes_the_yaw_rate_bias_of_the_hold(r):
    """Noise-free, paper gains, 20 Hz, turning at r past an obstacle: the plain hold's size error
    grows with the yaw rate; with the known input and the hold's gain it stays below 1%."""
    from baselines.studies.estimator_study import _size_errors

    held = np.median(_size_errors(PAPER_GAINS, 0.05, r, False))
    known = np.median(_size_errors(PAPER_GAINS, 0.05, r, True))
    assert held > 0.05
    assert known < 0.01
