"""Eq. (3): exact arc integration against a fine RK4 reference, and angle wrapping."""

import math

import numpy as np
import pytest
from numba import njit

from vision_avoid_env.core.unicycle import TWO_PI, mod_two_pi
from vision_avoid_env.unicycle import arc_step, wrap_angle


def rk4(x, y, psi, v, r, dt, n=20_000):
    """Fine fixed-step RK4 of Eq. (3) with constant inputs (an independent reference)."""
    h = dt / n
    state = np.array([x, y, psi], dtype=float)

    def f(s):
        return np.array([v * math.cos(s[2]), v * math.sin(s[2]), r])

    for _ in range(n):
        k1 = f(state)
        k2 = f(state + 0.5 * h * k1)
        k3 = f(state + 0.5 * h * k2)
        k4 = f(state + h * k3)
        state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return state


@pytest.mark.parametrize(
    "v, r, dt",
    [
        (1.0, 0.0, 0.05),
        (1.3, 0.7, 0.05),
        (2.0, -1.5, 0.5),
        (0.5, 1e-8, 1.0),
        (1.0, 3.0, 2.0),
        (0.0, 1.0, 0.1),
    ],
)
def test_arc_step_matches_rk4(v, r, dt):
    x, y, psi = 1.0, -2.0, 0.3
    exact = np.array(arc_step(x, y, psi, v, r, dt))
    ref = rk4(x, y, psi, v, r, dt)
    np.testing.assert_allclose(exact, ref, atol=1e-9, rtol=0)


def test_arc_step_straight_line_and_full_circle():
    assert arc_step(0.0, 0.0, 0.0, 2.0, 0.0, 0.5) == (1.0, 0.0, 0.0)
    x, y, psi = arc_step(0.0, 0.0, 0.0, 1.0, 1.0, 2 * math.pi)
    assert abs(x) < 1e-12 and abs(y) < 1e-12 and psi == pytest.approx(2 * math.pi)


def test_wrap_angle_interval():
    a = np.linspace(-20, 20, 10_001)
    w = wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert isinstance(wrap_angle(0.5), float)


def test_scalar_and_array_wrap_agree_bit_for_bit():
    """One compiled function wraps floats and arrays with the same operations."""
    rng = np.random.default_rng(1)
    a = np.concatenate([rng.uniform(-30, 30, 2000), [math.pi, -math.pi, 0.0, 3 * math.pi]])
    np.testing.assert_array_equal([wrap_angle(float(v)) for v in a], wrap_angle(a))


def test_compiled_float_mod_is_numpys_bit_for_bit():
    """The kernels' float ``mod_two_pi`` (no ``fmod`` call below 4 pi) equals ``np.mod`` to the
    last bit, signed zeros and the interval ends included."""
    edges = [0.0, -0.0, TWO_PI, -TWO_PI, 2 * TWO_PI, -2 * TWO_PI, math.pi, -math.pi, 1e-300]
    edges += [np.nextafter(e, d) for e in edges for d in (-math.inf, math.inf)]
    rng = np.random.default_rng(2)
    x = np.concatenate([edges, rng.uniform(-5 * TWO_PI, 5 * TWO_PI, 20_000)])
    compiled = njit(lambda v: mod_two_pi(v))
    got = np.array([compiled(float(v)) for v in x])
    np.testing.assert_array_equal(got.view(np.int64), np.mod(x, TWO_PI).view(np.int64))
