"""``ReferenceAgent``: the paper's pipeline as an agent that sees only observations and the path.

Per frame: camera slots -> fast estimator per slot (Eqs. 20-27, 33-35) -> size ``L_hat``, range
``z_hat`` (Eq. 26), centre estimate (Eq. 27) and danger radius ``R_d_hat`` under a rule of
:func:`~baselines.agents.reference.bounds.danger_radius` -> beliefs ->
:class:`~baselines.agents.reference.planner.Planner`
(criterion, deformation, revert, path following) -> normalised action. The planner half is
:class:`~baselines.agents.planner_agent.PlannerAgent`, which takes any belief layer (the EKF and
oracle agents reuse it).

Timing. The observation at step ``k`` holds the measurement taken at ``t_k``; the command decided now
is held over ``[t_k, t_k+1]``, the frame over which the estimator's zero-order hold integrates that
measurement. So the estimator steps *after* the command is known, with ``phi = [0, r_cmd]``
(Eq. 17's known part over the coming frame) and ``f`` evaluated at the odometry speed.

Slots. A slot is a fresh track when it becomes bound or its ``track_age`` drops (reassigned): its
estimator is reset. A released slot's last belief is kept (static obstacles) until the obstacle is out
of sensor range by its estimated centre and no longer ahead; a slot is only planned on once its track
is ``min_track_age`` old (the estimate needs a few frames to leave its initial guess).
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque

import numpy as np

from ..planner_agent import PlannerAgent, slot_beliefs
from ..settings import AgentSettings
from .bounds import d_omega, danger_radius, gamma_1, gamma_2, gamma_c, mu_omega
from .estimator import (
    ALPHA_GUARD,
    CAMERA_20HZ_GAINS,
    PAPER_GAINS,
    EstimatorGains,
    FastEstimator,
    regressor_norm,
)
from .follower import FollowerGains
from .planner import Belief, forget_passed, seen_again

#: Named estimator gain settings (the README's estimator table is the evidence for the default).
GAINS = {"paper": PAPER_GAINS, "camera-20hz": CAMERA_20HZ_GAINS}
#: How L_hat is formed from the estimator: Eq. (25) per frame, or fused over the track.
SIZE_ESTIMATES = ("fused", "instantaneous")
#: The reference agent's track age before planning (s, also the settle time of the fused size) and
#: its estimator frame model (:class:`ReferenceAgent`'s ``min_track_age`` and ``known_input``).
MIN_TRACK_AGE = 0.5
KNOWN_INPUT = True
#: The window (s) of a track's recent size estimates whose ranges a plan covers, and the most
#: (a fraction of the current range) that they may reach either side (:class:`FastEstimatorBeliefs`).
SPREAD_WINDOW = 0.5
SPREAD_CAP = 0.5


def default_gains(settings: AgentSettings) -> EstimatorGains:
    """The default estimator gains: the 20 Hz camera tuning (``scripts/estimator_noise_study.py``:
    median size error 7.5% under 1% noise and drop-outs, against 45% for the paper's gains at 20 Hz
    and 13% even at 1000 Hz), with the env's prior bounds."""
    return with_priors(CAMERA_20HZ_GAINS, settings)


def with_priors(gains: EstimatorGains, settings: AgentSettings) -> EstimatorGains:
    """``gains`` with the agent's prior bounds ``L_min``, ``L_max`` and the matching projection
    radius ``omega_max = mu_omega(v_max, L_min, L_max, L_min)`` (Eq. 19)."""
    task = settings.task
    omega_max = mu_omega(settings.robot.v_max, task.l_min, task.l_max, task.l_min)
    return dataclasses.replace(gains, l_min=task.l_min, l_max=task.l_max, omega_max=omega_max)


class FastEstimatorBeliefs:
    """Per-slot fast estimators turned into obstacle beliefs (centre, danger radius).

    Each slot has a :class:`~baselines.agents.reference.estimator.FastEstimator`, advanced only while the
    slot is bound (its state is meaningless otherwise: a new binding resets it). The camera has a
    handful of slots, one or two of them bound at a time, so the slots are visited one by one in
    Python floats. ``known_input`` is the estimators' frame model (:class:`FastEstimator`). The
    belief-layer interface (:class:`PlannerAgent`) is the per-slot arrays
    ``l_hat`` (NaN where unbound), ``z_hat``, ``centre``, ``r_d``, ``has_estimate``,
    ``generation`` and the ``released`` beliefs.

    Spread along the bearing. The bearing is measured; the range is not: Eq. (26) makes it
    proportional to ``L_hat``, so while the size estimate converges the centre estimate (Eq. 27)
    slides along the bearing ray. A measured belief carries ``spread = (lo, hi)``: the smallest and
    largest ``L_hat`` of the track's last :data:`SPREAD_WINDOW` seconds of measured frames over the
    current one, kept within ``1 -+ SPREAD_CAP``. The planner clears the discs at every range
    ``[lo, hi] z_hat`` of the ray (:func:`~baselines.agents.reference.planner.spread_discs`), so a
    plan made on a converging estimate already clears where the estimate is heading; a settled
    estimate has ``spread = (1, 1)``.

    Seen again. An obstacle lost for longer than the camera's track timeout comes back in a new
    slot, a fresh track whose young estimate again slides along the ray (seen after a revert, when
    turning back onto the path brings a passed obstacle into view at the edge of the range: a
    deformation and a revert for nothing). While a remembered belief's centre lies within a
    track's subtended angle (:func:`~baselines.agents.reference.planner.seen_again`), the track is
    that obstacle seen again and the remembered belief, made on the whole earlier track, stands
    for it: the track is not planned on.
    """

    def __init__(
        self,
        settings: AgentSettings,
        gains: EstimatorGains,
        danger_radius: str,
        margin: float,
        size: str,
        settle: float,
        known_input: bool = False,
    ):
        if size not in SIZE_ESTIMATES:
            raise ValueError(f"size estimate must be one of {SIZE_ESTIMATES}, got {size!r}")
        self.settings = settings
        self.size = size
        self.settle = settle
        self.known_input = known_input
        self.gains = gains
        self.danger_radius = danger_radius
        self.margin = margin
        task, robot = settings.task, settings.robot
        self._mu = mu_omega(robot.v_max, task.l_min, task.l_max, task.l_min)
        self._d_om = d_omega(
            robot.v_max, robot.r_max, 2.0 * robot.v_max, task.l_min, task.l_max, task.l_min
        )
        # gamma_1's constant tracking term (gamma_1's default, computed once instead of per frame).
        self._tracking_term = gamma_c(gains, self._mu, self._d_om) / math.sqrt(gains.gamma)
        self.n = settings.camera.n_slots

    def reset(self) -> None:
        n = self.n
        self.tracks = [
            FastEstimator(self.gains, self.settings.dt, self.known_input) for _ in range(n)
        ]
        self.generation = np.zeros(n, dtype=int)
        self.centre = np.zeros((n, 2))
        self.r_d = np.full(n, math.inf)
        self.l_hat = np.full(n, math.nan)
        self.z_hat = np.full(n, math.nan)
        self.has_estimate = np.zeros(n, dtype=bool)
        self.released: dict = {}
        self._was_bound = [False] * n
        self._age = [0.0] * n  # the camera's track age of the slot's last bound frame
        # Fused size: sums of |f|^2 and |f|^2 theta_hat over the track (_size).
        self._weight = [0.0] * n
        self._weighted_theta = [0.0] * n
        self.spread = [(1.0, 1.0)] * n
        # (x, y, psi, alpha, beta): the pose and the angles of the slot's last measured frame
        self._measured = [(0.0, 0.0, 0.0, 0.0, 0.0)] * n
        self._recent = [deque() for _ in range(n)]  # (track age, L_hat) of the measured frames
        self._bound: list = []  # (slot, measured, alpha, beta, |f| or None) of this frame

    def observe(
        self, camera: np.ndarray, x: float, y: float, psi: float, v: float, t: float
    ) -> None:
        """Slot bookkeeping and belief update from this frame's measurements (before the command).

        A slot is bound while measured or its track age is positive; it is a fresh track when it
        becomes bound or its age drops (reassigned). Releasing a slot keeps its last belief.
        """
        bound = []
        for i, (s, alpha, beta, _, age) in enumerate(camera.tolist()):
            measured = s > 0.5
            if measured or age > 0.0:
                f_norm = regressor_norm(alpha, beta, v) if measured else None
                self._update_slot(i, measured, alpha, beta, age, f_norm, x, y, psi, t)
                bound.append((i, measured, alpha, beta, f_norm))
            elif self._was_bound[i]:
                self._release(i, t)
        self._bound = bound
        forget_passed(self.released, x, y, psi, self.settings.camera.sensor_range)

    def _release(self, i: int, t: float) -> None:
        """Slot ``i`` no longer holds its track: remember its belief, if any."""
        if self.has_estimate[i]:
            self.released[(i, int(self.generation[i]))] = Belief(
                self.centre[i].copy(), float(self.r_d[i]), False, t
            )
        self.has_estimate[i] = False
        self.l_hat[i] = math.nan
        self._was_bound[i] = False

    def _update_slot(self, i, measured, alpha, beta, age, f_norm, x, y, psi, t) -> None:
        """A bound slot's size (Eq. 25, fused), and where measured its range (Eq. 26), centre
        (Eq. 27) and danger radius."""
        track = self.tracks[i]
        if not self._was_bound[i] or age < self._age[i]:  # a fresh track
            self._release(i, t)
            track.reset(alpha, beta)
            self.generation[i] += 1
            self._weight[i] = self._weighted_theta[i] = 0.0
            self._recent[i].clear()
        self._was_bound[i], self._age[i] = True, age
        l_hat = self._size(i, measured, f_norm)
        if measured:
            z_hat = l_hat / math.tan(0.5 * min(max(alpha, ALPHA_GUARD), math.pi - ALPHA_GUARD))
            bearing = psi - beta
            self.centre[i] = (x + z_hat * math.cos(bearing), y + z_hat * math.sin(bearing))
            self.r_d[i] = self._danger_radius(track, l_hat, f_norm)
            self.z_hat[i] = z_hat
            self.has_estimate[i] = True
            self.spread[i] = self._spread(i, track.age, l_hat)
            self._measured[i] = (x, y, psi, alpha, beta)
        self.l_hat[i] = l_hat

    def _spread(self, i: int, age: float, l_hat: float) -> tuple[float, float]:
        """``(lo, hi)`` of slot ``i`` (class docstring, spread along the bearing)."""
        recent = self._recent[i]
        recent.append((age, l_hat))
        while recent[0][0] < age - SPREAD_WINDOW - 1e-9:
            recent.popleft()
        sizes = [size for _, size in recent]
        return max(min(sizes) / l_hat, 1.0 - SPREAD_CAP), min(max(sizes) / l_hat, 1.0 + SPREAD_CAP)

    def _danger_radius(self, track: FastEstimator, l_hat: float, f_norm: float) -> float:
        """``R_d_hat`` of a slot. Eq. (31) (rules ``paper``, ``guaranteed_min``) is Proposition 1's
        bound on the estimator's own ``L_hat`` (Eq. 25), so it uses that one; ``estimate`` uses
        ``l_hat``."""
        task = self.settings.task
        if self.danger_radius not in ("paper", "guaranteed_min"):
            return danger_radius(
                self.danger_radius, l_hat, task.safety_distance, task.l_max, None, self.margin
            )
        g1 = gamma_1(track.age, self.gains, self._mu, self._d_om, tracking_term=self._tracking_term)
        g2 = gamma_2(g1, f_norm)
        return danger_radius(self.danger_radius, track.l_hat, task.safety_distance, task.l_max, g2)

    def _size(self, i: int, measured: bool, f_norm: float | None) -> float:
        """``L_hat`` of slot ``i``: Eq. (25) per frame, or fused over the track (``size="fused"``).

        Fused: ``theta`` is constant, and Eq. (17) reads ``omega = theta f``, so the per-frame Eq. (25)
        values are combined by weighted least squares, ``theta_bar = sum |f|^2 theta_hat / sum |f|^2``
        over the measured frames after the first ``settle`` seconds of the track.
        """
        track = self.tracks[i]
        theta = track.theta_hat
        if self.size == "instantaneous":
            return 1.0 / theta
        if measured and track.age >= self.settle and f_norm > self.gains.f_min:
            w = f_norm * f_norm
            self._weight[i] += w
            self._weighted_theta[i] += w * theta
        if self._weight[i] > 0.0:
            theta = self._weighted_theta[i] / self._weight[i]
        return 1.0 / theta

    def step(self, camera: np.ndarray, v: float, r_cmd: float) -> None:
        """Advance the bound slots' estimators over the coming frame with the commanded yaw rate
        held (the measurements and ``|f|`` are this frame's, read by :meth:`observe`; ``camera``
        is unused here, the signature is the one every belief layer shares)."""
        for i, measured, alpha, beta, f_norm in self._bound:
            self.tracks[i].step(measured, alpha, beta, v, r_cmd, f_norm)

    def beliefs(self, ready: np.ndarray) -> dict:
        """Current beliefs: tracked slots with an estimate (``ready``), with their spread along
        the bearing, plus remembered ones; a track that sees a remembered obstacle again stands
        aside for it (class docstring)."""
        out = slot_beliefs(self, ready)
        for key, belief in list(out.items()):
            if not belief.measured:
                continue
            if seen_again(self.released, *self._measured[key[0]]):
                del out[key]
            else:
                belief.spread = self.spread[key[0]]
        return out


class ReferenceAgent(PlannerAgent):
    """The paper's pipeline: fast estimator -> danger radius -> criterion -> deformation -> follower.

    Parameters
    ----------
    settings : what the agent may know (action limits, camera, prior bounds L_min/L_max, d, dt).
    danger_radius : ``"guaranteed_min"`` (default: Eq. 31 capped by ``L_max + d``, keeps Prop. 1's
        guarantee), ``"paper"`` (Eq. 31), ``"worst_case"`` (``L_max + d``), ``"estimate"``
        (``L_hat + d + margin``).
    gains : an :class:`EstimatorGains`, a name of :data:`GAINS`, or None for :func:`default_gains`.
    criterion : ``"path"`` or ``"literal"`` (see :class:`PlannerSettings`).
    margin : extra radius of the ``estimate`` rule (m).
    known_input : the estimator's frame model
        (:class:`~baselines.agents.reference.estimator.FastEstimator`): True (default) uses the
        agent's own yaw-rate command over the frame and corrects the hold; False is the plain
        zero-order hold (what the ``HybridEstimates`` wrapper of the learned agents feeds).
    min_track_age : seconds of tracking before a slot's estimate is planned on (0.5 s: a plan on
        the estimate of the first quarter second, still leaving its initial guess, is remade once
        the estimate settles; ``vision-avoid reproduce --seeds`` counts the deformations).
    """

    def __init__(
        self,
        settings: AgentSettings,
        seed: int = 0,
        danger_radius: str = "guaranteed_min",
        gains: EstimatorGains | str | None = None,
        criterion: str = "path",
        margin: float = 0.2,
        min_track_age: float = MIN_TRACK_AGE,
        size: str = "fused",
        follower_gains: FollowerGains | None = None,
        known_input: bool = KNOWN_INPUT,
    ):
        if isinstance(gains, str):
            if gains not in GAINS:
                raise ValueError(f"unknown estimator gains '{gains}' (known: {', '.join(GAINS)})")
            gains = with_priors(GAINS[gains], settings)
        self.gains = gains or default_gains(settings)
        estimates = FastEstimatorBeliefs(
            settings, self.gains, danger_radius, margin, size, min_track_age, known_input
        )
        super().__init__(settings, estimates, criterion, min_track_age, follower_gains)

    def diagnostics(self) -> dict:
        """:meth:`PlannerAgent.diagnostics` with the estimator's own Eq. (25) size per slot in
        ``trace["l_hat_eq25"]``."""
        out = super().diagnostics()
        est = self.estimates
        eq25 = np.array([track.l_hat for track in est.tracks])
        out["trace"]["l_hat_eq25"] = np.where(est.has_estimate, eq25, math.nan)
        return out
