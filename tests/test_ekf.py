"""The EKF comparator: Jacobians, initial covariance, update algebra, observability, drop-outs, agent."""

import math

import gymnasium as gym
import numpy as np
import pytest

import vision_avoid_env  # noqa: F401
from baselines.agents.ekf import (
    EkfBank,
    EkfBeliefs,
    EkfParams,
    ekf_initial,
    ekf_jacobian,
    ekf_measurement,
    ekf_update,
    measurement_std,
)
from baselines.agents.registry import make_agent
from vision_avoid_env.camera import true_angles
from vision_avoid_env.config import EnvConfig
from vision_avoid_env.unicycle import wrap_angle

DT = 0.05


def _states(rng, m=40):
    """Random obstacle states and robot poses, obstacles anywhere around the robot (wrap included)."""
    centre = rng.uniform(-10.0, 10.0, (m, 2))
    size = rng.uniform(0.3, 3.0, m)
    pose = rng.uniform((-3.0, -3.0, -math.pi), (3.0, 3.0, math.pi), (m, 3))
    far = np.hypot(centre[:, 0] - pose[:, 0], centre[:, 1] - pose[:, 1]) > 1.0
    return np.column_stack((centre, size))[far], pose[far]


def test_measurement_is_the_cameras_eq14():
    rng = np.random.default_rng(1)
    state, pose = _states(rng)
    for s, (x, y, psi) in zip(state, pose, strict=True):
        alpha, beta, _ = true_angles(x, y, psi, s[None, :2], s[None, 2], "paper")
        assert ekf_measurement(s, x, y, psi) == pytest.approx([beta[0], alpha[0]], abs=1e-12)


def test_jacobian_matches_central_differences():
    rng = np.random.default_rng(2)
    state, pose = _states(rng)
    x, y, psi = pose.T
    jac = ekf_jacobian(state, x, y, psi)
    h = 1e-6
    for j in range(3):
        step = np.zeros(3)
        step[j] = h
        diff = ekf_measurement(state + step, x, y, psi) - ekf_measurement(state - step, x, y, psi)
        diff[:, 0] = wrap_angle(diff[:, 0])  # the bearing may wrap between the two points
        np.testing.assert_allclose(jac[:, :, j], diff / (2 * h), rtol=1e-6, atol=1e-8)
    # Section 8's partials: d alpha / dL = 2 z / (z^2 + L^2) and d alpha / dz = -2 L / (z^2 + L^2).
    z = np.hypot(state[:, 0] - x, state[:, 1] - y)
    np.testing.assert_allclose(jac[:, 1, 2], 2 * z / (z**2 + state[:, 2] ** 2), rtol=1e-12)
    dz_dp = np.column_stack((state[:, 0] - x, state[:, 1] - y)) / z[:, None]
    d_alpha_dz = np.sum(jac[:, 1, :2] * dz_dp, axis=1)
    np.testing.assert_allclose(d_alpha_dz, -2 * state[:, 2] / (z**2 + state[:, 2] ** 2), rtol=1e-9)


def test_initial_state_reproduces_the_measurement_and_its_covariance_is_the_linearised_prior():
    alpha, beta = np.array([0.3, 1.1]), np.array([0.4, -2.9])
    x, y, psi, l0, l_sigma = 1.0, -2.0, 0.6, 1.25, 0.4
    std = np.array([[1e-3, 2e-3], [3e-3, 1e-3]])  # [sigma_beta, sigma_alpha]
    state, cov = ekf_initial(alpha, beta, x, y, psi, l0, l_sigma, std)
    np.testing.assert_allclose(ekf_measurement(state, x, y, psi), np.column_stack((beta, alpha)))
    assert state[:, 2] == pytest.approx([l0, l0])
    # Jacobian of the map (beta, alpha, L) -> state by central differences.
    h = 1e-7
    jac = np.zeros((2, 3, 3))
    for j in range(3):
        d = np.zeros(3)
        d[j] = h
        plus, _ = ekf_initial(alpha + d[1], beta + d[0], x, y, psi, l0 + d[2], l_sigma, std)
        minus, _ = ekf_initial(alpha - d[1], beta - d[0], x, y, psi, l0 - d[2], l_sigma, std)
        jac[:, :, j] = (plus - minus) / (2 * h)
    var = np.column_stack((std**2, np.full(2, l_sigma**2)))
    expected = np.einsum("mij,mj,mkj->mik", jac, var, jac)
    np.testing.assert_allclose(cov, expected, rtol=1e-6, atol=1e-12)
    # The size prior spreads along the line of sight: sigma_z = l_sigma / tan(alpha / 2).
    lam = psi - beta
    u = np.column_stack((np.cos(lam), np.sin(lam)))
    los_var = np.einsum("mi,mij,mj->m", u, cov[:, :2, :2], u)
    assert np.sqrt(los_var) == pytest.approx(l_sigma / np.tan(alpha / 2), rel=1e-3)


def test_update_is_the_kalman_update_with_wrapped_innovation():
    rng = np.random.default_rng(3)
    state = np.array([[-6.0, 0.05, 1.0], [4.0, 3.0, 0.7]])  # first one behind: beta near +-pi
    a = rng.normal(size=(2, 3, 3))
    cov = a @ np.swapaxes(a, 1, 2) * 0.1 + 0.01 * np.eye(3)
    x, y, psi = 0.0, 0.0, 0.0
    truth = state + np.array([[0.1, -0.2, 0.05], [-0.1, 0.1, 0.02]])
    meas = ekf_measurement(truth, x, y, psi)
    std = np.array([[2e-3, 1e-3], [1e-3, 1e-3]])
    new_state, new_cov, ok = ekf_update(state, cov, meas, x, y, psi, std)
    assert ok.all()
    for i in range(2):  # textbook form with np.linalg.inv, innovation wrapped by hand
        hm = ekf_jacobian(state[i], x, y, psi)
        r = np.diag(std[i] ** 2)
        gain = cov[i] @ hm.T @ np.linalg.inv(hm @ cov[i] @ hm.T + r)
        innov = meas[i] - ekf_measurement(state[i], x, y, psi)
        innov[0] = (innov[0] + math.pi) % (2 * math.pi) - math.pi
        assert abs(innov[0]) < 0.5  # it did wrap for the obstacle behind
        np.testing.assert_allclose(new_state[i], state[i] + gain @ innov, rtol=1e-9)
        np.testing.assert_allclose(new_cov[i], (np.eye(3) - gain @ hm) @ cov[i], atol=1e-9)


def test_update_rejects_non_finite_and_singular_cases():
    state = np.array([[3.0, 0.0, 1.0], [0.0, 0.0, 1.0]])  # second centre on the robot
    cov = np.broadcast_to(np.eye(3), (2, 3, 3)).copy()
    meas = np.array([[math.nan, 0.5], [0.1, 0.5]])
    new_state, new_cov, ok = ekf_update(state, cov, meas, 0.0, 0.0, 0.0, np.full((2, 2), 1e-3))
    assert not ok.any()
    np.testing.assert_array_equal(new_state, state)
    np.testing.assert_array_equal(new_cov, cov)


def test_measurement_std_follows_the_noise_model():
    beta, alpha = np.array([0.3, 0.0]), np.array([0.2, 0.1])
    got = measurement_std(beta, alpha, "uniform", 0.01, 1e-4)
    np.testing.assert_allclose(
        got, [[0.003 / math.sqrt(3), 0.002 / math.sqrt(3)], [1e-4, 0.001 / math.sqrt(3)]]
    )
    np.testing.assert_allclose(
        measurement_std(beta, alpha, "gaussian", 0.05, 1e-4)[0], [0.015, 0.01]
    )
    assert np.all(measurement_std(beta, alpha, "none", 0.05, 2e-3) == 2e-3)
    with pytest.raises(ValueError, match="noise model"):
        measurement_std(beta, alpha, "laplace", 0.01, 1e-4)


def _run(bank, poses, centre, size, measured=None):
    """Feed noise-free measurements of one obstacle from ``poses``; initialise on the first."""
    for k, (x, y, psi) in enumerate(poses):
        alpha, beta, _ = true_angles(x, y, psi, centre[None], np.array([size]))
        s = np.array([True if measured is None else measured[k]])
        if not bank.initialised[0]:
            bank.reset_slots(s, alpha, beta, x, y, psi, k * DT)
        else:
            bank.update(s, alpha, beta, x, y, psi, k * DT)


def _los_std(bank, x, y):
    c = bank.state[0, :2]
    u = (c - (x, y)) / np.hypot(*(c - (x, y)))
    return math.sqrt(u @ bank.cov[0, :2, :2] @ u)


def test_converges_with_motion_along_the_line_of_sight():
    # Head on (beta = 0 throughout): no bearing parallax, range only through alpha and z' = -v.
    centre, size = np.array([6.0, 0.0]), 0.8
    bank = EkfBank(EkfParams(noise_model="none", noise_level=0.0), 1)
    poses = [(1.0 + k * DT, 0.0, 0.0) for k in range(60)]  # 5 m to 2 m
    _run(bank, poses[:1], centre, size)
    los0 = _los_std(bank, 1.0, 0.0)
    _run(bank, poses[1:], centre, size)
    assert bank.l_hat[0] == pytest.approx(size, rel=0.01)
    np.testing.assert_allclose(bank.centre[0], centre, atol=0.05)
    assert _los_std(bank, *poses[-1][:2]) < 0.05 * los0


def test_range_stays_unobservable_without_motion():
    # v = 0, turning in place: the bearing moves by the known yaw rate only, alpha is constant.
    centre, size = np.array([2.0, 3.0]), 1.0
    bank = EkfBank(EkfParams(noise_model="none", noise_level=0.0), 1)
    poses = [(0.0, 0.0, 0.3 * k * DT) for k in range(60)]
    _run(bank, poses[:1], centre, size)
    state0, los0, l_std0 = bank.state[0].copy(), _los_std(bank, 0, 0), bank.l_std[0]
    _run(bank, poses[1:], centre, size)
    np.testing.assert_allclose(bank.state[0], state0, atol=1e-9)  # stays at the L0 prior
    assert _los_std(bank, 0, 0) >= 0.99 * los0
    assert bank.l_std[0] >= 0.99 * l_std0


def test_crossing_motion_is_observable_through_bearing_parallax_only():
    # v cos beta = 0 at the start (obstacle abeam): over a short crossing alpha carries ~no range
    # information (section 8's statement, alpha channel alone), the bearing parallax does.
    centre, size = np.array([0.0, -3.0]), 1.0
    poses = [(k * DT, 0.0, 0.0) for k in range(5)]
    alpha, beta, _ = true_angles(0.0, 0.0, 0.0, centre[None], np.array([size]))
    std_both, std_alpha = np.array([[1e-2, 1e-2]]), np.array([[1e6, 1e-2]])
    state0, cov0 = ekf_initial(alpha, beta, 0.0, 0.0, 0.0, 1.25, 0.43, std_both)
    out = {}
    for name, std in (("both", std_both), ("alpha", std_alpha)):
        state, cov = state0, cov0
        for x, y, psi in poses[1:]:
            a, b, _ = true_angles(x, y, psi, centre[None], np.array([size]))
            state, cov, _ = ekf_update(state, cov, np.column_stack((b, a)), x, y, psi, std)
        out[name] = math.sqrt(cov[0, 2, 2])
    assert out["alpha"] > 0.95 * 0.43
    assert out["both"] < 0.5 * 0.43


def test_frozen_while_the_target_is_lost():
    centre, size = np.array([7.0, 1.5]), 1.0
    bank = EkfBank(EkfParams(), 1)
    poses = [(k * DT, 0.0, 0.0) for k in range(60)]
    measured = [k < 30 or k >= 50 for k in range(60)]
    _run(bank, poses[:30], centre, size)
    state, cov = bank.state.copy(), bank.cov.copy()
    for k in range(30, 50):  # s = 0: NaN measurements must not matter
        x, y, psi = poses[k]
        assert not bank.update(np.array([False]), [np.nan], [np.nan], x, y, psi, k * DT).any()
        np.testing.assert_array_equal(bank.state, state)
        np.testing.assert_array_equal(bank.cov, cov)
    # The first update after the gap charges the process noise for the whole gap.
    x, y, psi = poses[50]
    alpha, beta, _ = true_angles(x, y, psi, centre[None], np.array([size]))
    expected_prior = cov[0] + np.diag([0.01**2, 0.01**2, 0.005**2]) * (50 - 29) * DT
    p = bank.params
    std = measurement_std(beta, alpha, p.noise_model, p.noise_level, p.angle_floor)
    expected, _, _ = ekf_update(
        state, expected_prior[None], np.column_stack((beta, alpha)), x, y, psi, std
    )
    bank.update(np.array([True]), alpha, beta, x, y, psi, 50 * DT)
    np.testing.assert_allclose(bank.state, expected, rtol=1e-12)
    _run(bank, poses[51:], centre, size, measured[51:])
    assert bank.l_hat[0] == pytest.approx(size, rel=0.02)


def test_params_validation_and_config_defaults():
    p = EkfParams.from_settings(EnvConfig())
    assert p.l0 == pytest.approx(1.25) and p.l_sigma == pytest.approx(1.5 / math.sqrt(12))
    assert (p.noise_model, p.noise_level) == ("uniform", 0.01)
    for bad in ({"l0": 0.0}, {"l_sigma": -1.0}, {"noise_level": math.nan}, {"noise_model": "x"}):
        with pytest.raises(ValueError, match="EkfParams"):
            EkfParams(**bad)


def test_danger_radius_policies():
    config = EnvConfig()
    camera = np.zeros((config.camera.n_slots, 5))
    alpha, beta, _ = true_angles(0.0, 0.0, 0.0, np.array([[4.0, 1.0]]), np.array([1.0]))
    camera[0, :3] = 1.0, alpha[0], beta[0]
    d, l_max = config.task.safety_distance, config.task.l_max
    radii = {}
    for policy in ("worst_case", "estimate", "sigma"):
        layer = EkfBeliefs(config, EkfParams.from_settings(config), policy, margin=0.2, sigma_k=3.0)
        layer.reset()
        layer.observe(camera, 0.0, 0.0, 0.0, 1.0, 0.0)
        radii[policy] = layer.r_d[0]
        bank = layer.bank
    assert radii["worst_case"] == pytest.approx(l_max + d)
    assert radii["estimate"] == pytest.approx(1.25 + d + 0.2)
    cov = bank.cov[0]
    spread = math.sqrt(cov[2, 2]) + math.sqrt(np.linalg.eigvalsh(cov[:2, :2]).max())
    assert radii["sigma"] == pytest.approx(1.25 + d + 3.0 * spread)
    assert np.isinf(layer.r_d[1:]).all() and not layer.has_estimate[1:].any()
    with pytest.raises(ValueError, match="danger-radius"):
        EkfBeliefs(config, EkfParams(), "paper")


def test_ekf_agent_runs_a_sec4_episode_without_nan():
    env = gym.make("VisionAvoidPaper-v1")
    policy = make_agent("ekf", env.unwrapped.config)
    reference = make_agent("reference", env.unwrapped.config)
    obs, info = env.reset(seed=3)
    policy.reset(obs, info)
    reference.reset(obs, info)
    assert set(policy.diagnostics()) == set(reference.diagnostics())
    checked = 0
    while True:
        action = policy.act(obs)
        assert np.all(np.isfinite(action))
        est = policy.diagnostics()["estimates"]
        assert set(est) == {"l_hat", "z_hat", "centre_hat", "r_d_hat", "valid"}
        valid = est["valid"]
        for key in ("l_hat", "z_hat", "centre_hat", "r_d_hat"):
            assert np.all(np.isfinite(est[key][valid]))
        checked += int(valid.sum())
        obs, _, terminated, truncated, info = env.step(action)
        policy.observe_info(info)
        if terminated or truncated:
            break
    assert info["is_success"] and not info["collision"]
    assert checked > 200
    assert any(e["kind"] == "deform" for e in policy.diagnostics()["events"])
