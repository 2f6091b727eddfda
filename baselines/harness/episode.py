"""One evaluation episode: resolve the agent (a registry name, a model path or ``module:factory``),
run it on a fresh env reset with the episode's seed, and record what :mod:`baselines.harness.metrics`
needs.

:func:`run_episode` builds the env from the suite's config and the agent from what it may know of the
config it is told (:meth:`~baselines.harness.suites.Suite.agent_config`, reduced to
:class:`~baselines.agents.settings.AgentSettings`) and the episode's scenario seed. It records the
true poses, the per-step ``info`` fields, the rewards, the CPU time of every ``agent.act`` call and,
for agents whose ``diagnostics()`` report ``estimates``, their per-slot size and range estimates next
to the truth (``info["privileged"]``: ``slot_obstacle``, ``radii``, ``range``). The harness reads
the truth; an agent is handed it only if its registry entry is ``privileged``
(:func:`agent_info`). :mod:`baselines.harness.evaluation` runs many of these in a pool and writes
the results.
"""

from __future__ import annotations

import importlib
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from vision_avoid_env.config import EnvConfig
from vision_avoid_env.env import VisionAvoidEnv

from ..agents.protocol import Agent
from ..agents.registry import AGENTS, agent_entry, is_privileged, make_agent
from ..agents.settings import AgentSettings, as_agent_settings
from ..errors import UsageError
from . import metrics


# ---------------------------------------------------------------------------------- agents
def check_agent(name_or_path: str) -> str:
    """Validate an ``--agent`` value without running it; return it.

    A registered name is accepted; an existing path must be a trained model (a training output
    folder or a model ``.zip`` in one, see :func:`baselines.agents.learned.loading.model_files`),
    else a one-line :class:`~baselines.errors.FileError`; ``module:factory`` must name an importable
    callable (:func:`agent_factory`). Anything else is an unknown agent
    (:class:`~baselines.errors.UsageError`).
    """
    if name_or_path in AGENTS:
        return name_or_path
    if os.path.exists(name_or_path):
        from ..agents.learned.loading import model_files

        model_files(name_or_path)
        return name_or_path
    if agent_factory(name_or_path) is not None:
        return name_or_path
    agent_entry(name_or_path)  # raises: unknown agent
    return name_or_path


def resolve_agent(
    name_or_path: str, settings: AgentSettings | EnvConfig | None = None, seed: int = 0, **kwargs
) -> Agent:
    """The agent for a registry name, a trained model's path or ``module:factory``, told
    ``settings`` (an env configuration is reduced to what an agent may know; default: that of the
    default env, ``VisionAvoid-v1``). Only a registry entry can be privileged: an agent from a path or
    a ``module:factory`` is handed no ground truth.

    ``kwargs`` go to a registered agent's factory. Model files are pickles: they execute code when
    loaded, so only paths the user names (or the shipped models) are ever loaded.
    """
    settings = as_agent_settings(EnvConfig() if settings is None else settings)
    if check_agent(name_or_path) in AGENTS:
        return make_agent(name_or_path, settings, seed=seed, **kwargs)
    factory = None if os.path.exists(name_or_path) else agent_factory(name_or_path)
    if factory is not None:
        return factory(settings, seed=seed, **kwargs)
    from ..agents.learned.loading import load_learned_agent

    return load_learned_agent(name_or_path, settings)


def agent_info(info: Mapping[str, Any], privileged: bool) -> Mapping[str, Any]:
    """What an agent is handed of an env ``info``: all of it for a ``privileged`` agent, else a copy
    without ``info["privileged"]`` (ground truth), so that reading it fails (``KeyError``)."""
    if privileged:
        return info
    return {key: value for key, value in info.items() if key != "privileged"}


def agent_factory(spec: str):
    """The factory named by an agent spec ``module:factory`` (``my_pkg.agents:make``), imported; None
    if ``spec`` has no such form. The factory is called as a registered one is:
    ``factory(settings, seed=..., **kwargs) -> Agent`` with
    :class:`~baselines.agents.settings.AgentSettings`. A module that does not import or an attribute
    that is not callable is a one-line :class:`~baselines.errors.UsageError`.
    """
    module_name, sep, attribute = spec.partition(":")
    if not (sep and module_name and attribute):
        return None
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise UsageError(f"cannot import the agent module '{module_name}' ({exc})") from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise UsageError(f"'{spec}' names no callable agent factory in '{module_name}'")
    return factory


# ---------------------------------------------------------------------------------- one episode
@dataclass
class EpisodeResult:
    """One episode's metrics row, and optionally its trajectory and estimation-error samples.

    ``estimation`` (estimating agents only) holds 1-D arrays over every (frame, slot) at which a slot
    tracks an obstacle: ``track_age`` (s since the slot was bound), ``size_error`` and ``range_error``
    (relative, see :func:`baselines.harness.metrics.relative_error`); the compare plots aggregate them.
    """

    metrics: dict[str, Any]
    trajectory: dict[str, np.ndarray] | None = None
    estimation: dict[str, np.ndarray] | None = None


_ESTIMATE_KEYS = ("l_hat", "z_hat", "r_d_hat")


def slot_estimates(estimates, n_slots: int) -> np.ndarray:
    """Per-slot estimates as an array ``(n_slots, 5)``: ``l_hat, z_hat, r_d_hat, centre_x, centre_y``.

    ``estimates`` is what an agent's ``diagnostics()["estimates"]`` holds: a sequence with one entry
    per track slot (a mapping with ``l_hat``, ``z_hat``, ``r_d_hat``, ``centre_hat``, or None for a
    slot without an estimate), or a mapping of those keys to per-slot arrays, with an optional boolean
    ``valid`` array (slots without an estimate yet). Missing values are NaN.
    """
    out = np.full((n_slots, 5), np.nan)
    if isinstance(estimates, Mapping):
        for j, key in enumerate(_ESTIMATE_KEYS):
            if estimates.get(key) is not None:
                out[:, j] = np.asarray(estimates[key], dtype=float).reshape(n_slots)
        if estimates.get("centre_hat") is not None:
            out[:, 3:] = np.asarray(estimates["centre_hat"], dtype=float).reshape(n_slots, 2)
        if estimates.get("valid") is not None:
            out[~np.asarray(estimates["valid"], dtype=bool).reshape(n_slots)] = np.nan
        return out
    for i, entry in enumerate(estimates):
        if entry is None:
            continue
        for j, key in enumerate(_ESTIMATE_KEYS):
            if entry.get(key) is not None:
                out[i, j] = float(entry[key])
        if entry.get("centre_hat") is not None:
            out[i, 3:] = np.asarray(entry["centre_hat"], dtype=float).reshape(2)
    return out


def run_episode(
    agent_name: str,
    env_config: EnvConfig,
    seed: int,
    agent_config: EnvConfig | None = None,
    keep_trajectory: bool = False,
    agent_kwargs: Mapping[str, Any] | None = None,
) -> EpisodeResult:
    """Run one episode of ``agent_name`` on a fresh env reset with ``seed``; return its metrics.

    The agent is built from what it may know of ``agent_config`` (default: ``env_config``), ``seed``
    and ``agent_kwargs``; it is handed ``info["privileged"]`` only if its registry entry is
    privileged (:func:`agent_info`), at reset and after every step. Estimates are read from
    ``diagnostics()`` right after each ``act`` (they belong
    to that observation's frame) and compared with the truth in the ``info`` that came with the
    observation.

    The kept trajectory holds, over frames ``0..T`` (start and after each of the ``T`` steps): ``t``,
    ``pose`` (true ``x, y, psi``), ``camera`` (``(T + 1, n_slots, 5)`` observation table: ``s``,
    ``alpha``, ``beta``, time since seen, track age), ``slot_obstacle``, ``range_true``
    (``(T + 1, n)``), ``cost``/``cross_track`` (per step, ``(T,)``); per step: ``action``
    (normalised) and ``reward``; the scenario: ``centres``, ``radii``, ``danger_radii``, ``oversize``
    (indices with ``L > L_max``), ``path_original`` (``x, y, psi`` table), ``seed``, ``dt``. For
    estimating agents, per obstacle (the slot tracking it, NaN otherwise; last frame NaN, never
    acted on): ``l_hat``, ``z_hat``, ``r_d_hat`` ``(T + 1, n)`` and ``centre_hat`` ``(T + 1, n, 2)``.
    From the final ``diagnostics()``: ``path_planned`` and ``switch_times``/``switch_kinds`` (events).
    Each entry of ``diagnostics()["trace"]`` becomes ``trace_<key>``: ``(T,)`` for a number, ``(T, n)``
    per obstacle for a per-slot array.
    """
    env = VisionAvoidEnv(env_config)
    settings = AgentSettings.from_env_config(agent_config or env_config)
    agent = resolve_agent(agent_name, settings, seed=seed, **(agent_kwargs or {}))
    privileged = is_privileged(agent_name)
    n_slots = env_config.camera.n_slots
    obs, info = env.reset(seed=seed)
    agent.reset(obs, agent_info(info, privileged))
    path = info["path"]
    priv = info["privileged"]
    centres, radii, danger_radii = priv["centres"], priv["radii"], priv["danger_radii"]
    oversize = np.array(info["oversize"], dtype=int).reshape(-1)
    poses, times, cams = [priv["pose"]], [info["time"]], [obs["camera"]]
    slots, ranges = [priv["slot_obstacle"]], [priv["range"]]
    actions, rewards, costs, cross_track, act_seconds = [], [], [], [], []
    estimates, traces = [], []
    estimating = tracing = None
    while True:
        start = time.process_time()  # CPU time: what the agent costs, not the machine's load
        action = agent.act(obs)
        act_seconds.append(time.process_time() - start)
        if estimating is None or estimating or tracing:
            diag = agent.diagnostics()
            if estimating is None:
                estimating = "estimates" in diag
                tracing = keep_trajectory and isinstance(diag.get("trace"), Mapping)
            if estimating:
                estimates.append(slot_estimates(diag["estimates"], n_slots))
            if tracing:
                traces.append({k: np.array(v, dtype=float) for k, v in diag["trace"].items()})
        obs, reward, terminated, truncated, info = env.step(action)
        agent.observe_info(agent_info(info, privileged))
        priv = info["privileged"]
        actions.append(np.asarray(action, dtype=float).reshape(2))
        rewards.append(reward)
        costs.append(info["cost"])
        cross_track.append(info["cross_track_error"])
        poses.append(priv["pose"])
        times.append(info["time"])
        cams.append(obs["camera"])
        slots.append(priv["slot_obstacle"])
        ranges.append(priv["range"])
        if terminated or truncated:
            break
    env.close()

    pose = np.array(poses, dtype=float)
    xy = pose[:, :2]
    outcome = metrics.episode_outcome(info["is_success"], info["collision"])
    diag = agent.diagnostics()
    events = diag.get("events")
    kinds = [str(e["kind"]) for e in events] if events is not None else None
    danger_seconds = metrics.danger_time(xy, centres, danger_radii, env_config.dt)
    travelled = metrics.path_length(xy)
    row = {
        "seed": seed,
        "outcome": outcome,
        "success": outcome == "success",
        "collision": outcome == "collision",
        "timeout": outcome == "timeout",
        "return": metrics.episode_return(rewards),
        "cost": danger_seconds,
        "min_clearance": metrics.min_clearance(xy, centres, radii),
        "path_length_ratio": metrics.path_length_ratio(xy, path.length),
        "spl": metrics.spl(outcome == "success", travelled, path.length),
        "safe_spl": metrics.spl(
            metrics.safe_success(outcome, danger_seconds), travelled, path.length
        ),
        "time_to_goal": metrics.time_to_goal(outcome, info["time"]),
        "mean_abs_cross_track": metrics.mean_abs_cross_track(cross_track),
        "steps": len(actions),
        "sim_time": float(info["time"]),
        "n_obstacles": int(radii.size),
        "n_oversize": int(oversize.size),
        "size_error": math.nan,
        "range_error": math.nan,
        "deformations": kinds.count("deform") if kinds is not None else math.nan,
        "deformation_failures": kinds.count("deform_failed") if kinds is not None else math.nan,
        "policy_ms_per_step": metrics.ms_per_step(act_seconds),
    }
    slot_obstacle = np.array(slots, dtype=int)
    true_range = np.array(ranges, dtype=float).reshape(len(ranges), radii.size)
    camera = np.array(cams, dtype=np.float32).reshape(len(cams), n_slots, -1)
    estimation = est = None
    if estimating:
        est = np.array(estimates)  # (T, n_slots, 5): frames 0..T-1, the ones the agent acted on
        so = slot_obstacle[:-1]
        tracked = so >= 0
        k = np.where(tracked, so, 0)
        if radii.size:
            true_l = radii[k]
            true_z = np.take_along_axis(true_range[:-1], k, axis=1)
        else:
            true_l = true_z = np.full(so.shape, np.nan)
        size_err = metrics.relative_error(est[..., 0], true_l)[tracked]
        range_err = metrics.relative_error(est[..., 1], true_z)[tracked]
        row["size_error"] = metrics.median_relative_error(est[..., 0][tracked], true_l[tracked])
        row["range_error"] = metrics.median_relative_error(est[..., 1][tracked], true_z[tracked])
        estimation = {
            "track_age": metrics.track_age(np.array(times), slot_obstacle)[:-1][tracked],
            "size_error": size_err,
            "range_error": range_err,
        }
    trajectory = None
    if keep_trajectory:
        trajectory = {
            "t": np.array(times, dtype=float),
            "pose": pose,
            "action": np.array(actions, dtype=float).reshape(-1, 2),
            "reward": np.array(rewards, dtype=float),
            "cost": np.array(costs, dtype=float),
            "cross_track": np.array(cross_track, dtype=float),
            "camera": camera,
            "slot_obstacle": slot_obstacle,
            "range_true": true_range,
            "centres": np.asarray(centres, dtype=float).reshape(-1, 2),
            "radii": np.asarray(radii, dtype=float),
            "danger_radii": np.asarray(danger_radii, dtype=float),
            "oversize": oversize,
            "path_original": np.stack((path.x, path.y, path.psi), axis=1),
            "seed": np.array(seed),
            "dt": np.array(env_config.dt),
        }
        if est is not None:
            per_obstacle = np.full((pose.shape[0], radii.size, 5), np.nan)
            per_obstacle[:-1] = metrics.slots_to_obstacles(est, slot_obstacle[:-1], radii.size)
            trajectory["l_hat"] = per_obstacle[..., 0]
            trajectory["z_hat"] = per_obstacle[..., 1]
            trajectory["r_d_hat"] = per_obstacle[..., 2]
            trajectory["centre_hat"] = per_obstacle[..., 3:]
        planned = diag.get("path")
        if planned is not None:
            trajectory["path_planned"] = np.stack((planned.x, planned.y, planned.psi), axis=1)
        for key in traces[0] if traces else ():
            series = np.array([tr[key] for tr in traces], dtype=float)
            if series.ndim == 2 and series.shape[1] == n_slots:
                series = metrics.slots_to_obstacles(series, slot_obstacle[:-1], radii.size)
            trajectory[f"trace_{key}"] = series
        if events is not None:
            trajectory["switch_times"] = np.array([float(e["t"]) for e in events], dtype=float)
            trajectory["switch_kinds"] = np.array(kinds, dtype=str)
    return EpisodeResult(row, trajectory, estimation)
