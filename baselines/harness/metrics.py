"""Per-episode metrics of the benchmark, each one function on recorded arrays.

The evaluator (:mod:`baselines.harness.evaluation`) records, per episode, the true robot positions
``positions`` (``(T + 1, 2)``, m: the start and the position after each of the ``T`` steps, from
``info["privileged"]["pose"]``), the per-step ``info`` fields, the rewards, the CPU time of each
``agent.act`` call and, for agents whose ``diagnostics()`` report ``estimates``, their size and range
estimates next to the truth. Each function below turns some of these into one number (or one array),
so a metric is defined in one place and tested on hand-built trajectories.

Conventions: clearances are distances from the robot's centre to obstacle surfaces (the robot disc is
not subtracted, as ``info["clearance"]``); a danger zone is the disc of radius ``L_i + d``; rates are
per episode; an episode that neither reaches the goal nor collides is a ``timeout`` (time limit or the
corridor truncation).
"""

from __future__ import annotations

import math

import numpy as np

#: The three exclusive outcomes of an episode.
OUTCOMES = ("success", "collision", "timeout")


def episode_outcome(is_success: bool, collision: bool) -> str:
    """``"success"``, ``"collision"`` or ``"timeout"`` from the last step's ``info`` flags.

    The env terminates on success or collision and truncates otherwise (time limit or leaving the
    corridor): both truncations count as a timeout. Success and collision together cannot happen
    (the env never reports success on a collision step); if given, collision wins.
    """
    if collision:
        return "collision"
    return "success" if is_success else "timeout"


def episode_return(rewards) -> float:
    """Undiscounted return: the sum of the per-step rewards (the env's total, all terms)."""
    return float(np.sum(np.asarray(rewards, dtype=float)))


def _distances(positions, centres) -> np.ndarray:
    """Distances ``(T, n)`` from each position ``(T, 2)`` to each obstacle centre ``(n, 2)``."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    return np.hypot(p[:, None, 0] - c[None, :, 0], p[:, None, 1] - c[None, :, 1])


def inside_danger(positions, centres, danger_radii) -> np.ndarray:
    """Boolean ``(T,)``: position inside any true danger zone (distance to a centre below ``L_i + d``)."""
    r_d = np.asarray(danger_radii, dtype=float).reshape(-1)
    return np.any(_distances(positions, centres) < r_d[None, :], axis=1)


def danger_time(positions, centres, danger_radii, dt: float) -> float:
    """Seconds spent inside true danger zones (the benchmark's safety cost).

    ``dt`` times the number of steps whose end position ``positions[1:]`` lies inside a zone: the
    rectangle rule of the env's per-step ``info["cost"]`` (1 inside, 0 outside), so it equals
    ``dt * sum(cost)`` over the episode.
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be positive, got {dt}")
    return float(
        dt * np.count_nonzero(inside_danger(np.asarray(positions)[1:], centres, danger_radii))
    )


def min_clearance(positions, centres, radii) -> float:
    """Smallest distance (m) from the executed path to any obstacle surface; ``inf`` without obstacles.

    The path is the polyline through the recorded positions, so a pass close to an obstacle between
    two frames is not missed: per segment ``[p_k, p_k+1]`` and obstacle the distance from the centre to
    the segment, minus the radius ``L_i``. Negative when the robot's centre entered an obstacle.
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if c.shape[0] == 0:
        return math.inf
    if p.shape[0] == 1:
        return float(np.min(_distances(p, c) - r[None, :]))
    a, e = p[:-1], np.diff(p, axis=0)  # segment starts (K, 2) and vectors (K, 2)
    rel = c[None, :, :] - a[:, None, :]  # (K, n, 2)
    e2 = np.einsum("kd,kd->k", e, e)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(e2 > 0.0, np.einsum("knd,kd->kn", rel, e) / e2, 0.0)
    u = np.clip(u, 0.0, 1.0)
    closest = a[:, None, :] + u[..., None] * e[:, None, :]
    dist = np.hypot(closest[..., 0] - c[None, :, 0], closest[..., 1] - c[None, :, 1])
    return float(np.min(dist - r[None, :]))


def path_length(positions) -> float:
    """Length (m) of the polyline through the recorded positions: the distance travelled."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))


def path_length_ratio(positions, prescribed_length: float) -> float:
    """Distance travelled over the prescribed path's length (1 for a perfect follower to the goal).

    Above 1 measures the detour an avoidance manoeuvre costs (the paper's Remark 2 trade-off);
    meaningful for episodes that reach the goal, below 1 for episodes cut short.
    """
    if not prescribed_length > 0.0:
        raise ValueError(f"prescribed path length must be positive, got {prescribed_length}")
    return path_length(positions) / float(prescribed_length)


def spl(success: bool, travelled: float, shortest: float) -> float:
    """Success weighted by path length (SPL, Anderson et al. 2018) of one episode.

    ``S l / max(p, l)`` with ``S`` 1 for a success and 0 otherwise, ``p`` the distance travelled
    (:func:`path_length`) and ``l`` the shortest feasible path's length. This benchmark states the
    prescribed path's length as the stand-in for ``l``: it is the path the task asks for, and it
    crosses every danger zone, so the shortest safe path is at least as long (an SPL of 1 means the
    goal was reached without any detour from the prescribed path). In ``[0, 1]``.
    """
    if not shortest > 0.0:
        raise ValueError(f"shortest path length must be positive, got {shortest}")
    if not success:
        return 0.0
    return float(shortest) / max(float(travelled), float(shortest))


def safe_success(outcome: str, danger_seconds: float) -> bool:
    """A success that never collided and spent no time inside a true danger zone (the safe SPL's ``S``)."""
    return outcome == "success" and danger_seconds == 0.0


def time_to_goal(outcome: str, final_time: float) -> float:
    """Simulated seconds to reach the goal; NaN unless the episode succeeded."""
    return float(final_time) if outcome == "success" else math.nan


def mean_abs_cross_track(cross_track) -> float:
    """Mean absolute cross-track error (m) to the prescribed path over the steps of the episode."""
    e = np.asarray(cross_track, dtype=float).reshape(-1)
    return float(np.mean(np.abs(e))) if e.size else math.nan


def ms_per_step(act_seconds) -> float:
    """Mean CPU time of one ``agent.act`` call (the process's, ``time.process_time``), in
    milliseconds: the agent's compute per step. Not wall time, which on a shared machine grows with
    whatever else runs (the same episodes measured niced beside other work read up to 5x slower)."""
    s = np.asarray(act_seconds, dtype=float).reshape(-1)
    return float(1e3 * np.mean(s)) if s.size else math.nan


def slots_to_obstacles(slot_values, slot_obstacle, n_obstacles: int) -> np.ndarray:
    """Re-index per-slot values by obstacle: ``out[..., k]`` is the value of the slot tracking obstacle ``k``.

    ``slot_obstacle`` ``(n_slots,)`` for one frame or ``(T, n_slots)`` for a series, from
    ``info["privileged"]["slot_obstacle"]`` (-1 for a free slot); ``slot_values`` has the same leading
    shape, possibly with trailing axes (e.g. ``(T, n_slots, 2)`` centres). The result has the slot
    axis replaced by ``n_obstacles``; obstacles no slot tracks get NaN.
    """
    idx = np.asarray(slot_obstacle, dtype=int)
    v = np.asarray(slot_values, dtype=float)
    out = np.full(idx.shape[:-1] + (n_obstacles,) + v.shape[idx.ndim :], np.nan)
    where = np.nonzero(idx >= 0)
    out[where[:-1] + (idx[where],)] = v[where]
    return out


def track_age(times, slot_obstacle) -> np.ndarray:
    """Seconds since each slot was bound to its current obstacle, ``(T, n_slots)`` (uncapped).

    ``slot_obstacle`` ``(T, n_slots)`` per frame (-1 free); a track starts at the first frame and
    whenever a slot's obstacle changes (a release, a new binding).
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    so = np.asarray(slot_obstacle).reshape(t.size, -1)
    frame = np.broadcast_to(np.arange(t.size)[:, None], so.shape)
    change = np.ones(so.shape, dtype=bool)
    change[1:] = so[1:] != so[:-1]
    start = np.maximum.accumulate(np.where(change, frame, 0), axis=0)
    return t[:, None] - t[start]


def relative_error(estimate, truth) -> np.ndarray:
    """``|estimate - truth| / truth`` elementwise (NaN where the estimate is missing)."""
    est = np.asarray(estimate, dtype=float)
    true = np.asarray(truth, dtype=float)
    return np.abs(est - true) / true


def median_relative_error(estimate, truth) -> float:
    """Median over all finite entries of :func:`relative_error`; NaN when there is none.

    Per episode this is the size error (``L_hat`` against the true radius ``L``) or range error
    (``z_hat`` against the true centre distance) over every frame at which a slot tracks an obstacle.
    The median is robust to the estimator's start-up transient, which the over-time plot shows.
    """
    err = relative_error(estimate, truth)
    err = err[np.isfinite(err)]
    return float(np.median(err)) if err.size else math.nan
