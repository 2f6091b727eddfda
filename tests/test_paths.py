"""Paths: quintic segments (G2 joins), arclength tables, interpolation error, projection."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from vision_avoid_env.core.tracking import path_table, preview, track
from vision_avoid_env.paths import Path, Waypoint, quintic_segment


def _eval_quintic(coeffs, u):
    """Position, first and second derivatives (each (len(u), 2)) of a quintic segment at ``u``
    (NumPy's polynomial routines: a check independent of the core's kernels)."""
    poly = np.polynomial.polynomial
    return tuple(
        np.stack([poly.polyval(u, poly.polyder(c, order)) for c in coeffs], axis=-1)
        for order in range(3)
    )


class PathTable:
    """The core's tracking kernels on one path's table."""

    def __init__(self, path):
        self.path, self.table = path, path_table(path.x, path.y, path.psi)[None]  # (one episode)

    def track(self, x, y, s):
        s, cross, heading, missing = track(
            self.table, 0, self.path.x.size - 2, self.path.ds, x, y, s
        )
        assert missing == -1  # (a whole table)
        return s, cross, heading

    def preview(self, x, y, psi, s, distances):
        out = np.empty((1, 2 * distances.size))
        p = self.path
        args = (p.x.size - 2, p.ds, p.length, x, y, math.cos(psi), math.sin(psi), s, distances)
        assert preview(self.table, 0, *args, out, 0) == -1
        return out[0]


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


# ---------------------------------------------------------------------------------------------
# Tabulation accuracy and the env's tracked projection (the core's tracking kernels)


def test_table_points_lie_on_the_quintics_at_uniform_arclength():
    a, b = Waypoint(0.0, 0.0, 0.2, 0.05), Waypoint(12.0, 4.0, -0.4, -0.1)
    path = Path.from_waypoints([a, b])
    coeffs = quintic_segment(a, b)
    u = np.linspace(0.0, 1.0, 400_001)
    dense, d1, _ = _eval_quintic(coeffs, u)
    # arclength of the dense curve at each parameter (trapezoid on 4e5 intervals, error ~1e-10 m)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    s_dense = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))))
    assert path.length == pytest.approx(s_dense[-1], abs=1e-6)
    x = np.interp(path.s, s_dense, dense[:, 0])
    y = np.interp(path.s, s_dense, dense[:, 1])
    assert np.max(np.hypot(path.x - x, path.y - y)) < 1e-5  # labels within 10 um of arclength
    np.testing.assert_allclose(np.unwrap(path.psi), path.psi)  # continuous heading
    # the heading (interpolated between the arclength nodes) is the tangent's direction
    tangent = np.arctan2(np.interp(path.s, s_dense, d1[:, 1]), np.interp(path.s, s_dense, d1[:, 0]))
    assert np.max(np.abs(path.psi - tangent)) < 1e-5


def test_a_table_computed_as_the_robot_reads_it_equals_the_path_loaded_whole():
    """A procedural episode's table is computed sample by sample as the robot reads it; an
    episode on the same scenario passed whole (its path's samples) moves, tracks, previews and
    scores the same, bit for bit (the camera's numbers differ: no procedural draw precedes them).
    The lazy env's table is reused: each episode follows others, procedural and tabulated (the
    paper's path, written whole), whose samples a load must mark as not computed."""
    import gymnasium as gym

    from vision_avoid_env.scenarios import Scenario, paper_scenario

    lazy, whole = (gym.make("VisionAvoid-v1").unwrapped for _ in range(2))
    rng = np.random.default_rng(0)
    for seed in range(5):
        if seed == 2:  # a tabulated path in the lazy env's table, driven along a while
            lazy.reset(options={"scenario": paper_scenario()})
            ended = False
            while not ended:
                ended = any(lazy.step(np.array([1.0, 0.0]))[2:4])
        _, info = lazy.reset(seed=seed)
        path = info["path"]  # (its samples computed now, as an agent reading them)
        whole_path = Path(path.x, path.y, path.psi, path.kappa, path.ds)
        scenario = Scenario(whole_path, lazy.scenario.centres, lazy.scenario.radii)
        whole.reset(seed=seed, options={"scenario": scenario})
        done = False
        while not done:
            action = rng.uniform(-1.0, 1.0, 2)
            a, b = lazy.step(action), whole.step(action)
            for part in ("ego", "path"):
                np.testing.assert_array_equal(a[0][part], b[0][part])
            assert a[1:4] == b[1:4]  # reward, terminated, truncated
            for key in ("cross_track_error", "progress", "clearance", "rewards"):
                assert a[4][key] == b[4][key]
            done = a[2] or a[3]


def _offset_track(path, offset, step=0.05):
    """Points beside ``path`` at a smoothly varying lateral offset, every ``step`` m."""
    s = np.arange(0.0, path.length, step)
    x, y, psi, _ = path.at(s)
    return s, x - offset(s) * np.sin(psi), y + offset(s) * np.cos(psi)


@pytest.mark.parametrize("offset", [0.0, 0.8, -1.5])
def test_tracked_projection_is_a_closest_point_of_the_polyline(offset):
    path = Path.from_waypoints([(0, 0, 0, 0), (10, 5, 1.0, 0.0), (16, 14, 1.6, 0.0)])
    table = PathTable(path)
    s_true, xs, ys = _offset_track(path, lambda s: offset * np.cos(s / 3.0))
    s = 0.0
    for k in range(s_true.size):
        s, cross, heading = table.track(xs[k], ys[k], s)
        j = min(int(s / path.ds), path.x.size - 2)
        t = s / path.ds - j
        ex, ey = path.x[j + 1] - path.x[j], path.y[j + 1] - path.y[j]
        qx, qy = path.x[j] + t * ex, path.y[j] + t * ey
        dx, dy = xs[k] - qx, ys[k] - qy
        if 1e-6 < t < 1.0 - 1e-6:  # an orthogonal foot point (else a vertex of the polyline)
            assert abs(dx * ex + dy * ey) < 1e-12
            # signed distance to the segment's line, positive to the left
            assert cross == pytest.approx((ex * dy - ey * dx) / np.hypot(ex, ey), abs=1e-12)
        assert heading == pytest.approx(path.at(s)[2], abs=1e-12)
        # as close as the windowed closest-point search, up to the turn at a vertex (on a bend's
        # inner side the polyline has two feet near a vertex; the tracked one may be either)
        best = path.project(xs[k], ys[k], s_hint=s, window=1.0)
        bx, by, _, _ = path.at(best.s)
        turn = np.abs(path.kappa).max() * path.ds**2  # segment length x turn angle
        assert math.hypot(dx, dy) - math.hypot(xs[k] - bx, ys[k] - by) < turn
        assert s == pytest.approx(best.s, abs=path.ds)
        assert s == pytest.approx(s_true[k], abs=2e-3)


def test_tracked_projection_does_not_jump_branches():
    path = Path.from_waypoints([(0, 0, 0), (10, 0, 0), (10, 3, math.pi), (0, 3, math.pi)])
    table = PathTable(path)
    s = 0.0
    for x in np.arange(0.0, 5.0, 0.05):  # along the first branch, 1.7 m to its left
        s, cross, _ = table.track(x, 1.7, s)
    assert s == pytest.approx(x, abs=1e-9) and cross == pytest.approx(1.7)


def test_preview_is_the_path_ahead_in_the_robot_frame():
    rng = np.random.default_rng(4)
    path = Path.from_waypoints([(0, 0, 0), (8, 0, 0.3), (14, 5, 1.2)])
    table = PathTable(path)
    distances = np.arange(1.0, 9.0)
    for _ in range(200):
        s = rng.uniform(0, path.length)
        px, py, _, _ = path.at(s)
        x, y, psi = px + rng.normal(0, 0.5), py + rng.normal(0, 0.5), rng.uniform(-np.pi, np.pi)
        reference = path.preview(x, y, psi, s, distances)  # clipped at the end of the path
        np.testing.assert_allclose(
            table.preview(x, y, psi, s, distances), reference.reshape(-1), atol=1e-12
        )


@pytest.mark.parametrize(
    "waypoints",
    [
        [(0, 0, 0), (np.nan, 0, 0)],
        [(0, 0, 0), (10, 0, math.inf)],
        [("a", 0, 0), (10, 0, 0)],
        [(0, 0), (10, 0, 0)],
        [(0, 0, 0, 0, 0), (10, 0, 0)],
        [Waypoint(0, 0, 0), Waypoint(10, float("nan"), 0)],
    ],
)
def test_bad_waypoints_are_one_line_errors(waypoints):
    with pytest.raises(ValueError, match=r"a waypoint is \(x, y, psi\[, kappa\]\) of finite"):
        Path.from_waypoints(waypoints)


@pytest.mark.parametrize("ds", [0.0, -0.02, math.nan, math.inf])
def test_bad_table_spacing_is_a_one_line_error(ds):
    with pytest.raises(ValueError, match="ds must be positive and finite"):
        Path.from_waypoints([(0, 0, 0), (10, 0, 0)], ds=ds)
