"""The evaluation harness: run an agent on a suite's episodes, in a process pool, and write the results.

One episode is :func:`baselines.harness.episode.run_episode` (the env from the suite's config, the agent,
the recorded poses, infos, rewards, act times and estimates). :mod:`baselines.harness.metrics` turns its
record into one row of ``episodes.csv`` (:data:`EPISODE_COLUMNS`); :func:`summarize` turns the rows
into ``summary.json``.

Determinism. Every episode is independent: a fresh env reset with the episode's seed and a fresh
agent built with that same seed (so even ``random`` draws the same actions), in whatever process.
The episodes run on a :class:`~baselines.harness.backends.Backend`: this process, a local process
pool (``workers > 1``) or a Ray cluster (``--backend ray``), one job per episode. A job receives only
names, seeds and config overrides (:class:`EpisodeTask`) and rebuilds everything itself; results are
put back in episode order. So ``episodes.csv`` is identical for any worker count and either backend,
except the timing column :data:`TIMING_COLUMNS` (wall-clock time). Workers know the agents of the
registry table (:data:`baselines.agents.registry.AGENTS`); one registered at run time by a script is
unknown to them (use ``workers=1`` for it).

Files (each written atomically by :mod:`baselines.harness.io`): ``trajectories/*.npz`` (when kept),
``episodes.csv`` and ``summary.json``, committed as a whole by ``manifest.json``, written last
(:func:`baselines.harness.io.commit_folder`): a reader trusts a folder whose manifest matches
(:func:`baselines.agents.manifest.check_committed`), never a half-updated one. While it runs, every finished
episode is kept in ``.episodes/`` (:class:`EpisodeCache`), so ``--resume`` after an interruption runs
only the episodes that had not finished, with the same inputs; the commands remove ``.episodes/`` once
the results are committed.

Processes. A worker that dies mid-run (killed, out of memory) has its episodes run once more, and a
second death ends the run with a one-line :class:`~baselines.harness.backends.WorkerError`
(finished episodes stay in the cache for ``--resume``); see :mod:`baselines.harness.backends`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pickle
import shutil
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from vision_avoid_env.config import make_config

from ..agents.registry import AGENTS
from ..errors import BAD_INPUT, UsageError
from ..extras import rl_extra_hint
from .backends import Backend
from .episode import EpisodeResult, check_agent, run_episode
from .io import (
    atomic_write_bytes,
    commit_folder,
    file_digest,
    make_subdir,
    prepare_out_dir,
    uncommit_folder,
    write_csv,
    write_json,
    write_npz,
)
from .stats import bootstrap_interval, wilson_interval
from .suites import Suite, check_seed_range

#: Columns of ``episodes.csv``, in order.
EPISODE_COLUMNS = (
    "episode",
    "seed",
    "outcome",
    "success",
    "collision",
    "timeout",
    "return",
    "cost",
    "min_clearance",
    "path_length_ratio",
    "spl",
    "safe_spl",
    "time_to_goal",
    "mean_abs_cross_track",
    "steps",
    "sim_time",
    "n_obstacles",
    "n_oversize",
    "size_error",
    "range_error",
    "deformations",
    "deformation_failures",
    "policy_ms_per_step",
)
#: Columns that measure wall-clock time: the only ones that differ between identical runs.
TIMING_COLUMNS = ("policy_ms_per_step",)
#: Keys of ``summary.json`` besides ``ci`` (which holds the interval of every rate and mean); its
#: ``policy`` (like the ``policy_ms_per_step`` column) names the agent, kept for the result files.
SUMMARY_KEYS = (
    "policy",
    "suite",
    "episodes",
    "seed",
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "mean_return",
    "mean_cost",
    "mean_min_clearance",
    "worst_min_clearance",
    "mean_path_length_ratio",
    "mean_spl",
    "mean_safe_spl",
    "mean_time_to_goal",
    "policy_ms_per_step",
)
#: Confidence level of every interval in the summaries.
CONFIDENCE = 0.95


# ---------------------------------------------------------------------------------- the pool
@dataclass(frozen=True)
class EpisodeTask:
    """Everything a worker needs to rebuild and run one episode: names, seeds, config overrides
    (``env``: the truth; ``told``: the suite's ``agent`` overrides, what its agents are told)."""

    agent: str
    suite: str
    env: Mapping[str, Any]
    told: Mapping[str, Any]
    seed: int
    episode: int
    keep_trajectory: bool = False


def run_task(task: EpisodeTask) -> EpisodeResult:
    """Run one :class:`EpisodeTask` (in any process); the row gets the task's episode index."""
    env_config = make_config(task.env)
    agent_config = env_config.replace(**task.told)
    where = f"agent '{task.agent}' on suite '{task.suite}', seed {task.seed}"
    try:
        result = run_episode(
            task.agent, env_config, task.seed, agent_config, keep_trajectory=task.keep_trajectory
        )
    except BAD_INPUT as exc:  # bad input (e.g. a corrupt model file): one line, no traceback
        raise type(exc)(f"{where}: {exc}") from None
    except Exception as exc:
        hint = rl_extra_hint(exc)  # a learned agent without the rl extra: say how to get it
        if hint is not None:
            raise UsageError(f"{where}: {hint}") from None
        raise RuntimeError(f"{where} failed: {type(exc).__name__}: {exc}") from exc
    result.metrics["episode"] = task.episode
    return result


def package_version() -> str:
    """The installed version of this project (part of what a cached episode depends on)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("vision-avoid-env")
    except PackageNotFoundError:
        return "unknown"


def agent_files(agent: str) -> list[FilePath]:
    """The files an agent is loaded from: none for a registered built-in one or a
    ``module:factory``; ``model.zip``, ``run.json`` and the normalisation statistics for a learned
    one (a shipped name, one of its training seeds, or a model path)."""
    from ..agents.learned.loading import model_files, shipped_folder

    entry = AGENTS.get(agent)
    if entry is not None and entry.family == "learned" and "name" in entry.kwargs:
        where = shipped_folder(entry.kwargs["name"], entry.kwargs.get("training_seed"))
        if not (where / "model.zip").is_file():
            return []
    elif entry is not None or not os.path.exists(agent):
        return []
    else:
        where = agent
    return [f for f in model_files(where) if f.is_file()]


class EpisodeCache:
    """Finished episodes kept on disk so an interrupted ``evaluate``/``compare`` can ``--resume``.

    One file per finished episode, named by the episode's identity (agent, suite, seed, index),
    written atomically, so a killed run leaves only whole files. Each file also holds the fingerprint
    of the episode's inputs (:meth:`fingerprint`: the model files' contents, the resolved env and
    agent configs, which is what the suite sets, and the package version); a cached episode is reused
    only when that fingerprint is unchanged, else it runs afresh and :attr:`stale` counts it. A file
    that does not load is ignored and its episode run again. The files are pickles this package wrote
    itself in the output folder the user named; they are loaded only from there.
    """

    def __init__(self, folder: str | FilePath, resume: bool):
        self.folder = FilePath(folder)
        self.stale = 0
        self._fingerprints: dict[tuple, str] = {}
        if not resume and self.folder.is_dir():
            for old in self.folder.glob("*.pkl"):
                old.unlink()
        make_subdir(self.folder)

    def _file(self, task: EpisodeTask) -> FilePath:
        identity = (task.agent, task.suite, task.seed, task.episode, task.keep_trajectory)
        digest = hashlib.sha256(repr(identity).encode()).hexdigest()[:24]
        return self.folder / f"{digest}.pkl"

    def fingerprint(self, task: EpisodeTask) -> str:
        """SHA-256 of everything the episode's result depends on besides its identity (the same
        for every episode of an agent on a suite, so it is computed once per pair)."""
        key = (task.agent, repr(task.env), repr(task.told))
        if key not in self._fingerprints:
            env_config = make_config(task.env)
            inputs = {
                "env": env_config.to_dict(),
                "agent": env_config.replace(**task.told).to_dict(),
                "model": {f.name: file_digest(f) for f in agent_files(task.agent)},
                "version": package_version(),
            }
            text = json.dumps(inputs, sort_keys=True, default=repr)
            self._fingerprints[key] = hashlib.sha256(text.encode()).hexdigest()
        return self._fingerprints[key]

    def load(self, task: EpisodeTask) -> EpisodeResult | None:
        """The cached result of ``task``, or None (absent, unreadable, or for other inputs)."""
        try:
            fingerprint, result = pickle.loads(self._file(task).read_bytes())
        except (OSError, pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError):
            return None
        if fingerprint != self.fingerprint(task):
            self.stale += 1
            return None
        return result

    def store(self, task: EpisodeTask, result: EpisodeResult) -> None:
        atomic_write_bytes(self._file(task), pickle.dumps((self.fingerprint(task), result)))

    def remove(self) -> None:
        """Delete the cache (once the results it served are committed)."""
        shutil.rmtree(self.folder, ignore_errors=True)


def _progress_bar(total: int, done: int, desc: str, enabled: bool):
    """A tqdm bar on stderr starting at ``done`` (episodes kept from an interrupted run), or None
    when disabled or tqdm is not installed."""
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(
        total=total, initial=done, desc=desc, unit="ep", file=sys.stderr, dynamic_ncols=True
    )


def run_tasks(
    tasks: Sequence[EpisodeTask],
    workers: int = 1,
    progress: bool = False,
    desc: str = "episodes",
    cache: EpisodeCache | None = None,
    backend: Backend | None = None,
) -> list[EpisodeResult]:
    """Run ``tasks`` on ``backend`` (default: ``workers`` local processes, 1: this process); results
    in task order.

    With a ``cache``, tasks it already holds are not run again and every finished one is stored.
    """
    backend = Backend("local", workers) if backend is None else backend
    results: list[EpisodeResult | None] = [None] * len(tasks)
    if cache is not None:
        results = [cache.load(task) for task in tasks]
        if cache.stale:
            print(
                f"{cache.stale} cached episodes had other inputs (model files, configs, suite or "
                "package version changed): running them afresh",
                file=sys.stderr,
            )
    todo = [i for i, r in enumerate(results) if r is None]
    bar = _progress_bar(len(tasks), len(tasks) - len(todo), desc, progress)

    def finish(j: int, result: EpisodeResult) -> None:
        i = todo[j]
        results[i] = result
        if cache is not None:
            cache.store(tasks[i], result)
        if bar is not None:
            bar.update(1)

    try:
        backend.run(run_task, [tasks[i] for i in todo], finish)
    finally:
        if bar is not None:
            bar.close()
    return results


# ---------------------------------------------------------------------------------- evaluations
@dataclass
class Evaluation:
    """The episodes of one agent on one suite."""

    agent: str
    suite: Suite
    seed: int
    results: list[EpisodeResult] = field(default_factory=list)
    _summary: dict[str, Any] | None = field(default=None, init=False, repr=False)

    @property
    def rows(self) -> list[dict[str, Any]]:
        """The ``episodes.csv`` rows in episode order."""
        return [r.metrics for r in self.results]

    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` content (see :func:`summarize`), computed once the results are in."""
        if self._summary is None:
            self._summary = summarize(self.rows, self.agent, self.suite.name, self.seed)
        return self._summary


def evaluate_grid(
    agents: Sequence[str],
    suites: Sequence[Suite],
    episodes: int | None = None,
    seed: int = 0,
    workers: int = 1,
    trajectories: str = "none",
    progress: bool = False,
    cache: EpisodeCache | None = None,
    backend: Backend | None = None,
) -> list[Evaluation]:
    """Evaluate every agent on every suite (one shared set of jobs); one :class:`Evaluation` per pair.

    ``episodes`` defaults to each suite's own count; ``seed`` shifts every suite's seed range;
    ``trajectories`` keeps the trajectories of ``"none"``, the ``"first"`` or ``"all"`` episodes;
    ``cache`` (see :class:`EpisodeCache`) makes the run resumable; ``backend`` says where the
    episodes run (default: ``workers`` local processes, see :func:`run_tasks`).
    """
    if trajectories not in ("none", "first", "all"):
        raise ValueError(f"trajectories must be 'none', 'first' or 'all', got {trajectories!r}")
    for name in agents:
        check_agent(name)
    tasks, spans, evaluations = [], [], []
    for suite in suites:
        seeds = suite.seeds(episodes, seed)
        for name in agents:
            begin = len(tasks)
            for i, s in enumerate(seeds):
                keep = trajectories == "all" or (trajectories == "first" and i == 0)
                tasks.append(EpisodeTask(name, suite.name, suite.env, suite.agent, s, i, keep))
            spans.append((begin, len(tasks)))
            evaluations.append(Evaluation(name, suite, seed))
    results = run_tasks(tasks, workers, progress, "evaluate", cache, backend)
    for evaluation, (begin, end) in zip(evaluations, spans):
        evaluation.results = results[begin:end]
    return evaluations


def evaluate(
    agent: str,
    suite: Suite,
    episodes: int | None = None,
    seed: int = 0,
    workers: int = 1,
    keep_trajectories: bool = False,
    progress: bool = False,
    cache: EpisodeCache | None = None,
    backend: Backend | None = None,
) -> Evaluation:
    """Evaluate ``agent`` on ``suite`` (see :func:`evaluate_grid`)."""
    check_seed_range(suite.episodes if episodes is None else episodes, seed)
    trajectories = "all" if keep_trajectories else "none"
    (evaluation,) = evaluate_grid(
        [agent], [suite], episodes, seed, workers, trajectories, progress, cache, backend
    )
    return evaluation


def _rate(rows, key: str) -> tuple[float, tuple[float, float]]:
    k = sum(bool(r[key]) for r in rows)
    n = len(rows)
    return (k / n if n else math.nan), wilson_interval(k, n, CONFIDENCE)


def _mean(values) -> tuple[float, tuple[float, float]]:
    x = np.asarray([v for v in values if not math.isnan(v)], dtype=float)
    mean = float(np.mean(x)) if x.size else math.nan
    return mean, bootstrap_interval(x, CONFIDENCE)


def summarize(rows: Sequence[Mapping[str, Any]], agent: str, suite: str, seed: int) -> dict:
    """Summary of episode rows: rates with Wilson intervals, means with bootstrap intervals.

    Rates and ``mean_return``, ``mean_cost``, ``mean_min_clearance``, ``mean_spl``, ``mean_safe_spl``
    (:func:`~baselines.harness.metrics.spl`, a failure scoring 0) and ``policy_ms_per_step`` are over
    all episodes; ``worst_min_clearance`` is the smallest minimum clearance of any episode (no
    interval); ``mean_path_length_ratio`` and ``mean_time_to_goal`` are over the successful episodes
    only (a collision cuts the path short; NaN, written ``null``, when none succeeded). ``ci`` maps
    each rate and mean to its 95% interval ``[low, high]``.
    """
    success = [r for r in rows if r["success"]]
    out: dict[str, Any] = {"policy": agent, "suite": suite, "episodes": len(rows), "seed": seed}
    ci: dict[str, tuple[float, float]] = {}
    for key, column in (
        ("success_rate", "success"),
        ("collision_rate", "collision"),
        ("timeout_rate", "timeout"),
    ):
        out[key], ci[key] = _rate(rows, column)
    means = (
        ("mean_return", "return", rows),
        ("mean_cost", "cost", rows),
        ("mean_min_clearance", "min_clearance", rows),
        ("mean_path_length_ratio", "path_length_ratio", success),
        ("mean_spl", "spl", rows),
        ("mean_safe_spl", "safe_spl", rows),
        ("mean_time_to_goal", "time_to_goal", success),
        ("policy_ms_per_step", "policy_ms_per_step", rows),
    )
    for key, column, subset in means:
        out[key], ci[key] = _mean([float(r[column]) for r in subset])
        if key == "mean_min_clearance":
            clearances = [float(r["min_clearance"]) for r in rows]
            out["worst_min_clearance"] = min(clearances) if clearances else math.nan
    out["ci"] = {k: list(v) for k, v in ci.items()}
    return {k: out[k] for k in (*SUMMARY_KEYS, "ci")}


def trajectory_file(out_dir: str | FilePath, row: Mapping[str, Any]) -> FilePath:
    """Where the trajectory NPZ of an episode row goes under ``out_dir``."""
    return (
        FilePath(out_dir) / "trajectories" / f"episode_{row['episode']:05d}_seed_{row['seed']}.npz"
    )


def write_evaluation(out_dir: str | FilePath, evaluation: Evaluation) -> dict:
    """Write ``trajectories/*.npz`` (kept ones), ``episodes.csv`` and ``summary.json``, then commit
    them with ``manifest.json`` (see the module docstring); return the summary."""
    out_dir = prepare_out_dir(out_dir)
    uncommit_folder(out_dir)
    kept = [r for r in evaluation.results if r.trajectory is not None]
    if kept:
        make_subdir(out_dir / "trajectories")
    names = []
    for result in kept:
        arrays = dict(result.trajectory)
        arrays["policy"] = np.array(evaluation.agent)
        arrays["suite"] = np.array(evaluation.suite.name)
        path = write_npz(trajectory_file(out_dir, result.metrics), arrays)
        names.append(path.relative_to(out_dir).as_posix())
    write_csv(out_dir / "episodes.csv", evaluation.rows, EPISODE_COLUMNS)
    summary = evaluation.summary()
    write_json(out_dir / "summary.json", summary)
    commit_folder(out_dir, [*names, "episodes.csv", "summary.json"])
    return summary
