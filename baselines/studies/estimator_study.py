"""The estimator study behind ``vision-avoid estimators``: fast estimator versus EKF on the same
measurement streams (the comparison the paper argues, Sec. I, but never shows).

Streams. A robot drives at 1 m/s past one obstacle per stream, at the env's frame period (20 Hz), on
three approaches: ``straight``; ``curved-inside`` and ``curved-outside`` (yaw rate 0.1 rad/s, the
obstacle on the inner or outer side of the turn). The obstacle (radius ``L`` in :data:`SIZES`) is
placed abeam of the robot's position after :data:`PASS_DISTANCE` m of travel, its edge
:data:`GAPS` metres from the robot's track. Measurements come from :mod:`vision_avoid_env.camera`:
``true_angles`` (paper geometry), ``apply_noise`` (uniform multiplicative noise of each level in
:data:`NOISE_LEVELS`) and the drop-out models of :data:`DROPOUTS` (``periodic``: Sec. IV's 10% of
every 2 s; ``markov``: bursty, 30% lost, mean burst 0.5 s: the env's defaults), within the sensor
range of 5 m. Every estimator sees the same streams (one generator per approach and seed chunk,
reused for every condition: common random numbers). A pass starts at the first detection and ends
when the obstacle leaves the range or falls abeam; a track is never released within a pass (this
compares estimators, not the env's slot time-out).

Estimators, driven exactly as the agents drive them (their belief layers, one slot per stream):

- ``fast-paper``: the fast estimator (Eqs. 20-27, 33-35) with the paper's gains, Eq. (25) per frame;
- ``fast-20hz``: the same with the 20 Hz preset ``CAMERA_20HZ_GAINS``;
- ``fast-fused``: the reference agent's belief layer: Eq. (25) fused over the track, 20 Hz gains,
  the known-input frame model (``FastEstimator(known_input=True)``);
- ``ekf``: :class:`baselines.agents.ekf.EkfBeliefs`, told the noise level of each condition.

Metrics, pooled over approaches, sizes, gaps and seeds: ``converged`` (fraction of passes whose
relative size error gets within :data:`TOLERANCE` and stays there to the end of the pass), ``t5``
(median time from detection until then, s; ``never`` if most passes do not converge), the median
and RMS relative size error and the RMS relative range error from :data:`SETTLE` s after detection
to the end of the pass. The range is that of the estimated centre, ``|centre_hat - p|`` (what
the planner uses). Sensitivity to the initial guess is a sweep on the Sec. IV condition (1% noise,
periodic drop-out): the EKF's ``L0`` (and with it the range prior ``z0 = L0 / tan(alpha / 2)``),
and the fast estimator's ``omega_hat(0) = (w, w)``. ``--quick``: 1 seed, noise 0 and 1%, no and
periodic drop-out, three sweep points each.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from vision_avoid_env.camera import apply_noise, true_angles
from vision_avoid_env.config import EnvConfig, make_config
from vision_avoid_env.dropout import make_dropout
from vision_avoid_env.unicycle import arc_step

from ..agents.ekf import EkfBeliefs, EkfParams
from ..agents.reference.agent import (
    KNOWN_INPUT,
    MIN_TRACK_AGE,
    FastEstimatorBeliefs,
    with_priors,
)
from ..agents.reference.estimator import CAMERA_20HZ_GAINS, PAPER_GAINS, EstimatorGains
from ..agents.settings import AgentSettings

#: Approaches: name -> (yaw rate r in rad/s, side of the obstacle: +1 left, -1 right).
APPROACHES = {"straight": (0.0, 1.0), "curved-inside": (0.1, 1.0), "curved-outside": (0.1, -1.0)}
#: Obstacle radii L (m): L_min, inside the prior, L_max.
SIZES = (0.5, 1.0, 2.0)
#: Clearance between the obstacle's edge and the robot's track (m).
GAPS = (0.5, 1.5)
#: Relative noise levels (uniform multiplicative, Sec. IV's model).
NOISE_LEVELS = (0.0, 0.01, 0.05)
#: Drop-out models (``vision_avoid_env.dropout.make_dropout`` kinds, env default parameters).
DROPOUTS = ("none", "periodic", "markov")
#: Estimators compared (module docstring).
ESTIMATORS = ("fast-paper", "fast-20hz", "fast-fused", "ekf")
SPEED = 1.0  # m/s, Sec. IV's desired speed
PASS_DISTANCE = 8.0  # m travelled until abeam of the obstacle
TOLERANCE = 0.05  # relative size error of "converged"
SETTLE = 1.0  # s after detection from which RMS errors are pooled
#: The condition of the initial-guess sweep and of the main plot: Sec. IV's noise and drop-out.
SWEEP_CONDITION = (0.01, "periodic")
#: Sweep values: EKF L0 (m) and fast-estimator omega_hat(0) components (rad/s).
EKF_L0 = (0.25, 0.5, 0.875, 1.25, 1.625, 2.0, 3.0)
FAST_OMEGA0 = (1e-4, 1e-3, 0.008, 0.05, 0.2, 1.0)
#: The camera's slot limit bounds the streams run through one belief layer at once.
MAX_SLOTS = 64


# ---------------------------------------------------------------------------------- streams
@dataclass
class Streams:
    """Measurement streams of one approach: one column per obstacle (stream), one row per frame.

    ``pose`` (frames, 3) and ``r`` (yaw rate) belong to the one robot; ``camera`` (frames, n, 5) is
    the observation layout ``[s, alpha, beta, time_since_seen, track_age]``; ``z`` the true range;
    ``window`` the frames of each pass; ``detect`` the frame of first detection (-1: never).
    """

    dt: float
    pose: np.ndarray
    r: float
    camera: np.ndarray
    radii: np.ndarray
    z: np.ndarray
    window: np.ndarray
    detect: np.ndarray


def approach_poses(r: float, dt: float, frames: int) -> np.ndarray:
    """Robot poses ``(frames, 3)`` from the origin, heading 0, at :data:`SPEED` and yaw rate ``r``."""
    pose = np.empty((frames, 3))
    x = y = psi = 0.0
    for k in range(frames):
        pose[k] = x, y, psi
        x, y, psi = arc_step(x, y, psi, SPEED, r, dt)
    return pose


def measure_frames(
    pose, centres, radii, noise_model: str, noise: float, dropout, sensor_range, rng
):
    """Camera measurements of static obstacles from a robot's poses: the one synthetic camera of
    the estimator studies (this one and ``scripts/estimator_noise_study.py``).

    Per frame ``k`` (``pose[k] = x, y, psi``): the true angles of Eq. (14) (paper geometry), the
    multiplicative noise ``noise_model`` of level ``noise`` (:func:`vision_avoid_env.camera.apply_noise`)
    and one step of the drop-out model ``dropout`` (already reset for ``n`` obstacles). The
    visibility rule: an obstacle is seen while within ``sensor_range`` and ahead (``|beta| < pi/2``,
    by its true bearing) and not dropped. Returns ``alpha, beta`` (measured), ``s`` (seen),
    ``visible`` (in range and ahead) and ``z`` (true range), each ``(frames, n)``.
    """
    frames, n = len(pose), len(radii)
    alpha, beta, z = (np.empty((frames, n)) for _ in range(3))
    s, visible = (np.empty((frames, n), dtype=bool) for _ in range(2))
    for k in range(frames):
        a_true, b_true, z[k] = true_angles(*pose[k], centres, radii)
        alpha[k], beta[k] = apply_noise(a_true, b_true, rng, noise_model, noise)
        visible[k] = (z[k] <= sensor_range) & (np.abs(b_true) < 0.5 * math.pi)
        s[k] = visible[k] & ~dropout.step(rng)
    return alpha, beta, s, visible, z


def make_streams(
    approach: str, noise: float, dropout: str, seeds: int, config: EnvConfig, rng
) -> Streams:
    """Streams for every (size, gap, seed) of ``approach`` under one noise level and drop-out."""
    r, side = APPROACHES[approach]
    dt = config.dt
    geoms = [(size, gap) for size in SIZES for gap in GAPS]
    radii = np.repeat([g[0] for g in geoms], seeds)
    offset = side * np.repeat([g[0] + g[1] for g in geoms], seeds)
    frames = int(math.ceil((PASS_DISTANCE + 1.0) / SPEED / dt))
    pose = approach_poses(r, dt, frames)
    k_abeam = int(round(PASS_DISTANCE / SPEED / dt))
    ax, ay, apsi = pose[k_abeam]
    centres = np.stack((ax - offset * math.sin(apsi), ay + offset * math.cos(apsi)), axis=1)
    n = radii.shape[0]
    drop = config.camera.dropout
    params = {
        "none": {},
        "periodic": {"period": drop.period, "fraction": drop.fraction},
        "markov": {"loss_fraction": drop.loss_fraction, "mean_burst": drop.mean_burst},
    }[dropout]
    model = make_dropout(dropout, dt, **params)
    model.reset(rng, n)
    noise_model = "uniform" if noise else "none"
    alpha, beta, seen, ahead, z_true = measure_frames(
        pose, centres, radii, noise_model, noise, model, config.camera.sensor_range, rng
    )
    camera = np.zeros((frames, n, 5))
    camera[:, :, 0] = seen
    camera[:, :, 1] = np.where(seen, alpha, 0.0)
    camera[:, :, 2] = np.where(seen, beta, 0.0)
    detect = np.where(seen.any(axis=0), seen.argmax(axis=0), -1)
    k = np.arange(frames)[:, None]
    started = (k >= detect) & (detect >= 0)
    window = np.logical_and.accumulate(ahead | ~started, axis=0) & started
    camera[:, :, 4] = np.where(started, (k - detect) * dt, 0.0)
    return Streams(dt, pose, r, camera, radii, z_true, window, detect)


# ---------------------------------------------------------------------------------- estimators
def fast_gains(base: EstimatorGains, settings: AgentSettings, omega0=None) -> EstimatorGains:
    """``base`` with the agent's prior bounds (:func:`~baselines.agents.reference.agent.with_priors`,
    as the reference agent builds them) and, if given, ``omega_hat(0) = (omega0, omega0)``."""
    gains = with_priors(base, settings)
    return gains if omega0 is None else dataclasses.replace(gains, omega0=(omega0, omega0))


def make_layer(name: str, config: EnvConfig, guess: float | None = None):
    """The belief layer of estimator ``name`` for a condition's ``config`` (told to it as the agents
    are, :class:`~baselines.agents.settings.AgentSettings`); ``guess`` overrides its initial guess
    (EKF ``L0`` in m, fast estimator ``omega_hat(0)`` components in rad/s)."""
    settings = AgentSettings.from_env_config(config)
    if name == "ekf":
        overrides = {} if guess is None else {"l0": guess}
        return EkfBeliefs(settings, EkfParams.from_settings(settings, **overrides), "estimate")
    base = PAPER_GAINS if name == "fast-paper" else CAMERA_20HZ_GAINS
    gains = fast_gains(base, settings, guess)
    if name == "fast-fused":  # the reference agent's own belief layer
        return FastEstimatorBeliefs(
            settings, gains, "estimate", 0.2, "fused", MIN_TRACK_AGE, KNOWN_INPUT
        )
    return FastEstimatorBeliefs(settings, gains, "estimate", 0.2, "instantaneous", 0.25)


def run_layer(layer, streams: Streams) -> tuple[np.ndarray, np.ndarray]:
    """Drive a belief layer through the streams; its size and centre-range estimates per frame."""
    frames, n = streams.z.shape
    l_hat = np.full((frames, n), np.nan)
    z_hat = np.full((frames, n), np.nan)
    layer.reset()
    for k in range(frames):
        x, y, psi = streams.pose[k]
        camera = streams.camera[k]
        layer.observe(camera, x, y, psi, SPEED, k * streams.dt)
        l_hat[k] = np.where(layer.has_estimate, layer.l_hat, np.nan)
        z_hat[k] = np.where(
            layer.has_estimate, np.hypot(layer.centre[:, 0] - x, layer.centre[:, 1] - y), np.nan
        )
        layer.step(camera, SPEED, streams.r)
    return l_hat, z_hat


# ---------------------------------------------------------------------------------- metrics
def relative_errors(l_hat, z_hat, streams: Streams) -> tuple[np.ndarray, np.ndarray]:
    """``|L_hat - L| / L`` and ``|z_hat - z| / z`` per frame and stream, NaN outside the pass."""
    size = np.where(streams.window, np.abs(l_hat - streams.radii) / streams.radii, np.nan)
    rng_err = np.where(streams.window, np.abs(z_hat - streams.z) / streams.z, np.nan)
    return size, rng_err


def convergence_time(size_error, window, detect, dt: float, tol: float = TOLERANCE) -> np.ndarray:
    """Seconds from detection until the error is within ``tol`` for the rest of the pass, per stream.

    ``inf`` where the last frame of the pass is still outside (never converged), NaN where the
    stream has no pass. A missing estimate (NaN) inside the pass counts as outside.
    """
    frames, n = size_error.shape
    bad = window & ~(size_error <= tol)
    k = np.arange(frames)[:, None]
    last_bad = np.where(bad, k, -1).max(axis=0)
    last = np.where(window, k, -1).max(axis=0)
    out = np.maximum(last_bad + 1 - detect, 0) * dt
    out = np.where(last_bad == last, math.inf, out.astype(float))
    return np.where(window.any(axis=0), out, math.nan)


def settled(window, detect, dt: float, settle: float = SETTLE) -> np.ndarray:
    """Frames of the pass at least ``settle`` s after detection (the RMS window)."""
    k = np.arange(window.shape[0])[:, None]
    return window & ((k - detect) * dt >= settle - 1e-9)


def summarise(t5, size_error, range_error) -> dict:
    """Pooled metrics: converged fraction, median convergence time, median and RMS relative errors.

    ``t5`` per pass (NaN: no pass); ``size_error``, ``range_error`` the relative errors of every
    settled frame of every pass (1-D).
    """
    t5 = t5[~np.isnan(t5)]

    def rms(e):
        return math.sqrt(float(np.mean(e * e))) if e.size else math.nan

    return {
        "passes": int(t5.size),
        "converged": float(np.mean(np.isfinite(t5))) if t5.size else math.nan,
        "t5_median": float(np.median(t5)) if t5.size else math.nan,
        "median_size": float(np.median(size_error)) if size_error.size else math.nan,
        "rms_size": rms(size_error),
        "rms_range": rms(range_error),
    }


class Accumulator:
    """Collects per-pass results of one (condition, estimator) over approaches and seed chunks."""

    def __init__(self):
        self.t5, self.size, self.range, self.tags = [], [], [], []
        self.aligned_size, self.aligned_range = [], []

    def add(self, approach: str, streams: Streams, l_hat, z_hat) -> None:
        size, rng_err = relative_errors(l_hat, z_hat, streams)
        t5 = convergence_time(size, streams.window, streams.detect, streams.dt)
        use = settled(streams.window, streams.detect, streams.dt)
        self.t5.append(t5)
        self.size.append(np.where(use, size, np.nan))
        self.range.append(np.where(use, rng_err, np.nan))
        self.tags.append((np.full(t5.shape, approach), streams.radii))
        self.aligned_size.append(_align(size, streams.detect))
        self.aligned_range.append(_align(rng_err, streams.detect))

    def result(self) -> dict:
        t5 = np.concatenate(self.t5)
        size = _stack_aligned(self.size)
        rng_err = _stack_aligned(self.range)
        approach = np.concatenate([a for a, _ in self.tags])
        radii = np.concatenate([r for _, r in self.tags])

        def pick(mask):
            return summarise(t5[mask], _finite(size[:, mask]), _finite(rng_err[:, mask]))

        out = pick(np.ones(t5.shape, dtype=bool))
        out["by_size"] = {f"{size:g}": pick(radii == size) for size in SIZES}
        out["by_approach"] = {name: pick(approach == name) for name in APPROACHES}
        return out

    def over_time(self, dt: float) -> dict:
        """Median relative errors against time since detection, while at least half the passes last."""
        size = _stack_aligned(self.aligned_size)
        rng_err = _stack_aligned(self.aligned_range)
        alive = np.mean(np.isfinite(size), axis=1) >= 0.5
        k = int(np.flatnonzero(alive).max()) + 1 if alive.any() else 0
        with np.errstate(all="ignore"):
            return {
                "t": (np.arange(k) * dt).tolist(),
                "size_median": np.nanmedian(size[:k], axis=1).tolist(),
                "range_median": np.nanmedian(rng_err[:k], axis=1).tolist(),
            }


def _finite(a: np.ndarray) -> np.ndarray:
    return a[np.isfinite(a)]


def _align(err: np.ndarray, detect: np.ndarray) -> np.ndarray:
    """Shift each column so that row 0 is its detection frame (NaN padding)."""
    frames, n = err.shape
    out = np.full((frames, n), np.nan)
    for j in np.flatnonzero(detect >= 0):
        out[: frames - detect[j], j] = err[detect[j] :, j]
    return out


def _stack_aligned(parts) -> np.ndarray:
    rows = max(p.shape[0] for p in parts)
    return np.concatenate(
        [np.pad(p, ((0, rows - p.shape[0]), (0, 0)), constant_values=np.nan) for p in parts], axis=1
    )


# ---------------------------------------------------------------------------------- the study
@dataclass
class Study:
    """What one run does: seeds, conditions, sweep values (``--quick`` shrinks them)."""

    seeds: int
    seed: int
    noise_levels: tuple = NOISE_LEVELS
    dropouts: tuple = DROPOUTS
    ekf_l0: tuple = EKF_L0
    fast_omega0: tuple = FAST_OMEGA0


def chunk_sizes(seeds: int) -> list[int]:
    """Seeds per chunk so that one chunk fits the camera's slot limit."""
    per = max(1, MAX_SLOTS // (len(SIZES) * len(GAPS)))
    return [min(per, seeds - i) for i in range(0, seeds, per)]


def condition_config(noise: float, dropout: str, n: int) -> EnvConfig:
    """Env configuration of a condition (the EKF reads its noise model from here)."""
    return make_config(
        camera={
            "n_slots": n,
            "noise": {"model": "uniform" if noise else "none", "level": noise},
            "dropout": {"kind": dropout},
        }
    )


def streams_for(study: Study, noise: float, dropout: str):
    """Yield ``(approach, config, streams)`` for every approach and seed chunk of a condition."""
    for a, approach in enumerate(APPROACHES):
        for c, seeds in enumerate(chunk_sizes(study.seeds)):
            n = seeds * len(SIZES) * len(GAPS)
            config = condition_config(noise, dropout, n)
            rng = np.random.default_rng([study.seed, a, c])
            yield approach, config, make_streams(approach, noise, dropout, seeds, config, rng)


def run_study(study: Study, progress=None) -> dict:
    """Every condition x estimator, then the initial-guess sweep; returns the JSON-ready results."""
    results, over_time = [], {}
    for noise in study.noise_levels:
        for dropout in study.dropouts:
            acc = {name: Accumulator() for name in ESTIMATORS}
            dt = None
            for approach, config, streams in streams_for(study, noise, dropout):
                dt = streams.dt
                for name in ESTIMATORS:
                    acc[name].add(approach, streams, *run_layer(make_layer(name, config), streams))
                _tick(progress)
            for name in ESTIMATORS:
                results.append({"noise": noise, "dropout": dropout, "estimator": name})
                results[-1].update(acc[name].result())
            if dropout == SWEEP_CONDITION[1]:
                over_time[f"{noise:g}"] = {n: acc[n].over_time(dt) for n in ESTIMATORS}
    sweep = {"condition": {"noise": SWEEP_CONDITION[0], "dropout": SWEEP_CONDITION[1]}}
    guesses = [("ekf", g) for g in study.ekf_l0] + [
        (name, w) for name in ESTIMATORS if name != "ekf" for w in study.fast_omega0
    ]
    acc = {key: Accumulator() for key in guesses}
    for approach, config, streams in streams_for(study, *SWEEP_CONDITION):
        for name, guess in guesses:
            layer = make_layer(name, config, guess)
            acc[(name, guess)].add(approach, streams, *run_layer(layer, streams))
        _tick(progress)
    sweep["rows"] = [
        {"estimator": name, "guess": guess, **_headline(acc[(name, guess)].result())}
        for name, guess in guesses
    ]
    return {"results": results, "error_over_time": over_time, "sweep": sweep}


def _headline(result: dict) -> dict:
    keys = ("passes", "converged", "t5_median", "median_size", "rms_size", "rms_range")
    return {k: result[k] for k in keys}


def _tick(progress) -> None:
    if progress is not None:
        progress.update(1)


def units(study: Study) -> int:
    """Progress units of a run: one per approach and seed chunk of each condition and the sweep."""
    per_condition = len(APPROACHES) * len(chunk_sizes(study.seeds))
    return per_condition * (len(study.noise_levels) * len(study.dropouts) + 1)


# ---------------------------------------------------------------------------------- discretisation
#: Yaw rates (rad/s), gains and frame periods (s) of the discretisation table.
DISCRETISATION_YAW_RATES = (0.0, 0.25, 0.5, 1.0)
DISCRETISATION_GAINS = {"paper": PAPER_GAINS, "camera-20hz": CAMERA_20HZ_GAINS}
DISCRETISATION_PERIODS = (0.05, 0.02, 0.01)
#: Step (s) of the continuous-time reference: the estimator fed the exact geometry every 0.1 ms.
CONTINUOUS_DT = 1e-4
#: The obstacle of the discretisation streams: radius (m), start range (m) and bearing (rad) from
#: the robot, on the inner side of the turn; the stream lasts :data:`DISCRETISATION_SECONDS`.
DISCRETISATION_OBSTACLE = (1.0, 4.5, 0.35)
DISCRETISATION_SECONDS = 3.0


def _size_errors(gains: EstimatorGains, dt: float, r: float, known_input: bool) -> np.ndarray:
    """Relative errors of Eq. (25)'s ``L_hat`` per frame after :data:`SETTLE` s, noise-free, robot
    at :data:`SPEED` and yaw rate ``r`` (the estimator told that ``r``), frame period ``dt``."""
    from ..agents.reference.estimator import FastEstimator

    radius, z0, bearing = DISCRETISATION_OBSTACLE
    centre = np.array([[z0 * math.cos(bearing), z0 * math.sin(bearing)]])
    frames = int(round(DISCRETISATION_SECONDS / dt))
    pose = approach_poses(r, dt, frames)
    track = FastEstimator(gains, dt, known_input)
    errors = []
    for k in range(frames):
        alpha, beta, _ = true_angles(*pose[k], centre, np.array([radius]))
        if k == 0:
            track.reset(float(alpha[0]), float(beta[0]))
        track.step(True, float(alpha[0]), float(beta[0]), SPEED, r)
        if (k + 1) * dt >= SETTLE:
            errors.append(abs(track.l_hat - radius) / radius)
    return np.array(errors)


def discretisation_table() -> dict:
    """Median relative size error (Eq. 25, noise-free) of the per-frame exact zero-order hold
    (``held``), the hold with the known yaw-rate input and the hold's gain (``known-input``,
    :class:`~baselines.agents.reference.estimator.FastEstimator`'s option) and the continuous-time
    estimator fed the exact geometry every :data:`CONTINUOUS_DT` s (``continuous``), per yaw rate x
    gains x frame period. One obstacle (:data:`DISCRETISATION_OBSTACLE`) on the inner side of a
    constant-rate turn at 1 m/s, errors from :data:`SETTLE` s to :data:`DISCRETISATION_SECONDS`."""
    rows = []
    for name, base in DISCRETISATION_GAINS.items():
        gains = dataclasses.replace(base, l_min=0.5, l_max=2.0)
        for r in DISCRETISATION_YAW_RATES:
            continuous = float(np.median(_size_errors(gains, CONTINUOUS_DT, r, False)))
            for dt in DISCRETISATION_PERIODS:
                rows.append(
                    {
                        "gains": name,
                        "yaw_rate": r,
                        "dt": dt,
                        "held": float(np.median(_size_errors(gains, dt, r, False))),
                        "known_input": float(np.median(_size_errors(gains, dt, r, True))),
                        "continuous": continuous,
                    }
                )
    return {
        "obstacle": dict(zip(("radius", "range", "bearing"), DISCRETISATION_OBSTACLE)),
        "speed": SPEED,
        "settle": SETTLE,
        "seconds": DISCRETISATION_SECONDS,
        "continuous_dt": CONTINUOUS_DT,
        "rows": rows,
    }


def sec4_size_errors(dt: float = 0.05) -> list[dict]:
    """The reference agent's median size error (its fused ``L_hat`` over the tracked frames, the
    harness's ``size_error``) on the noise-free Sec. IV episode, seed 0, per gains and frame model
    (``known_input`` on, the agent's default, and off)."""
    from ..harness.episode import run_episode

    config = make_config(
        dt=dt,
        scenario={"kind": "paper"},
        camera={"noise": {"model": "uniform", "level": 0.0}, "dropout": {"kind": "none"}},
    )
    rows = []
    for gains in DISCRETISATION_GAINS:
        for known_input in (False, True):
            kwargs = {"gains": gains, "known_input": known_input}
            metrics = run_episode("reference", config, 0, agent_kwargs=kwargs).metrics
            rows.append(
                {
                    "gains": gains,
                    "known_input": known_input,
                    "dt": dt,
                    "size_error": metrics["size_error"],
                    "outcome": metrics["outcome"],
                }
            )
    return rows
