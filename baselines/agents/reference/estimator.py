"""Fast estimator of obstacle size and range from camera angles, Eqs. (19)-(27), (33)-(35).

Per tracked obstacle the camera gives ``x = [alpha, beta]`` and odometry gives ``v`` and ``r``.
Eq. (17): ``x' = theta f + phi`` with ``theta = 1/L``, ``f = [2 v sin^2(alpha/2) cos beta,
v tan(alpha/2) sin beta]`` and ``phi = [0, r]``; the unknown signal is ``omega = theta f``. The fast
estimator (L1-adaptive style) is

- predictor, Eq. (21)/(34): ``x_hat' = s A_m x_tilde + phi + omega_hat``, ``x_tilde = x_hat - x``;
- update law, Eq. (22)/(35): ``omega_hat' = Gamma Proj(omega_hat, -s P x_tilde)``, with ``P``
  solving ``A_m^T P + P A_m = -Q`` (diagonal here: ``p = -q / (2 a_m)``);
- low-pass filter, Eqs. (23)-(24): ``omega_e = C(s) omega_hat``, ``C = c / (s + c)``;
- Eq. (25) ``theta_hat = |omega_e| / |f|``, ``L_hat = 1 / theta_hat``; Eq. (26)
  ``z_hat = 1 / (theta_hat tan(alpha/2))``; Eq. (27) centre ``p + z_hat (cos(psi - beta),
  sin(psi - beta))`` (the paper's Eq. 27 omits the robot position ``p``; its centre is relative
  to the robot).

Discretisation: one camera frame at a time, by the exact zero-order hold of
:mod:`baselines.agents.reference.discretisation` (the frame model, its re-acquisition and hold gains).
``x_hat`` is the state kept between frames; ``x_tilde`` is recomputed against each new measurement
(it jumps by the measurement change). The Pomet-Praly projection (:func:`projection`) is defined in
continuous time; after each exact step it is applied to the frame's increment of ``omega_hat`` and
the result rescaled into the ball ``|omega_hat| <= omega_max``, which the exact step alone does not
guarantee.

Two forms of the same discrete-time estimator: :class:`FastEstimatorBank` advances ``n`` slots as
numpy arrays (studies over many streams), :class:`FastEstimator` one track in Python floats (the
agent, which tracks one or two obstacles at a time: numpy's per-call cost dominates arrays of a few
elements). They agree to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vision_avoid_env.unicycle import wrap_angle, wrap_angle_in_place

from .discretisation import hold_gain, reacquisition_gain, zoh_axis, zoh_transition

#: Lower guard on ``theta_hat`` (1/m): ``L_hat`` and ``z_hat`` stay finite (at most 1e6 m).
THETA_FLOOR = 1e-6
#: ``alpha`` in Eq. (26) is clipped to ``[ALPHA_GUARD, pi - ALPHA_GUARD]`` (no 1/0, no tan(pi/2)).
ALPHA_GUARD = 1e-9


@dataclass(frozen=True)
class EstimatorGains:
    """Gains and priors of the fast estimator (Sec. IV values by default).

    Attributes
    ----------
    gamma : float
        Adaptation gain ``Gamma_c`` of Eq. (22), > 0.
    c : float
        Bandwidth of the low-pass filter ``C = c / (s + c)``, Eq. (24) (rad/s), > 0.
    a_m : float
        Diagonal entry of the Hurwitz matrix ``A_m = a_m I`` (1/s), < 0.
    q : float
        Diagonal entry of ``Q = q I`` in the Lyapunov equation, > 0.
    omega0 : tuple of float
        ``omega_hat(0) = omega_e(0)`` at (re)initialisation of a track, Eqs. (22)-(23) (rad/s).
    l_min, l_max : float
        Prior bounds on obstacle radii (m), ``0 < l_min <= l_max``. ``1 / l_max`` is the
        ``theta_hat`` of a freshly reset track (the conservative size prior).
    omega_max : float
        Radius ``mu_omega`` of the ball the projection keeps ``omega_hat`` in (rad/s), Eq. (19).
        Default 4.0 = :func:`baselines.agents.reference.bounds.mu_omega` for the env's ``v_max = 2 m/s``
        and ``z_min = l_min = 0.5 m`` (a collision-free robot is farther than ``L >= L_min`` from a
        centre). Recompute it with that function for other limits.
    eps : float
        Width parameter of the Pomet-Praly projection (:func:`projection`), > 0: the projection
        acts for ``|omega_hat| > omega_max / sqrt(1 + eps)``.
    f_min : float
        Remark 1 guard (m/s): where ``|f| <= f_min`` (zero speed, or ``f`` vanishing) Eq. (25) is
        not evaluated and the previous ``theta_hat`` is held. The default 1e-3 m/s is 20 times
        below ``|f|`` for an ``L_min`` obstacle at 5 m at 1 m/s, where ``omega = theta f`` is
        already comparable with the effect of 1% angle noise.
    """

    gamma: float = 7500.0
    c: float = 50.0
    a_m: float = -5.0
    q: float = 2.0
    omega0: tuple[float, float] = (0.008, 0.008)
    l_min: float = 0.5
    l_max: float = 2.0
    omega_max: float = 4.0
    eps: float = 0.1
    f_min: float = 1e-3

    def __post_init__(self):
        for name in ("gamma", "c", "q", "omega_max", "eps", "f_min", "l_min", "l_max"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"EstimatorGains.{name} must be a positive finite number, got {value!r}"
                )
        if not (math.isfinite(self.a_m) and self.a_m < 0.0):
            raise ValueError(f"EstimatorGains.a_m must be negative (A_m Hurwitz), got {self.a_m!r}")
        if self.l_min > self.l_max:
            raise ValueError(f"EstimatorGains.l_min {self.l_min} exceeds l_max {self.l_max}")
        omega0 = tuple(float(w) for w in self.omega0)
        if len(omega0) != 2 or not all(math.isfinite(w) for w in omega0):
            raise ValueError(
                f"EstimatorGains.omega0 must be two finite numbers, got {self.omega0!r}"
            )
        if math.hypot(*omega0) > self.omega_max:
            raise ValueError(
                f"EstimatorGains.omega0 {omega0} lies outside the projection ball "
                f"|omega| <= omega_max = {self.omega_max}"
            )
        object.__setattr__(self, "omega0", omega0)

    @property
    def p(self) -> float:
        """``P = p I`` solves ``A_m^T P + P A_m = -Q`` with ``p = -q / (2 a_m)`` (Sec. IV: 0.2)."""
        return -self.q / (2.0 * self.a_m)


#: The paper's Sec. IV gains (designed for continuous time / fine integration steps).
PAPER_GAINS = EstimatorGains()

#: Gains for 20 Hz camera frames chosen by ``scripts/estimator_noise_study.py``: the lowest median
#: relative size error under 1% noise and the periodic drop-out (0.075, against 0.45 for the
#: paper's gains at 20 Hz and 0.13 at 1000 Hz) among the ``gamma`` x ``c`` grid points that still
#: meet the noise-free acceptance check (within 5% from 2 s after detection; 0.037 here). Only
#: ``Gamma`` changes (7500 -> 500): the adaptive loop itself then low-passes the differentiated
#: noise. Lower ``Gamma`` (300) filters a little better (median 0.059) but lags a close
#: approach by more than 5% without noise.
CAMERA_20HZ_GAINS = EstimatorGains(gamma=500.0)


def regressor(alpha, beta, v):
    """Regressor ``f`` of Eq. (18): ``[2 v sin^2(alpha/2) cos beta, v tan(alpha/2) sin beta]``.

    ``alpha``, ``beta`` (rad) are arrays of the same shape, ``v`` (m/s) a scalar or broadcastable
    array. Returns ``(f1, f2)``.
    """
    half = 0.5 * np.asarray(alpha, dtype=float)
    s = np.sin(half)
    return 2.0 * v * s * s * np.cos(beta), v * np.tan(half) * np.sin(beta)


def projection(theta, y, theta_max: float, eps: float):
    """Pomet-Praly projection operator ``Proj(theta, y)`` of Eq. (22), row-wise.

    With ``F(t) = ((eps + 1) |t|^2 - t_max^2) / (eps t_max^2)`` and ``g = grad F =
    2 (eps + 1) t / (eps t_max^2)``: ``Proj = y - g g^T y F / |g|^2`` where ``F > 0`` and
    ``y . g > 0``, else ``y``. In continuous time it keeps ``|theta| <= t_max``.

    Parameters
    ----------
    theta, y : ndarray, shape (n, 2)
    theta_max, eps : float
        Ball radius and band width (> 0).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    theta = np.asarray(theta, dtype=float)
    y = np.asarray(y, dtype=float)
    norm2 = np.sum(theta * theta, axis=-1)
    tmax2 = theta_max * theta_max
    big_f = ((eps + 1.0) * norm2 - tmax2) / (eps * tmax2)
    # g is parallel to theta, so g g^T y / |g|^2 = theta (theta . y) / |theta|^2.
    ty = np.sum(theta * y, axis=-1)
    active = (big_f > 0.0) & (ty > 0.0)
    scale = np.where(active, big_f * ty / np.where(active, norm2, 1.0), 0.0)
    return y - scale[..., None] * theta


class FastEstimatorBank:
    """The fast estimator over ``n`` track slots, advanced one camera frame at a time.

    Each slot runs Eqs. (21)-(27) on its own measurement stream; slots share ``dt``, the gains and
    the ego odometry ``(v, r)``. Arrays are ``(n, 2)`` for ``x_hat``, ``omega_hat``, ``omega_e``
    (columns alpha, beta) and ``(n,)`` for the outputs.

    Target loss (Eqs. 33-35): where ``s = 0`` the slot's ``omega_hat`` is held, the predictor runs
    open loop and the filter keeps running; ``theta_hat`` (hence ``L_hat``) is frozen, as in
    Fig. 3c. Without a measurement, Eq. (26)-(27) use the predictor's own ``alpha_hat``,
    ``beta_hat`` (the open-loop prediction of Eq. 34 for the current frame) in place of ``alpha``,
    ``beta``. On re-acquisition (``s`` from 0 to 1) ``x_hat`` is restarted from the measurement
    (note under Eq. 34) in its held-measurement form ``x_hat = x + kappa (omega_hat + phi) dt``
    (:func:`reacquisition_gain`); a fresh track (:meth:`reset_slots`) starts at ``x_hat = x``.
    Remark 1: where ``|f| <= gains.f_min`` the previous ``theta_hat`` is held.
    ``theta_hat >= THETA_FLOOR`` always, so no output is ever NaN or infinite.

    Parameters
    ----------
    gains : EstimatorGains
    dt : float
        Frame period (s).
    n : int
        Number of slots. A fresh bank has every slot reset to ``x_hat = 0`` and not tracking.
    """

    def __init__(self, gains: EstimatorGains, dt: float, n: int):
        if int(n) != n or n < 1:
            raise ValueError(f"number of slots n must be a positive integer, got {n!r}")
        self.gains = gains
        self.dt = float(dt)
        self.n = int(n)
        self._transition = zoh_transition(gains, self.dt)
        self._kappa = reacquisition_gain(gains, self.dt)
        self._inner = gains.omega_max / math.sqrt(1.0 + gains.eps)
        self._meas = np.zeros((self.n, 2))
        self._state = np.zeros((self.n, 2, 4))
        self._state[..., 1] = gains.omega0
        self._state[..., 2] = gains.omega0
        self._theta_hat = np.full(self.n, 1.0 / gains.l_max)
        self._tracking = np.zeros(self.n, dtype=bool)
        self._alpha = np.full(self.n, math.pi / 2.0)
        self._beta = np.zeros(self.n)
        self._age = np.zeros(self.n)

    def reset_slots(self, mask, alpha, beta) -> None:
        """(Re)start the slots in ``mask`` on a new obstacle measured at ``(alpha, beta)``.

        Sets ``x_hat = x``, ``omega_hat = omega_e = omega0``, ``theta_hat = 1 / l_max`` (the
        conservative size prior, kept until Eq. 25 is first evaluated), ``age = 0`` and marks the
        slots as tracking. ``mask`` is bool of shape (n,); ``alpha``, ``beta`` have shape (n,) (only
        the masked entries are read).
        """
        mask = self._check(mask, bool, "mask")
        alpha = self._check(alpha, float, "alpha")
        beta = self._check(beta, float, "beta")
        g = self.gains
        state = self._state
        state[mask, 0, 0] = alpha[mask]
        state[mask, 1, 0] = beta[mask]
        state[mask, :, 1] = g.omega0
        state[mask, :, 2] = g.omega0
        self._theta_hat = np.where(mask, 1.0 / g.l_max, self._theta_hat)
        self._tracking = self._tracking | mask
        self._alpha = np.where(mask, alpha, self._alpha)
        self._beta = np.where(mask, beta, self._beta)
        self._age = np.where(mask, 0.0, self._age)

    def step(self, s, alpha, beta, v: float, r: float, f_norm=None) -> None:
        """Advance every slot by one frame with measurement ``(alpha, beta)`` held over it.

        Parameters
        ----------
        s : array of bool or 0/1, shape (n,)
            Eq. (33): 1 where the slot's target is measured this frame.
        alpha, beta : ndarray, shape (n,)
            Measured subtended angle and bearing (rad); ignored (may be anything, NaN included)
            where ``s = 0``.
        v, r : float
            Ego speed (m/s) and yaw rate (rad/s) from odometry, held over the frame.
        f_norm : ndarray, shape (n,), optional
            ``|f|`` of Eq. (18) at ``(alpha, beta, v)`` if the caller has it already (only the
            entries where ``s = 1`` are read); computed here otherwise.
        """
        s = self._check(s, bool, "s")
        alpha = self._check(alpha, float, "alpha")
        beta = self._check(beta, float, "beta")
        g = self.gains
        state = self._state  # per slot and axis: [x_hat, omega_hat, omega_e, phi]
        meas = self._meas
        meas[:, 0] = alpha
        meas[:, 1] = beta
        all_tracked = s.all()
        if not all_tracked:
            np.copyto(meas, 0.0, where=~s[:, None])
        reacquired = s & ~self._tracking
        if reacquired.any():
            start = state[..., 1].copy()
            start[:, 1] += r
            start *= self._kappa * self.dt
            start += meas
            np.copyto(state[..., 0], start, where=reacquired[:, None])
        # x_tilde = x_hat - x where measured; x_hat itself (meas = 0) where not. Wrapping the
        # bearing component handles a measurement crossing +-pi and bounds an open-loop beta_hat.
        state[..., 0] -= meas
        wrap_angle_in_place(state[:, 1, 0])
        # Angles "now": the measurement, or the predictor's open-loop prediction for this frame.
        self._alpha = np.where(s, meas[:, 0], state[:, 0, 0])
        self._beta = np.where(s, meas[:, 1], state[:, 1, 0])
        state[:, 1, 3] = r
        if all_tracked:
            new = state @ self._transition[1]
        else:
            new = np.matmul(state, self._transition[s.view(np.int8)])
        new[..., 0] += meas
        omega_norm = np.hypot(new[:, 0, 1], new[:, 1, 1])
        if omega_norm.max() > self._inner:
            new[..., 1] = self._project(state[..., 1], new[..., 1])
        self._state = new

        # Eq. (25) where measured and |f| usable (Remark 1); otherwise hold.
        if f_norm is None:
            f_norm = np.hypot(*regressor(meas[:, 0], meas[:, 1], v))
        update = s & (f_norm > g.f_min)
        theta = np.hypot(new[:, 0, 2], new[:, 1, 2]) / np.where(update, f_norm, 1.0)
        self._theta_hat = np.maximum(np.where(update, theta, self._theta_hat), THETA_FLOOR)
        self._tracking = s.copy()
        self._age = self._age + self.dt

    def _project(self, old: np.ndarray, new: np.ndarray) -> np.ndarray:
        """Projection (Eq. 22) on the increment of ``omega_hat``, then rescale into the ball."""
        g = self.gains
        omega_hat = old + projection(old, new - old, g.omega_max, g.eps)
        norm = np.hypot(omega_hat[:, 0], omega_hat[:, 1])
        return omega_hat * (g.omega_max / np.maximum(norm, g.omega_max))[:, None]

    def _check(self, value, dtype, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=dtype)
        if arr.shape != (self.n,):
            raise ValueError(f"{name} must have shape ({self.n},), got {arr.shape}")
        return arr

    @property
    def x_hat(self) -> np.ndarray:
        """Predictor state ``[alpha_hat, beta_hat]`` (rad) per slot, shape (n, 2), copy.

        After :meth:`step` it is the prediction for the next frame; ``beta_hat`` is wrapped at the
        start of each frame, so it may lie up to one frame's motion outside (-pi, pi].
        """
        return self._state[..., 0].copy()

    @property
    def omega_hat(self) -> np.ndarray:
        """Adaptive estimate ``omega_hat`` of ``omega = theta f``, shape (n, 2) (rad/s), copy."""
        return self._state[..., 1].copy()

    @property
    def omega_e(self) -> np.ndarray:
        """Filtered estimate ``omega_e = C(s) omega_hat``, Eq. (23), shape (n, 2) (rad/s), copy."""
        return self._state[..., 2].copy()

    @property
    def tracking(self) -> np.ndarray:
        """``s`` of the last frame per slot (bool, shape (n,))."""
        return self._tracking

    @property
    def age(self) -> np.ndarray:
        """Seconds since each slot was reset (``t`` of the bounds' ``gamma_1(t)``), shape (n,)."""
        return self._age

    @property
    def theta_hat(self) -> np.ndarray:
        """Eq. (25): ``theta_hat = |omega_e| / |f|`` (1/m), held where unusable, shape (n,)."""
        return self._theta_hat

    @property
    def l_hat(self) -> np.ndarray:
        """Size estimate ``L_hat = 1 / theta_hat`` (m), shape (n,); not clipped to the priors."""
        return 1.0 / self._theta_hat

    @property
    def alpha(self) -> np.ndarray:
        """Subtended angle used for this frame's outputs: measured, or predicted where ``s = 0``."""
        return self._alpha

    @property
    def beta(self) -> np.ndarray:
        """Bearing used for this frame's outputs: measured, or predicted where ``s = 0``."""
        return self._beta

    @property
    def z_hat(self) -> np.ndarray:
        """Eq. (26): range estimate ``1 / (theta_hat tan(alpha / 2))`` (m), shape (n,)."""
        alpha = np.clip(self._alpha, ALPHA_GUARD, math.pi - ALPHA_GUARD)
        return 1.0 / (self._theta_hat * np.tan(0.5 * alpha))

    def centres(self, x: float, y: float, psi: float) -> np.ndarray:
        """Eq. (27): obstacle centre estimates from robot pose ``(x, y, psi)``, shape (n, 2) (m)."""
        return obstacle_centre(x, y, psi, self.z_hat, self._beta)


def obstacle_centre(x: float, y: float, psi: float, z_hat, beta) -> np.ndarray:
    """Eq. (27): ``p + z_hat (cos(psi - beta), sin(psi - beta))``, shape (n, 2) (m)."""
    lam = psi - np.asarray(beta, dtype=float)
    z_hat = np.asarray(z_hat, dtype=float)
    return np.stack([x + z_hat * np.cos(lam), y + z_hat * np.sin(lam)], axis=-1)


# ---------------------------------------------------------------------------------- one track
def regressor_norm(alpha: float, beta: float, v: float) -> float:
    """``|f|`` of Eq. (18) for one track, in Python floats (:func:`regressor` for arrays)."""
    half = 0.5 * alpha
    s = math.sin(half)
    return math.hypot(2.0 * v * s * s * math.cos(beta), v * math.tan(half) * math.sin(beta))


class FastEstimator:
    """One track of the fast estimator in Python floats: one slot of :class:`FastEstimatorBank`.

    The same discrete-time estimator, Eqs. (21)-(27) and (33)-(35): the zero-order-hold transition
    of :func:`zoh_transition`, the projection of Eq. (22) on the frame's increment of
    ``omega_hat`` then the rescale into the ball, the re-acquisition rule of
    :func:`reacquisition_gain`, Remark 1's hold and :data:`THETA_FLOOR`, written out per axis
    (alpha, beta). An agent tracks one or two obstacles at a time; in floats a frame costs a few
    microseconds, where numpy spends tens on arrays of a few elements. The bank is the form for
    many slots at once (studies); the two agree to rounding (tests/test_estimator.py).

    ``known_input`` (off by default, the bank's discretisation): within a frame the measurement is
    modelled as held *plus the known input*, ``x(t) = x_k + phi (t - t_k)`` (the robot's own yaw
    rate ``r`` is its command, known over the frame), so ``phi`` cancels from the error dynamics
    and only the unknown ``omega`` is held; and Eq. (25) divides ``|omega_e|`` by
    :func:`hold_gain` (the remaining bias of the hold for a slowly varying ``omega``). Noise-free
    Sec. IV at 20 Hz it cuts the agent's median size error from 2.9% to 0.1% (default gains) and
    from 1.6% to 0.01% (paper gains); ``docs/results/discretisation.json`` has the table.

    A fresh track has ``x_hat = 0`` and is not tracking; :meth:`reset` starts it on an obstacle.
    Read, do not set: ``tracking`` (``s`` of the last frame), ``age`` (seconds since
    :meth:`reset`), ``theta_hat`` (Eq. 25, held where unusable), ``alpha``, ``beta`` (this frame's
    angles: measured, or the open-loop prediction of Eq. 34 where ``s = 0``).
    """

    def __init__(self, gains: EstimatorGains, dt: float, known_input: bool = False):
        self.gains = gains
        self.dt = float(dt)
        self.known_input = bool(known_input)
        transition = zoh_transition(gains, self.dt)
        self._rows = tuple(transition[s].T[:3].tolist() for s in (0, 1))  # E_0, E_1
        self._kappa_dt = reacquisition_gain(gains, self.dt) * self.dt
        self._inner = gains.omega_max / math.sqrt(1.0 + gains.eps)
        self._hold = hold_gain(gains, self.dt) if self.known_input else 1.0
        self._start(0.0, 0.0)
        self.tracking = False
        self.alpha = math.pi / 2.0

    def _start(self, alpha: float, beta: float) -> None:
        w1, w2 = self.gains.omega0
        self._axes = ((alpha, w1, w1), (beta, w2, w2))  # per axis: x_hat, omega_hat, omega_e
        self.theta_hat = 1.0 / self.gains.l_max
        self.alpha, self.beta = alpha, beta
        self.age = 0.0

    def reset(self, alpha: float, beta: float) -> None:
        """(Re)start on a new obstacle measured at ``(alpha, beta)``, as
        :meth:`FastEstimatorBank.reset_slots`: ``x_hat = x``, ``omega_hat = omega_e = omega0``,
        ``theta_hat = 1 / l_max``, ``age = 0``, tracking."""
        self._start(alpha, beta)
        self.tracking = True

    def step(
        self, s: bool, alpha: float, beta: float, v: float, r: float, f_norm: float | None = None
    ) -> None:
        """Advance one frame with the measurement ``(alpha, beta)`` held over it (Eq. 33: measured
        where ``s``; ignored otherwise), as :meth:`FastEstimatorBank.step` for one slot. ``f_norm``
        is ``|f|`` of Eq. (18) at ``(alpha, beta, v)`` if the caller has it (read only where ``s``)."""
        (xa, wa, ea), (xb, wb, eb) = self._axes
        # With known_input the measurement is held plus the known input over the frame,
        # x(t) = x_k + phi (t - t_k): phi cancels from the error dynamics (phi_loop = 0) and moves
        # the measurement the predictor is compared with (drift = phi dt at the frame's end).
        phi_loop, drift = (0.0, r * self.dt) if (s and self.known_input) else (r, 0.0)
        if s:
            if not self.tracking:  # re-acquisition: x_hat = x + kappa (omega_hat + phi) dt
                xa = alpha + self._kappa_dt * wa
                xb = beta + self._kappa_dt * (wb + phi_loop)
            xa, xb = xa - alpha, wrap_angle(xb - beta)  # x_tilde
            self.alpha, self.beta = alpha, beta
        else:  # Eq. (34): the predictor runs open loop on x_hat itself
            xb = wrap_angle(xb)
            self.alpha, self.beta = xa, xb
            alpha = beta = 0.0
        rows = self._rows[1 if s else 0]
        xa, na, ea = zoh_axis(rows, xa, wa, ea, 0.0)
        xb, nb, eb = zoh_axis(rows, xb, wb, eb, phi_loop)
        if math.hypot(na, nb) > self._inner:
            na, nb = self._project(wa, wb, na, nb)
        self._axes = ((xa + alpha, na, ea), (xb + beta + drift, nb, eb))
        if s:  # Eq. (25) where |f| is usable (Remark 1); otherwise hold
            if f_norm is None:
                f_norm = regressor_norm(alpha, beta, v)
            if f_norm > self.gains.f_min:
                self.theta_hat = max(math.hypot(ea, eb) / (self._hold * f_norm), THETA_FLOOR)
        self.tracking = bool(s)
        self.age += self.dt

    def _project(self, wa: float, wb: float, na: float, nb: float) -> tuple[float, float]:
        """:func:`projection` (Eq. 22) on the increment from ``omega_hat = (wa, wb)`` to
        ``(na, nb)``, then the rescale into the ball ``|omega_hat| <= omega_max``."""
        g = self.gains
        ya, yb = na - wa, nb - wb
        norm2 = wa * wa + wb * wb
        tmax2 = g.omega_max * g.omega_max
        big_f = ((g.eps + 1.0) * norm2 - tmax2) / (g.eps * tmax2)
        ty = wa * ya + wb * yb
        if big_f > 0.0 and ty > 0.0:
            scale = big_f * ty / norm2
            ya, yb = ya - scale * wa, yb - scale * wb
        oa, ob = wa + ya, wb + yb
        shrink = g.omega_max / max(math.hypot(oa, ob), g.omega_max)
        return oa * shrink, ob * shrink

    @property
    def l_hat(self) -> float:
        """Size estimate ``L_hat = 1 / theta_hat`` of Eq. (25) (m); not clipped to the priors."""
        return 1.0 / self.theta_hat

    @property
    def x_hat(self) -> tuple[float, float]:
        """Predictor state ``(alpha_hat, beta_hat)`` (rad), as :attr:`FastEstimatorBank.x_hat`."""
        return self._axes[0][0], self._axes[1][0]

    @property
    def omega_hat(self) -> tuple[float, float]:
        """Adaptive estimate ``omega_hat`` of ``omega = theta f`` (rad/s)."""
        return self._axes[0][1], self._axes[1][1]

    @property
    def omega_e(self) -> tuple[float, float]:
        """Filtered estimate ``omega_e = C(s) omega_hat``, Eq. (23) (rad/s)."""
        return self._axes[0][2], self._axes[1][2]
