"""Performance bounds of the fast estimator and the danger radius, Eqs. (19), (28)-(32), Theorem 1.

Everything here assumes the paper's camera model, Eq. (14) ``alpha = 2 atan(L / z)``, for which the
unknown signal of Eq. (17) is ``omega = theta f = [2 v L cos(beta) / (L^2 + z^2), v sin(beta) / z]``
(``z`` the centre range, ``beta' = r + v sin(beta) / z``, ``z' = -v cos(beta)``).

- :func:`mu_omega`, :func:`d_omega`: the bounds ``|omega| <= mu_omega``, ``|omega'| <= d_omega`` of
  Eq. (19) from speed, yaw-rate and acceleration limits and the smallest range considered.
- :func:`omega_m`, :func:`filter_l1_norm`, :func:`gamma_c`: Eq. (29).
- :func:`gamma_1`, :func:`gamma_2`: Eqs. (28) and (30), with the corrected filter term: the paper's
  ``||1 - C(s)||_L1 ||omega||_Linf`` does not shrink with the bandwidth (``||1 - C||_L1 = 2`` for
  every ``c``: impulse response ``delta - c e^{-ct}``). What does shrink is
  ``||(1 - C(s)) omega||_Linf <= ||1/(s + c)||_L1 ||omega'||_Linf = d_omega / c``, since
  ``1 - C = s / (s + c)``. :func:`gamma_1` uses ``d_omega / c``.
- :func:`danger_radius`: Eq. (31) and the other danger-radius rules, vectorised over slots.
- :func:`theorem1`: Theorem 1 (Eqs. 41-48) for out-of-frame events, reporting which condition fails.
- :func:`dropout_T0_a`: instability bound ``T0`` and ratio ``a`` of a recorded drop-out signal.

The paper calls the asymptotic instability ratio ``alpha``; it is ``a`` here (``alpha`` is the
subtended angle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from baselines.agents.reference.estimator import EstimatorGains

#: Danger-radius rules of :func:`danger_radius` (Remark 2's safety / path-length trade-off).
DANGER_RADIUS_RULES = ("paper", "guaranteed_min", "worst_case", "estimate")


def _check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    ok = value >= 0.0 if allow_zero else value > 0.0
    if not (math.isfinite(value) and ok):
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a {kind} finite number, got {value!r}")
    return value


def _check_sizes(l_min: float, l_max: float, z_min: float) -> tuple[float, float, float]:
    l_min = _check_positive("l_min", l_min)
    l_max = _check_positive("l_max", l_max)
    if l_min > l_max:
        raise ValueError(f"l_min {l_min} exceeds l_max {l_max}")
    return l_min, l_max, _check_positive("z_min", z_min)


def mu_omega(v_max: float, l_min: float, l_max: float, z_min: float) -> float:
    """Bound ``mu_omega`` on ``|omega|``, Eq. (19): ``v_max / z_min`` (rad/s).

    ``|omega|^2 = v^2 [cos^2(beta) (2L / (L^2 + z^2))^2 + sin^2(beta) / z^2]`` is a convex
    combination in ``cos^2(beta)``, so it is at most ``v^2 max((2L / (L^2 + z^2))^2, 1 / z^2)``,
    and ``2 L z <= L^2 + z^2`` makes that ``v^2 / z^2`` (attained at ``beta = +-pi/2``). The bound
    does not depend on ``L``; ``l_min``, ``l_max`` are only validated. ``z_min`` is the smallest
    centre range considered: ``z_min = l_min`` is safe for a robot that does not collide
    (``z >= L >= L_min``).
    """
    v_max = _check_positive("v_max", v_max, allow_zero=True)
    _, _, z_min = _check_sizes(l_min, l_max, z_min)
    return v_max / z_min


def d_omega(
    v_max: float, r_max: float, a_max: float, l_min: float, l_max: float, z_min: float
) -> float:
    """Bound ``d_omega`` on ``|omega'|``, Eq. (19), given ``|v|``, ``|r|``, ``|v'|`` limits.

    For ``|v| <= v_max``, ``|r| <= r_max``, ``|v'| <= a_max``. With ``k(L, z) = 2L / (L^2 + z^2)``,
    ``omega_1 = v cos(beta) k`` and ``omega_2 = v sin(beta) / z``:

    - ``omega_1' = v' cos(beta) k - v sin(beta) beta' k + 4 L z v^2 cos^2(beta) / (L^2 + z^2)^2``,
      so ``|omega_1'| <= k (a + v r + v^2 / z) + 2 v^2 / (L^2 + z^2)`` (as ``2 L z <= L^2 + z^2``);
    - ``omega_2' = v' sin(beta) / z + v r cos(beta) / z + v^2 sin(2 beta) / z^2``, so
      ``|omega_2'| <= (a + v r) / z + v^2 / z^2``.

    Every term decreases with ``z`` and increases with ``v``, ``r``, ``a``, so the bound is taken at
    ``z = z_min`` with ``k`` maximised over ``L in [l_min, l_max]`` (at ``L = clip(z_min, l_min,
    l_max)``), and ``2 / (L^2 + z^2)`` at ``L = l_min``. Returns
    ``sqrt(bound_1^2 + bound_2^2)`` (rad/s^2).
    """
    v = _check_positive("v_max", v_max, allow_zero=True)
    r = _check_positive("r_max", r_max, allow_zero=True)
    a = _check_positive("a_max", a_max, allow_zero=True)
    l_min, l_max, z = _check_sizes(l_min, l_max, z_min)
    l_star = min(max(z, l_min), l_max)
    k = 2.0 * l_star / (l_star**2 + z**2)
    bound_1 = k * (a + v * r + v * v / z) + 2.0 * v * v / (l_min**2 + z**2)
    bound_2 = (a + v * r) / z + v * v / (z * z)
    return math.hypot(bound_1, bound_2)


def omega_m(gains: EstimatorGains, mu: float, d_om: float) -> float:
    """Eq. (29): ``omega_m = 4 mu^2 + 4 mu d_omega lambda_max(P) / lambda_min(Q)`` (``p / q``)."""
    return 4.0 * mu * mu + 4.0 * mu * d_om * gains.p / gains.q


def filter_l1_norm(c: float, a_m: float) -> float:
    """``||C(s) H^{-1}(s)||_L1`` per axis for ``C = c / (s + c)`` and ``H = 1 / (s - a_m)``.

    ``C H^{-1} = c (s - a_m) / (s + c) = c + c (-a_m - c) / (s + c)``: impulse response
    ``c delta(t) + c (-a_m - c) e^{-ct}``, whose L1 norm is ``c + |c + a_m|`` (the integral of
    ``c e^{-ct}`` is 1). For Sec. IV (``c = 50``, ``a_m = -5``): 95.
    """
    return c + abs(c + a_m)


def gamma_c(gains: EstimatorGains, mu: float, d_om: float) -> float:
    """Eq. (29): ``gamma_c = ||C H^{-1}||_L1 sqrt(omega_m / lambda_min(P))``."""
    return filter_l1_norm(gains.c, gains.a_m) * math.sqrt(omega_m(gains, mu, d_om) / gains.p)


def gamma_1(
    t, gains: EstimatorGains, mu: float, d_om: float, *, tracking_term: float | None = None
):
    """Bound ``gamma_1(t)`` on ``|omega_e(t) - omega(t)|``, Eq. (28) with the corrected filter term.

    ``gamma_1(t) = (|omega0| + mu) e^{-ct} + d_omega / c + tracking_term``, where
    ``|omega0| + mu`` bounds the unknown ``|omega_hat(0) - omega(0)|``, ``d_omega / c`` bounds
    ``(1 - C(s)) omega`` (module docstring) and ``tracking_term`` is ``gamma_c / sqrt(Gamma)`` by
    default; pass ``sqrt(Theorem1Result.ultimate_bound(T0))`` for Eq. (49) (target loss).

    Parameters
    ----------
    t : float or ndarray
        Time since the estimator was (re)started (s), e.g. ``FastEstimatorBank.age``. A float
        gives a float (``math`` only: one track per call without numpy overhead).
    """
    if tracking_term is None:
        tracking_term = gamma_c(gains, mu, d_om) / math.sqrt(gains.gamma)
    if isinstance(t, float):
        decay = math.exp(-gains.c * t)
    else:
        decay = np.exp(-gains.c * np.asarray(t, dtype=float))
    return (math.hypot(*gains.omega0) + mu) * decay + d_om / gains.c + tracking_term


def gamma_2(g1, f_norm):
    """Eq. (30): ``gamma_2 = gamma_1 / |f|``; ``inf`` where ``|f| = 0`` (no information).

    Floats ``g1``, ``f_norm`` give a float (one track, no numpy).
    """
    if isinstance(f_norm, float) and isinstance(g1, float):
        return g1 / f_norm if f_norm > 0.0 else math.inf
    g1 = np.asarray(g1, dtype=float)
    f_norm = np.asarray(f_norm, dtype=float)
    positive = f_norm > 0.0
    return np.where(positive, g1 / np.where(positive, f_norm, 1.0), np.inf)


def r_d_hat_paper(l_hat, d: float, l_max: float, g2):
    """Eq. (31): ``R_d_hat = L_hat + d + L_max^2 gamma_2`` (Proposition 1: ``>= R_d``).

    The paper's step ``L_hat L <= L_max^2`` needs ``L_hat <= L_max``; when ``L_hat > L_max`` the
    guarantee still holds because then ``R_d_hat > L_max + d >= R_d`` (for ``L <= L_max``).
    Infinite where ``gamma_2`` is. Floats ``l_hat``, ``g2`` give a float.
    """
    if not (isinstance(l_hat, float) and isinstance(g2, float)):
        l_hat, g2 = np.asarray(l_hat, dtype=float), np.asarray(g2, dtype=float)
    return l_hat + d + l_max * l_max * g2


def danger_radius(rule: str, l_hat, d: float, l_max: float, g2=None, margin: float = 0.0):
    """Estimated danger radius ``R_d_hat`` per slot under one of :data:`DANGER_RADIUS_RULES`.

    - ``"paper"``: Eq. (31), guaranteed, may be infinite or tens of metres (needs ``g2``);
    - ``"guaranteed_min"``: ``min(Eq. 31, L_max + d)``, the smaller of two valid upper bounds, so
      still guaranteed and never above the worst case (needs ``g2``);
    - ``"worst_case"``: ``L_max + d`` (Sec. III's remark);
    - ``"estimate"``: ``L_hat + d + margin``, no guarantee.

    ``l_hat`` and ``g2`` are arrays of shape (n,) (or scalars); returns an ndarray of shape (n,).
    A float ``l_hat`` (and ``g2``) gives a float: one track per call, without numpy overhead.
    """
    one = isinstance(l_hat, float)
    if not one:
        l_hat = np.asarray(l_hat, dtype=float)
    worst = l_max + d
    if rule == "worst_case":
        return worst if one else np.full(l_hat.shape, worst)
    if rule == "estimate":
        return l_hat + d + margin
    if rule in ("paper", "guaranteed_min"):
        if g2 is None:
            raise ValueError(f"danger-radius rule {rule!r} needs gamma_2 (g2)")
        paper = r_d_hat_paper(l_hat, d, l_max, g2)
        if rule == "paper":
            return paper
        return min(paper, worst) if one else np.minimum(paper, worst)
    raise ValueError(f"unknown danger-radius rule {rule!r}; expected one of {DANGER_RADIUS_RULES}")


def md_bound(gains: EstimatorGains, mu: float) -> float:
    """A constant ``M_d`` of Eq. (42): ``|omega_e' - omega_r'| <= 4 c mu`` while ``s = 0``.

    ``omega_e' = c (omega_hat - omega_e)`` and ``omega_r' = c (omega - omega_r)``; all four signals
    stay in the ball of radius ``mu`` (projection, and low-pass filtering of signals in a convex
    ball started inside it), so each difference is at most ``2 mu``.
    """
    return 4.0 * gains.c * mu


@dataclass(frozen=True)
class Theorem1Result:
    """Theorem 1's quantities (Eqs. 41-48); ``None`` where undefined because Eq. (48) is empty.

    Attributes
    ----------
    alpha_1, xi_1, alpha_2, xi_2 : float
        Eqs. (41b), (43b).
    V_Omega : float
        ``4 mu_omega^2``, the region of attraction.
    eps_b_interval : tuple of float
        Eq. (48): ``(0, V_Omega - xi_1 / alpha_1)``; empty when the upper end is ``<= 0``.
    eps_b, V_b, lambda_0, mu, a_star, T0_max : float or None
        The ``eps_b`` used, Eq. (47), Eq. (45), Eq. (46a) ``a* = lambda_0 / (lambda_0 + mu)`` and
        Eq. (46b) ``log(V_Omega / V_b) / (lambda_0 + mu)`` (s).
    admissible : bool
        Eq. (48) holds for ``eps_b`` (then every ``(T0, a)`` with ``a < a*``, ``T0 < T0_max``
        satisfies Eq. 46) and, when :func:`theorem1` was given ``(T0, a)``, Eq. (46) holds too.
    failed_condition : str or None
        Which condition fails when not admissible.
    """

    alpha_1: float
    xi_1: float
    alpha_2: float
    xi_2: float
    V_Omega: float
    eps_b_interval: tuple[float, float]
    eps_b: float | None
    V_b: float | None
    lambda_0: float | None
    mu: float | None
    a_star: float | None
    T0_max: float | None
    admissible: bool
    failed_condition: str | None

    def satisfied_by(self, T0: float, a: float) -> bool:
        """Whether ``(T0, a)`` meets Eq. (46) for this ``eps_b``: ``a < a*``, ``T0 < T0_max``."""
        if self.a_star is None or self.eps_b >= self.eps_b_interval[1]:
            return False
        return bool(a < self.a_star and T0 < self.T0_max)

    def ultimate_bound(self, T0: float) -> float | None:
        """Ultimate bound ``e^{(lambda_0 + mu) T0} V_b`` on ``V`` (None if undefined)."""
        if self.V_b is None:
            return None
        return math.exp((self.lambda_0 + self.mu) * T0) * self.V_b


def _region(ratio, alpha_1, xi_1, alpha_2, xi_2, v_omega, eps_b):
    """``V_b``, ``lambda_0``, ``mu``, ``a*``, ``T0_max`` of Eqs. (45)-(47) (arrays or floats)."""
    v_b = ratio + eps_b
    lam0 = alpha_1 - xi_1 / v_b
    mu = alpha_2 + xi_2 / v_b
    return v_b, lam0, mu, lam0 / (lam0 + mu), np.log(v_omega / v_b) / (lam0 + mu)


def theorem1(
    gains: EstimatorGains,
    mu_om: float,
    d_om: float,
    M_d: float,
    eps_b: float | None = None,
    T0: float | None = None,
    a: float | None = None,
) -> Theorem1Result:
    """Evaluate Theorem 1 (brief target loss) for the estimator gains; never raises on a bad region.

    ``alpha_1 = 2c``, ``xi_1 = 2 c mu_omega gamma_c / sqrt(Gamma)``, ``alpha_2 = 1``,
    ``xi_2 = M_d^2 / 2``, ``V_Omega = 4 mu_omega^2``; Eq. (48) needs
    ``0 < eps_b < V_Omega - xi_1 / alpha_1``. Larger ``eps_b`` raises ``a*`` and lowers ``T0_max``.

    Parameters
    ----------
    gains : EstimatorGains
    mu_om, d_om : float
        ``mu_omega`` and ``d_omega`` of Eq. (19) (:func:`mu_omega`, :func:`d_omega`); ``gamma_c``
        (Eq. 29) needs both.
    M_d : float
        Bound of Eq. (42) (see :func:`md_bound`).
    eps_b : float, optional
        If omitted: with ``T0`` and ``a`` given, the ``eps_b`` of a 2001-point geometric grid over
        the Eq. (48) interval that satisfies Eq. (46) with the largest ``T0_max - T0``; otherwise
        (or if none does) the interval's midpoint.
    T0, a : float, optional
        A drop-out record's instability bound (s) and ratio (:func:`dropout_T0_a`). When given,
        ``admissible`` also requires Eq. (46) and ``failed_condition`` names the part that fails.
    """
    mu_om = _check_positive("mu_omega", mu_om)
    d_om = _check_positive("d_omega", d_om, allow_zero=True)
    M_d = _check_positive("M_d", M_d, allow_zero=True)
    if (T0 is None) != (a is None):
        raise ValueError("give both T0 and a, or neither")
    alpha_1 = 2.0 * gains.c
    xi_1 = 2.0 * gains.c * mu_om * gamma_c(gains, mu_om, d_om) / math.sqrt(gains.gamma)
    alpha_2 = 1.0
    xi_2 = 0.5 * M_d * M_d
    v_omega = 4.0 * mu_om * mu_om
    ratio = xi_1 / alpha_1
    upper = v_omega - ratio
    consts = (ratio, alpha_1, xi_1, alpha_2, xi_2, v_omega)
    common = dict(
        alpha_1=alpha_1, xi_1=xi_1, alpha_2=alpha_2, xi_2=xi_2, V_Omega=v_omega,
        eps_b_interval=(0.0, upper),
    )  # fmt: skip
    if upper <= 0.0:
        failed = (
            f"Eq. (48): eps_b interval empty, xi_1/alpha_1 = mu_omega gamma_c/sqrt(Gamma) = "
            f"{ratio:.4g} >= V_Omega = 4 mu_omega^2 = {v_omega:.4g}"
        )
        return Theorem1Result(
            **common, eps_b=None, V_b=None, lambda_0=None, mu=None, a_star=None, T0_max=None,
            admissible=False, failed_condition=failed,
        )  # fmt: skip
    failed = None
    if eps_b is None:
        eps_b = 0.5 * upper
        if T0 is not None:
            grid = upper * np.geomspace(1e-9, 1.0 - 1e-9, 2001)
            _, _, _, a_star, t0_max = _region(*consts, grid)
            ok = (a < a_star) & (T0 < t0_max)
            if ok.any():
                eps_b = float(grid[np.flatnonzero(ok)[np.argmax(t0_max[ok])]])
            elif not (a < a_star).any():
                failed = f"Eq. (46a): a = {a:.4g} >= a* for every eps_b (sup a* = {a_star[-1]:.4g})"
            else:
                best = float(t0_max[a < a_star].max())
                failed = (
                    f"Eq. (46b): T0 = {T0:.4g} s >= T0_max for every eps_b with a < a* "
                    f"(largest T0_max = {best:.4g} s)"
                )
    eps_b = _check_positive("eps_b", eps_b)
    v_b, lam0, mu, a_star, t0_max = _region(*consts, eps_b)
    if eps_b >= upper:
        failed = f"Eq. (48): eps_b = {eps_b:.4g} is not below V_Omega - xi_1/alpha_1 = {upper:.4g}"
    elif failed is None and T0 is not None:
        if not a < a_star:
            failed = f"Eq. (46a): a = {a:.4g} >= a* = {a_star:.4g}"
        elif not T0 < t0_max:
            failed = f"Eq. (46b): T0 = {T0:.4g} s >= T0_max = {t0_max:.4g} s"
    return Theorem1Result(
        **common, eps_b=eps_b, V_b=v_b, lambda_0=lam0, mu=mu, a_star=float(a_star),
        T0_max=float(t0_max), admissible=failed is None, failed_condition=failed,
    )  # fmt: skip


def dropout_T0_a(s, dt: float, a: float | None = None) -> tuple[float, float]:
    """Instability bound ``T0`` and asymptotic instability ratio ``a`` of a drop-out record.

    Brief target loss (Sec. III.B): ``T_s(tau, t) <= T0 + a (t - tau)`` for all ``t >= tau``, with
    ``T_s`` the lost time in ``[tau, t]``. For a record ``s`` (0/1 per frame of ``dt`` seconds,
    ``s = 0`` lost), ``a`` defaults to the lost fraction of the record and ``T0`` is the smallest
    value that works: ``max over windows of T_s - a (t - tau)``. ``s`` is piecewise constant, so
    the maximum is attained on frame boundaries; with prefix sums
    ``S_k = dt sum_{j<k} (1 - s_j - a)`` it is ``max_k (S_k - min_{i<=k} S_i)`` (O(n)). The
    periodic 10% of 2 s gives ``a = 0.1``, ``T0 = 0.2 (1 - 0.1) = 0.18`` s.

    Returns
    -------
    (T0, a) : tuple of float
    """
    dt = _check_positive("dt", dt)
    s = np.asarray(s)
    if s.ndim != 1 or s.size == 0 or not np.all((s == 0) | (s == 1)):
        raise ValueError("drop-out record s must be a non-empty 1-D array of 0/1 values")
    lost = 1.0 - s.astype(float)
    if a is None:
        a = float(lost.mean())
    elif not 0.0 <= a <= 1.0:
        raise ValueError(f"asymptotic instability ratio a must be in [0, 1], got {a!r}")
    prefix = np.concatenate(([0.0], np.cumsum((lost - a) * dt)))
    t0 = float(np.max(prefix - np.minimum.accumulate(prefix)))
    return t0, float(a)


def vacuity_figures(
    gains: dict, v_max: float, r_max: float, l_min: float, l_max: float, speeds=(2.0, 1.0)
) -> dict:
    """The figures that show the guarantees vacuous for the named ``gains`` (name ->
    :class:`EstimatorGains`), with ``|r| <= r_max``, ``|v'| <= 2 v`` and ``z_min = l_min``:

    - ``tracking_term``: ``gamma_c / sqrt(Gamma)`` (Eq. 29, rad/s) per gains at ``v_max``,
      against ``omega_max = mu_omega`` (Eq. 19), the most ``|omega|`` can be;
    - ``theorem1``: per speed in ``speeds`` (the paper's gains, Sec. IV's drop-out ``T0 = 0.18 s``,
      ``a = 0.1``), ``xi_1 / alpha_1`` against ``V_Omega`` (Eq. 48 needs it below) and the
      condition :func:`theorem1` names;
    - ``gamma_needed``: with ``d_omega = 0`` the ratio ``(xi_1 / alpha_1) / V_Omega`` scales as
      ``1 / sqrt(Gamma)`` whatever ``mu_omega``, so Eq. (48) needs ``Gamma`` above the paper's
      times that ratio squared.
    """
    paper = gains["paper"]
    mu = mu_omega(v_max, l_min, l_max, l_min)
    d_om = d_omega(v_max, r_max, 2.0 * v_max, l_min, l_max, l_min)
    rows = []
    for v in speeds:
        mu_v = mu_omega(v, l_min, l_max, l_min)
        d_v = d_omega(v, r_max, 2.0 * v, l_min, l_max, l_min)
        res = theorem1(paper, mu_v, d_v, md_bound(paper, mu_v), T0=0.18, a=0.1)
        rows.append(
            {
                "v_max": v,
                "xi_1_over_alpha_1": res.xi_1 / res.alpha_1,
                "V_Omega": res.V_Omega,
                "admissible": res.admissible,
                "failed_condition": res.failed_condition,
            }
        )
    free = theorem1(paper, mu, 0.0, 1.0)
    return {
        "limits": {
            "v_max": v_max,
            "r_max": r_max,
            "a_max": 2.0 * v_max,
            "l_min": l_min,
            "l_max": l_max,
            "z_min": l_min,
        },  # fmt: skip
        "omega_max": mu,
        "d_omega": d_om,
        "tracking_term": {
            name: gamma_c(g, mu, d_om) / math.sqrt(g.gamma) for name, g in gains.items()
        },
        "theorem1": rows,
        "gamma_needed": paper.gamma * ((free.xi_1 / free.alpha_1) / free.V_Omega) ** 2,
    }
