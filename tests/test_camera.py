"""Tests of the camera: Eq. (14), Eq. (17), noise, out-of-frame models (Eq. 33), track slots."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import vision_avoid_env  # noqa: F401  (registers the ids)
from vision_avoid_env.camera import (
    CAMERA_COLUMNS,
    DROPPED,
    FRAMES_PER_DRAW,
    OCCLUDED,
    OUT_OF_FOV,
    OUT_OF_RANGE,
    VISIBLE,
    apply_noise,
    draw_frame_uniforms,
    noise_factors,
    true_angles,
)
from vision_avoid_env.core.camera import measure, true_frames, visibilities
from vision_avoid_env.core.layout import N_POSE, PSI, REASON
from vision_avoid_env.dropout import (
    BernoulliDropout,
    MarkovDropout,
    PeriodicDropout,
)
from vision_avoid_env.unicycle import arc_step, wrap_angle

# ---------------------------------------------------------------------------------------------
# Eq. (14)


def _body_frame(x, y, psi, centres):
    """Obstacle centres in the robot's body frame, as complex numbers (x forward, y left)."""
    rel = (centres[:, 0] - x) + 1j * (centres[:, 1] - y)
    return rel * np.exp(-1j * psi)


def test_eq14_against_body_frame_rotation():
    x, y, psi = 1.5, -0.5, 0.7
    # ahead-left, ahead-right, behind-left, behind-right, exactly behind, exactly left
    body = np.array([3 + 1j, 3 - 1j, -2 + 0.5j, -2 - 0.5j, -4 + 0j, 0 + 2j])
    world = x + 1j * y + body * np.exp(1j * psi)
    centres = np.column_stack([world.real, world.imag])
    radii = np.array([0.5, 1.0, 0.3, 2.0, 1.0, 0.7])
    alpha, beta, z = true_angles(x, y, psi, centres, radii)

    rel = _body_frame(x, y, psi, centres)
    np.testing.assert_allclose(rel, body, atol=1e-12)
    # body-frame angle of the obstacle is lambda - psi = -beta
    expected_beta = -np.angle(rel)
    np.testing.assert_allclose(wrap_angle(beta - expected_beta), 0.0, atol=1e-12)
    np.testing.assert_allclose(z, np.abs(body), rtol=1e-12)
    np.testing.assert_allclose(alpha, 2 * np.arctan(radii / np.abs(body)), rtol=1e-12)
    # sign convention: left (body y > 0) has beta < 0, right has beta > 0, behind |beta| > pi/2
    assert beta[0] < 0 < beta[1]
    assert beta[5] == pytest.approx(-np.pi / 2)
    assert np.all(np.abs(beta[2:5]) > np.pi / 2)
    assert abs(beta[4]) == pytest.approx(np.pi)
    assert np.all((beta > -np.pi) & (beta <= np.pi))


def _tangent_points(centre, radius):
    """Tangent points from the origin to a circle: intersection with the Thales circle on 0-C."""
    d = np.hypot(*centre)
    # circle 1: centre C, radius L; circle 2: centre C/2, radius d/2 (right angle at the tangent)
    m = centre / 2.0
    rm = d / 2.0
    dist = np.hypot(*(m - centre))  # = d / 2
    a = (radius**2 - rm**2 + dist**2) / (2 * dist)
    h = math.sqrt(radius**2 - a**2)
    base = centre + a * (m - centre) / dist
    perp = np.array([-(m - centre)[1], (m - centre)[0]]) / dist
    return base + h * perp, base - h * perp


@pytest.mark.parametrize("psi", [0.0, 1.0, -2.5])
def test_circle_geometry_is_tangent_line_angle(psi):
    rng = np.random.default_rng(3)
    centres = rng.uniform(-6, 6, size=(20, 2))
    radii = rng.uniform(0.1, 1.5, size=20)
    keep = np.hypot(centres[:, 0], centres[:, 1]) > radii + 0.05
    centres, radii = centres[keep], radii[keep]
    alpha, _, _ = true_angles(0.0, 0.0, psi, centres, radii, geometry="circle")
    for a, c, r in zip(alpha, centres, radii, strict=True):
        t1, t2 = _tangent_points(c, r)
        assert np.dot(t1, t1 - c) == pytest.approx(0.0, abs=1e-9)  # really tangent
        cos_angle = np.dot(t1, t2) / (np.linalg.norm(t1) * np.linalg.norm(t2))
        assert a == pytest.approx(math.acos(cos_angle), rel=1e-9)


def test_geometries_inside_and_at_the_centre():
    centres = np.array([[0.5, 0.0], [0.0, 0.0], [10.0, 0.0]])
    radii = np.array([1.0, 1.0, 1.0])
    circle, _, _ = true_angles(0.0, 0.0, 0.0, centres, radii, geometry="circle")
    paper, _, _ = true_angles(0.0, 0.0, 0.0, centres, radii, geometry="paper")
    assert circle[0] == np.pi and circle[1] == np.pi
    assert paper[1] == np.pi
    assert paper[0] == pytest.approx(2 * math.atan(2.0))
    # far away both tend to 2 L / z, circle slightly larger (asin > atan)
    assert circle[2] > paper[2]
    assert circle[2] == pytest.approx(0.2, rel=2e-3)


def test_unknown_geometry():
    with pytest.raises(ValueError, match="geometry"):
        true_angles(0, 0, 0, np.zeros((1, 2)) + 3, np.ones(1), geometry="sphere")


# ---------------------------------------------------------------------------------------------
# Eq. (17)


def test_eq17_finite_differences_along_a_trajectory():
    v, r, dt, steps = 1.0, 0.15, 1e-3, 6000
    centres = np.array([[4.0, -2.0], [2.0, 5.0], [-3.0, 1.0]])
    radii = np.array([1.0, 0.5, 2.0])
    x, y, psi = 0.0, 0.0, 0.0
    alphas, betas = [], []
    for _ in range(steps + 1):
        a, b, _ = true_angles(x, y, psi, centres, radii)
        alphas.append(a)
        betas.append(b)
        x, y, psi = arc_step(x, y, psi, v, r, dt)
    alpha, beta = np.array(alphas), np.array(betas)
    assert np.all(alpha < np.pi / 2)  # z > L: the robot never reaches an obstacle

    alpha_fd = (alpha[2:] - alpha[:-2]) / (2 * dt)
    beta_fd = wrap_angle(beta[2:] - beta[:-2]) / (2 * dt)
    a, b = alpha[1:-1], beta[1:-1]
    theta = 1.0 / radii
    f1 = 2 * v * np.sin(a / 2) ** 2 * np.cos(b)
    f2 = v * np.tan(a / 2) * np.sin(b)
    alpha_dot = theta * f1
    beta_dot = theta * f2 + r
    # pointwise relative 1e-4 (measured ~2e-7); the absolute floor is far below the signals'
    # smallest sampled magnitude (~2e-6 rad/s, near the zero of cos beta)
    np.testing.assert_allclose(alpha_fd, alpha_dot, rtol=1e-4, atol=1e-10)
    np.testing.assert_allclose(beta_fd, beta_dot, rtol=1e-4, atol=1e-10)
    # and the derived range rate z' = -v cos beta
    zs = 1.0 / np.tan(alpha / 2) * radii
    z_fd = (zs[2:] - zs[:-2]) / (2 * dt)
    np.testing.assert_allclose(z_fd, -v * np.cos(b), atol=1e-5)


# ---------------------------------------------------------------------------------------------
# Noise


def _noise_inputs(n, seed=0):
    rng = np.random.default_rng(seed)
    alpha = rng.uniform(0.05, 2.5, n)
    beta = rng.uniform(0.1, 2.8, n) * rng.choice([-1.0, 1.0], n)
    return alpha, beta


def test_uniform_noise_statistics():
    level, n = 0.01, 100_000  # 2 n = 200k draws
    alpha, beta = _noise_inputs(n)
    alpha_m, beta_m = apply_noise(alpha, beta, np.random.default_rng(1), "uniform", level)
    e = np.concatenate([alpha_m / alpha - 1, beta_m / beta - 1])
    sigma = level / math.sqrt(3)
    assert abs(e.mean()) < 4 * sigma / math.sqrt(e.size)
    assert e.std() == pytest.approx(sigma, rel=0.01)
    assert np.all(np.abs(e) <= level * (1 + 1e-9))
    assert e.min() < -0.999 * level and e.max() > 0.999 * level
    assert abs(np.corrcoef(alpha_m / alpha, beta_m / beta)[0, 1]) < 0.01  # independent


def test_gaussian_noise_statistics():
    level, n = 0.01, 100_000
    alpha, beta = _noise_inputs(n)
    alpha_m, beta_m = apply_noise(alpha, beta, np.random.default_rng(2), "gaussian", level)
    e = np.concatenate([alpha_m / alpha - 1, beta_m / beta - 1])
    assert abs(e.mean()) < 4 * level / math.sqrt(e.size)
    assert e.std() == pytest.approx(level, rel=0.01)
    assert np.mean(np.abs(e) < level) == pytest.approx(0.682689, abs=0.005)  # normal shape
    assert abs(np.corrcoef(alpha_m / alpha, beta_m / beta)[0, 1]) < 0.01


def test_noise_clips_alpha_and_wraps_beta():
    n = 10_000
    alpha = np.full(n, 3.1)
    beta = np.full(n, 3.1)
    alpha_m, beta_m = apply_noise(alpha, beta, np.random.default_rng(4), "uniform", 0.05)
    assert np.all((alpha_m >= 0) & (alpha_m <= np.pi)) and np.any(alpha_m == np.pi)
    assert np.all((beta_m > -np.pi) & (beta_m <= np.pi)) and np.any(beta_m < 0)
    unwrapped = np.where(beta_m < 0, beta_m + 2 * np.pi, beta_m)
    assert np.all(np.abs(unwrapped / beta - 1) <= 0.05 * (1 + 1e-9))


@pytest.mark.parametrize("model", ["none", "uniform", "gaussian"])
def test_noise_draw_count_is_fixed(model):
    n = 7
    alpha, beta = _noise_inputs(n)
    rng = np.random.default_rng(5)
    reference = np.random.default_rng(5)
    apply_noise(alpha, beta, rng, model, 0.01)
    reference.random(2 * n)
    assert rng.random() == reference.random()


def test_noise_none_and_zero_level_are_exact():
    alpha, beta = _noise_inputs(50)
    for model, level in (("none", 0.3), ("uniform", 0.0), ("gaussian", 0.0)):
        alpha_m, beta_m = apply_noise(alpha, beta, np.random.default_rng(0), model, level)
        np.testing.assert_array_equal(alpha_m, alpha)
        np.testing.assert_allclose(beta_m, beta, rtol=0, atol=2e-15)  # wrap may round an ulp


def test_unknown_noise_model():
    with pytest.raises(ValueError, match="noise model"):
        apply_noise(np.ones(2), np.ones(2), np.random.default_rng(), "laplace", 0.01)


# ---------------------------------------------------------------------------------------------
# Natural visibility: range, field of view, occlusion


def _reasons(centres, radii, fov=2 * np.pi, sensor_range=5.0, occlusion=True, psi=0.0):
    """The core's reason codes of obstacles seen from the origin with heading ``psi``."""
    centres, radii = np.array(centres, float).reshape(-1, 2), np.array(radii, float)
    obstacles = np.column_stack([centres, radii])
    n = radii.size
    one, counts, pose = np.zeros(1, dtype=np.int64), np.array([n]), np.zeros((1, N_POSE))
    obstacles, truth = obstacles[None], np.zeros((1, 4, n))  # (one episode, at the origin)
    pose[0, PSI] = psi
    true_frames(one, pose, counts, obstacles, 0, sensor_range, truth)
    half = 0.5 * fov if fov < 2 * np.pi else np.inf
    visibilities(one, pose, counts, obstacles, sensor_range, half, occlusion, truth)
    return truth[0, REASON].astype(np.int8)


def _polar(beta, z):
    """Centres at bearing ``beta`` (heading 0: lambda = -beta) and range ``z``."""
    beta, z = np.asarray(beta, float), np.asarray(z, float)
    return np.column_stack([z * np.cos(-beta), z * np.sin(-beta)])


def test_field_of_view_edges():
    fov = np.pi / 2
    beta = np.array([0.785, -0.785, 0.786, -0.786, 0.0, np.pi])
    centres = _polar(beta, np.full(6, 3.0))
    reason = _reasons(centres, np.full(6, 0.1), fov, occlusion=False)
    np.testing.assert_array_equal(reason, [0, 0, OUT_OF_FOV, OUT_OF_FOV, 0, OUT_OF_FOV])
    # omnidirectional: even straight behind is in view
    reason = _reasons(centres, np.full(6, 0.1), 2 * np.pi, occlusion=False)
    assert np.all(reason == VISIBLE)


def test_field_of_view_through_true_angles():
    # robot heading +y; obstacle 44.9 deg to its right and 45.1 deg to its left, fov 90 deg
    psi = np.pi / 2
    angles = np.radians([90.0 - 44.9, 90.0 + 45.1])  # line-of-sight angles lambda
    centres = 3.0 * np.column_stack([np.cos(angles), np.sin(angles)])
    _, beta, z = true_angles(0.0, 0.0, psi, centres, np.full(2, 0.2))
    assert beta[0] > 0 > beta[1]  # right, left
    reason = _reasons(centres, np.full(2, 0.2), np.pi / 2, psi=psi)
    np.testing.assert_array_equal(reason, [VISIBLE, OUT_OF_FOV])


def test_range_edge_and_priority():
    centres = _polar([0.0, 0.0, 3.0], [5.0, 5.0 + 1e-9, 7.0])
    reason = _reasons(centres, np.full(3, 0.5), np.pi / 2)
    # out of range beats out of FOV
    np.testing.assert_array_equal(reason, [VISIBLE, OUT_OF_RANGE, OUT_OF_RANGE])


_visibility_at_origin = _reasons


def test_occlusion_by_nearer_obstacle():
    half = math.asin(0.5 / 2.0)  # nearer obstacle at 2 m, L = 0.5
    inside, outside = half - 0.005, half + 0.005
    centres = [
        [2.0, 0.0],  # occluder
        [4.0, 0.0],  # straight behind it
        [4.0 * math.cos(inside), 4.0 * math.sin(inside)],  # just inside its half-angle
        [4.0 * math.cos(outside), -4.0 * math.sin(outside)],  # just outside (other side)
    ]
    reason = _visibility_at_origin(centres, [0.5, 0.3, 0.3, 0.3])
    np.testing.assert_array_equal(reason, [VISIBLE, OCCLUDED, OCCLUDED, VISIBLE])
    reason = _visibility_at_origin(centres, [0.5, 0.3, 0.3, 0.3], occlusion=False)
    assert np.all(reason == VISIBLE)


def test_occlusion_uses_circle_half_angle_not_paper_alpha():
    # atan(L/z) = 0.2450 < asin(L/z) = 0.2527 for L/z = 0.25: a centre at 0.249 rad is hidden
    centres = [[2.0, 0.0], [4.0 * math.cos(0.249), 4.0 * math.sin(0.249)]]
    reason = _visibility_at_origin(centres, [0.5, 0.3])
    np.testing.assert_array_equal(reason, [VISIBLE, OCCLUDED])


def test_farther_obstacle_never_occludes_and_chains():
    # a huge farther obstacle does not hide a small nearer one; a chain hides both behind
    reason = _visibility_at_origin([[1.0, 0.0], [4.0, 0.0]], [0.1, 3.0])
    np.testing.assert_array_equal(reason, [VISIBLE, OCCLUDED])
    reason = _visibility_at_origin([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]], [0.2, 0.2, 0.2])
    np.testing.assert_array_equal(reason, [VISIBLE, OCCLUDED, OCCLUDED])
    # equal distance: neither hides the other
    reason = _visibility_at_origin([[3.0, 0.1], [3.0, -0.1]], [0.5, 0.5])
    np.testing.assert_array_equal(reason, [VISIBLE, VISIBLE])


def test_occluder_must_be_in_range_not_in_view():
    # occluder out of the field of view (beta = 0.85 > pi/4) covers the farther centre's
    # direction (beta = 0.75, inside): its disc reaches into the view and hides it
    centres = [
        [2.0 * math.cos(0.85), -2.0 * math.sin(0.85)],
        [4.0 * math.cos(0.75), -4.0 * math.sin(0.75)],
    ]
    reason = _visibility_at_origin(centres, [1.0, 0.3], fov=np.pi / 2)
    np.testing.assert_array_equal(reason, [OUT_OF_FOV, OCCLUDED])
    # an out-of-range obstacle is not occluded: its reason stays OUT_OF_RANGE
    reason = _visibility_at_origin([[2.0, 0.0], [6.0, 0.0]], [1.0, 0.3])
    np.testing.assert_array_equal(reason, [VISIBLE, OUT_OF_RANGE])


# ---------------------------------------------------------------------------------------------
# Camera


def _obstacles():
    centres = np.array([[3.0, 0.5], [6.0, -1.0], [1.0, 3.0], [-2.0, -1.0], [20.0, 0.0]])
    radii = np.array([0.5, 1.0, 0.4, 0.6, 2.0])
    return centres, radii


def _env_at_origin(centres, radii, **camera):
    """An env whose robot starts at the origin heading +x, among the given obstacles."""
    env = gym.make("VisionAvoid-v1", camera=camera).unwrapped
    scenario = {"waypoints": [(0, 0, 0), (40, 0, 0)], "centres": centres, "radii": radii}
    return env, {"scenario": scenario}


def _camera(obs, n_slots):
    return obs["camera"].reshape(n_slots, 5)


def test_camera_frame_noise_free_matches_truth():
    centres, radii = _obstacles()
    camera = {"dropout": {"kind": "none"}, "noise": {"model": "none"}, "n_slots": 4}
    env, options = _env_at_origin(centres, radii, fov_deg=180.0, **camera)
    obs, info = env.reset(seed=0, options=options)
    truth = info["privileged"]
    alpha, beta, z = true_angles(0.0, 0.0, 0.0, centres, radii)
    np.testing.assert_array_equal(truth["alpha"], alpha)
    np.testing.assert_array_equal(truth["beta"], beta)
    np.testing.assert_array_equal(truth["range"], z)
    np.testing.assert_array_equal(
        truth["reason"], [VISIBLE, OUT_OF_RANGE, VISIBLE, OUT_OF_FOV, OUT_OF_RANGE]
    )
    np.testing.assert_array_equal(truth["slot_obstacle"], [0, 2, -1, -1])
    assert CAMERA_COLUMNS == ("s", "alpha", "beta", "time_since_seen", "track_age")
    rows = _camera(obs, 4)
    expected = [
        [1.0, alpha[0], beta[0], 0.0, 0.0],
        [1.0, alpha[2], beta[2], 0.0, 0.0],
        [0.0, 0.0, 0.0, 10.0, 0.0],
        [0.0, 0.0, 0.0, 10.0, 0.0],
    ]
    np.testing.assert_array_equal(rows, np.array(expected, dtype=np.float32))


def test_camera_dropped_and_held_slot():
    centres, radii = _obstacles()
    always = {"kind": "bernoulli", "probability": 1.0}
    env, options = _env_at_origin(centres, radii, dropout=always, n_slots=4)
    obs, info = env.reset(seed=0, options=options)
    np.testing.assert_array_equal(
        info["privileged"]["reason"], [DROPPED, OUT_OF_RANGE, DROPPED, DROPPED, OUT_OF_RANGE]
    )
    assert not _camera(obs, 4)[:, 0].any()
    np.testing.assert_array_equal(info["privileged"]["slot_obstacle"], [-1, -1, -1, -1])

    # bound slot whose obstacle is then dropped: s = 0, angles zeroed, slot kept
    half = {"kind": "periodic", "period": 1.0, "fraction": 0.5}
    env, options = _env_at_origin(centres[:1], radii[:1], dropout=half, n_slots=4)
    obs, info = env.reset(seed=1, options=options)
    frames = [(obs, info)]
    for _ in range(19):  # at rest: speed v_min = 0, yaw rate 0
        obs, _, _, _, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
        frames.append((obs, info))
    s = np.array([_camera(o, 4)[0, 0] for o, _ in frames])
    assert s.sum() == 10
    for o, i in frames[int(np.argmax(s)) :]:
        row, truth = _camera(o, 4)[0], i["privileged"]
        assert truth["slot_obstacle"][0] == 0
        if row[0] == 0:
            assert row[1] == 0 and row[2] == 0 and truth["reason"][0] == DROPPED
        else:
            assert row[1] == pytest.approx(truth["alpha"][0], rel=0.0101)


def test_camera_draws_the_same_numbers_whatever_is_visible():
    centres, radii = _obstacles()
    states = []
    for far in (0.0, 100.0):  # some visible / none visible
        camera = {
            "dropout": {"kind": "bernoulli", "probability": 0.2},
            "noise": {"model": "gaussian"},
        }
        env, options = _env_at_origin(centres + far, radii, **camera)
        env.reset(seed=9, options=options)
        for _ in range(5):
            env.step(np.array([-1.0, 0.0], dtype=np.float32))
        states.append(env.np_random.random())
    assert states[0] == states[1]


def test_frames_draw_their_numbers_in_blocks():
    centres, radii = _obstacles()
    n = radii.size
    env, options = _env_at_origin(centres, radii, dropout={"kind": "markov"})
    reference = np.random.default_rng(3)
    env.reset(seed=3, options=options)  # the first frame draws a block of FRAMES_PER_DRAW frames
    reference.random(n)  # the Markov chains' initial states
    reference.random((FRAMES_PER_DRAW, 3, n))
    assert env.np_random.random() == reference.random()
    env.reset(seed=3, options=options)
    rest = np.array([-1.0, 0.0], dtype=np.float32)
    for _ in range(FRAMES_PER_DRAW - 1):  # frames 2 .. K: the first block
        env.step(rest)
    reference = np.random.default_rng(3)
    reference.random(n + 3 * n * FRAMES_PER_DRAW)
    probe = env.get_state()
    assert env.np_random.random() == reference.random()
    env.set_state(probe)
    env.step(rest)  # frame K + 1 draws the second block
    reference = np.random.default_rng(3)
    reference.random(n + 2 * 3 * n * FRAMES_PER_DRAW)
    assert env.np_random.random() == reference.random()


def test_noise_factors_of_a_block_are_those_of_apply_noise():
    alpha, beta = _noise_inputs(6)
    for model in ("uniform", "gaussian"):
        block = draw_frame_uniforms(np.random.default_rng(2), 6, model, 0.05)
        factors = np.random.default_rng(2).random((FRAMES_PER_DRAW, 3, 6))[0, :2]
        noise_factors(factors, model, 0.05)
        np.testing.assert_array_equal(block[0, :2], factors)
        measured = [measure(*args) for args in zip(alpha, beta, block[0, 0], block[0, 1])]
        want = apply_noise(alpha, beta, np.random.default_rng(2), model, 0.05)
        np.testing.assert_array_equal(np.array(measured).T, want)


def test_dropout_advance_with_given_uniforms_equals_step():
    for make in (
        lambda: BernoulliDropout(0.05, p=0.3),
        lambda: MarkovDropout(0.05),
        lambda: PeriodicDropout(0.05),
    ):
        model, twin = make(), make()
        a, b = np.random.default_rng(5), np.random.default_rng(5)
        model.reset(a, 7)
        twin.reset(b, 7)
        for _ in range(50):
            np.testing.assert_array_equal(model.step(a), twin.advance(b.random(7)))


def _bearing_form(centres, radii, fov, sensor_range=5.0):
    """The visibility rule in its bearing form (an independent statement of it)."""
    alpha, beta, z = true_angles(0.0, 0.0, 0.0, centres, radii)
    in_range = z <= sensor_range
    reason = np.where(in_range, VISIBLE, OUT_OF_RANGE)
    reason[in_range & (np.abs(beta) > fov / 2)] = OUT_OF_FOV
    half_angle = np.arcsin(np.minimum(radii / z, 1.0))
    for j in np.flatnonzero(reason == VISIBLE):
        sep = np.abs(wrap_angle(beta - beta[j]))
        if np.any(in_range & (z < z[j]) & (sep < half_angle)):
            reason[j] = OCCLUDED
    return reason


@pytest.mark.parametrize("fov", [2 * np.pi, np.radians(100.0)])
def test_visibility_matches_the_bearing_form(fov):
    rng = np.random.default_rng(8)
    occluded = 0
    for _ in range(300):
        centres = rng.uniform(-6.0, 6.0, (6, 2))
        radii = rng.uniform(0.2, 1.5, 6)
        keep = np.hypot(centres[:, 0], centres[:, 1]) > radii + 0.1
        centres, radii = centres[keep], radii[keep]
        reason = _reasons(centres, radii, fov)
        np.testing.assert_array_equal(reason, _bearing_form(centres, radii, fov))
        occluded += np.count_nonzero(reason == OCCLUDED)
    assert occluded > 20


def test_an_obstacle_outside_the_view_still_occludes():
    # Heading +x with a 60 deg view. A nearer disc (radius 1.2 at 2 m, 35 deg to the left: its
    # centre is outside the view) covers the direction of a farther one at 4 m, 25 deg left.
    angles = np.radians([35.0, 25.0])
    centres = np.column_stack([np.cos(angles), np.sin(angles)]) * np.array([[2.0], [4.0]])
    radii = np.array([1.2, 0.3])
    reason = _reasons(centres, radii, np.radians(60.0))
    np.testing.assert_array_equal(reason, [OUT_OF_FOV, OCCLUDED])
    env, options = _env_at_origin(centres, radii, fov_deg=60.0, noise={"model": "none"})
    obs, info = env.reset(seed=0, options=options)
    np.testing.assert_array_equal(info["privileged"]["reason"], [OUT_OF_FOV, OCCLUDED])
    assert not obs["camera"].reshape(-1, 5)[:, 0].any()
