"""Paths: quintic segments (G2 joins), arclength tables, interpolation error, projection."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from vision_avoid_env.paths import Path, Waypoint, _eval_quintic, quintic_segment


def test_quintic_segment_matches_end_conditions():
    a, b = Waypoint(0.0, 0.0, 0.2, 0.05), Waypoint(10.0, 3.0, -0.4, -0.1)
    c = quintic_segment(a, b)
    p, d1, d2 = _eval_quintic(c, np.array([0.0, 1.0]))
    for k, w in enumerate((a, b)):
        assert p[k] == pytest.approx([w.x, w.y])
        assert math.atan2(d1[k, 1], d1[k, 0]) == pytest.approx(w.psi)
        kappa = (d1[k, 0] * d2[k, 1] - d1[k, 1] * d2[k, 0]) / np.hypot(*d1[k]) ** 3
        assert kappa == pytest.approx(w.kappa)


def test_arclength_of_a_quintic_against_quadrature():
    a, b = Waypoint(0.0, 0.0, 0.0), Waypoint(12.0, 4.0, 0.5, 0.02)
    c = quintic_segment(a, b)

    def speed(u):
        return float(np.hypot(*_eval_quintic(c, np.array([u]))[1][0]))

    exact, _ = quad(speed, 0.0, 1.0, epsabs=1e-12)
    assert Path.from_waypoints([a, b]).length == pytest.approx(exact, abs=1e-3)


def test_circle_length_and_curvature():
    radius = 7.0
    t = np.linspace(0.0, math.pi, 20_001)
    path = Path.from_poses(radius * np.sin(t), radius * (1 - np.cos(t)), t)
    assert path.length == pytest.approx(radius * math.pi, rel=1e-6)
    np.testing.assert_allclose(path.kappa[5:-5], 1.0 / radius, rtol=1e-4)
    np.testing.assert_allclose(path.psi, path.s / radius, atol=1e-5)


def test_g2_continuity_at_joins():
    path = Path.from_waypoints([(0, 0, 0, 0), (10, 2, 0.3, 0.05), (20, 0, -0.2, -0.02)])
    jumps = np.abs(np.diff(path.kappa))
    assert jumps.max() < 5e-3  # no curvature step at the join
    assert np.abs(np.diff(path.psi)).max() < 2 * path.ds * np.abs(path.kappa).max() + 1e-9


def test_interpolation_error_below_1mm():
    a, b, c = Waypoint(0, 0, 0), Waypoint(15, 1.5, math.atan2(3, 32)), Waypoint(32, 3, 0)
    path = Path.from_waypoints([a, b, c])
    # Independent dense evaluation of the first segment: points must lie on the tabulated path.
    coeffs = quintic_segment(a, b)
    pts, _, _ = _eval_quintic(coeffs, np.linspace(0, 1, 3001))
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate(([0], np.cumsum(seg)))
    x, y, _, _ = path.at(s)
    assert np.max(np.hypot(x - pts[:, 0], y - pts[:, 1])) < 1e-3


def test_projection_and_frenet_errors_on_a_straight_line():
    path = Path.from_waypoints([(0, 0, 0), (20, 0, 0)])
    proj = path.project(7.3, 1.2)
    assert proj.s == pytest.approx(7.3, abs=1e-9)
    assert proj.cross_track == pytest.approx(1.2)
    assert path.project(7.3, -2.0, s_hint=7.0).cross_track == pytest.approx(-2.0)
    s1, y1 = path.frenet_errors(7.3, 1.2, 5.0)
    assert (s1, y1) == pytest.approx((2.3, 1.2))


def test_projection_on_a_curve_is_orthogonal():
    path = Path.from_waypoints([(0, 0, 0, 0), (10, 5, 1.0, 0.0)])
    rng = np.random.default_rng(1)
    for s in rng.uniform(1, path.length - 1, 20):
        x, y, psi, _ = path.at(s)
        off = rng.uniform(-1.0, 1.0)
        qx, qy = x - off * math.sin(psi), y + off * math.cos(psi)
        proj = path.project(qx, qy, s_hint=s)
        assert proj.s == pytest.approx(s, abs=2e-3)
        assert proj.cross_track == pytest.approx(off, abs=1e-3)


def test_local_projection_does_not_jump_branches():
    # A hairpin: the global closest point is on the other branch, the local one stays on this one.
    path = Path.from_waypoints([(0, 0, 0), (10, 0, 0), (10, 3, math.pi), (0, 3, math.pi)])
    s_first = 5.0
    x, y, _, _ = path.at(s_first)
    proj = path.project(x, y + 1.7, s_hint=s_first, window=3.0)
    assert proj.s == pytest.approx(s_first, abs=0.05)


def test_bad_input():
    with pytest.raises(ValueError, match="coincide"):
        Path.from_waypoints([(0, 0, 0), (0, 0, 1)])
    with pytest.raises(ValueError, match="two waypoints"):
        Path.from_waypoints([(0, 0, 0)])
    with pytest.raises(ValueError, match="distinct"):
        Path.from_poses([0, 1, 1], [0, 0, 0], [0, 0, 0])
