"""Aggregate statistics over training seeds (rliable: Agarwal et al., "Deep Reinforcement Learning at
the Edge of the Statistical Precipice", NeurIPS 2021).

A learned algorithm is judged over its runs (one per training seed), not one run: each run's score
on a suite is its mean over that suite's episodes (success rate, mean return), and over an
algorithm's runs this module reports

* the interquartile mean (IQM: the mean of the middle 50% of the runs' scores, ``scipy``'s
  ``trim_mean(x, 0.25)``; with fewer than 4 runs nothing is trimmed and it equals the mean) and the
  mean,
* each with a 95% stratified bootstrap interval over the runs (rliable's
  ``get_interval_estimates``, percentile method, :data:`REPS` resamples from a fixed seed, so the
  numbers are a deterministic function of the algorithm's own scores, whatever else is aggregated
  beside it or ran before it in the process); one run gives the point itself,
* the performance profile (the fraction of runs whose score exceeds ``tau``, for ``tau`` in [0, 1])
  with its bootstrap band: :func:`performance_profile_figure`.

Non-learned agents keep their per-episode intervals (:mod:`baselines.harness.stats`); here a
deterministic agent is one run. rliable is part of the ``stats`` extra (with the ``rl`` one):
without it :func:`aggregate_runs` is a one-line error saying how to install it.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

import numpy as np

from ..errors import UsageError

#: Per-run scores aggregated: key of the run's summary -> label.
SCORES = (("success_rate", "success"), ("mean_return", "return"))
#: Bootstrap resamples of every interval.
REPS = 2000
#: Seed of the bootstrap.
BOOTSTRAP_SEED = 0
#: Interval level.
CONFIDENCE = 0.95
#: The one-line error without rliable.
STATS_EXTRA_HINT = "aggregating over seeds needs rliable: pip install 'vision-avoid-env[stats]'"


def _rliable():
    try:
        from rliable import library, metrics
    except ImportError:
        raise UsageError(STATS_EXTRA_HINT) from None
    return library, metrics


@contextmanager
def _seeded_bootstrap() -> Iterator[None]:
    """rliable's bootstraps draw their resamples from NumPy's global generator (its
    ``StratifiedBootstrap.update_indices`` calls ``np.random.choice`` and ignores the
    ``random_state`` it is given): seed that generator with :data:`BOOTSTRAP_SEED` for the block
    and put it back as it was, so an interval depends on its scores alone."""
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(BOOTSTRAP_SEED)  # noqa: NPY002
    try:
        with warnings.catch_warnings():  # arch deprecates the RandomState that rliable passes on
            warnings.simplefilter("ignore", FutureWarning)
            yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def aggregate_runs(scores: Mapping[str, Sequence[float]], reps: int = REPS) -> dict[str, dict]:
    """Algorithm -> ``{"runs", "iqm", "iqm_ci", "mean", "mean_ci"}`` of its runs' ``scores``; each
    algorithm is bootstrapped on its own from the fixed seed (:func:`_seeded_bootstrap`)."""
    library, metrics = _rliable()

    def iqm_and_mean(x):
        return np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x)])

    out = {}
    for algo, values in scores.items():
        runs = np.asarray(values, dtype=float).reshape(-1, 1)
        with _seeded_bootstrap():
            points, intervals = library.get_interval_estimates(
                {algo: runs}, iqm_and_mean, reps=reps, confidence_interval_size=CONFIDENCE
            )
        (iqm, mean), ci = points[algo], np.asarray(intervals[algo], dtype=float)
        if runs.shape[0] == 1:  # one run: no spread to resample
            ci = np.array([[iqm, mean], [iqm, mean]])
        out[algo] = {
            "runs": int(runs.shape[0]),
            "iqm": float(iqm),
            "iqm_ci": [float(ci[0, 0]), float(ci[1, 0])],
            "mean": float(mean),
            "mean_ci": [float(ci[0, 1]), float(ci[1, 1])],
        }
    return out


def aggregate_summaries(runs: Mapping[str, Sequence[Mapping]], reps: int = REPS) -> dict[str, dict]:
    """Algorithm -> score label (:data:`SCORES`) -> :func:`aggregate_runs`'s entry, from each run's
    ``summary.json`` content on one suite."""
    out: dict[str, dict] = {algo: {} for algo in runs}
    for key, label in SCORES:
        stats = aggregate_runs(
            {a: [s[key] for s in summaries] for a, summaries in runs.items()}, reps
        )
        for algo, entry in stats.items():
            out[algo][label] = entry
    return out


def format_estimate(entry: Mapping, which: str, digits: int = 2) -> str:
    """``0.93 [0.88, 0.97]``: the ``iqm`` or ``mean`` of an :func:`aggregate_runs` entry."""
    low, high = entry[f"{which}_ci"]
    return f"{entry[which]:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def performance_profile_figure(scores: Mapping[str, np.ndarray], reps: int = REPS):
    """The performance profile of success rates: ``scores[algo]`` is ``(runs, suites)``; the
    fraction of an algorithm's (run, suite) scores above ``tau`` with its 95% band."""
    library, _ = _rliable()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from rliable import plot_utils

    score_dict = {a: np.atleast_2d(np.asarray(v, dtype=float)) for a, v in scores.items()}
    taus = np.linspace(0.0, 1.0, 41)
    with _seeded_bootstrap():  # (rliable's profile bootstrap draws from the global generator too)
        profiles, cis = library.create_performance_profile(score_dict, taus, reps=reps)
    colors = dict(zip(score_dict, plt.cm.tab10.colors))
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    plot_utils.plot_performance_profiles(
        profiles,
        taus,
        performance_profile_cis=cis,
        colors=colors,
        xlabel=r"success rate $\tau$",
        ylabel=r"fraction of runs $> \tau$",
        ax=ax,
    )
    handles = [Line2D([0], [0], color=colors[a], lw=2) for a in score_dict]
    labels = [f"{a} ({score_dict[a].shape[0]} runs)" for a in score_dict]
    ax.legend(handles, labels, loc="lower left", fontsize="small")
    ax.set_title("Performance profile over training seeds, 95% bands", fontsize="medium")
    fig.tight_layout()
    return fig


def aggregate_grid(evaluations, groups: Mapping[str, Sequence[str]], beside: Sequence[str] = ()):
    """The aggregate of a grid (:class:`~baselines.harness.evaluation.Evaluation` cells): per
    suite, per group of runs (``groups``: name -> the agents that are its training seeds) the
    :func:`aggregate_summaries` entry with the runs' agent names, and for each agent in ``beside``
    (non-learned ones, one run each) its own summary with per-episode intervals. The JSON that
    :func:`seeds_table` renders."""
    suites = list(dict.fromkeys(e.suite.name for e in evaluations))
    cell = {(e.suite.name, e.agent): e.summary() for e in evaluations}
    out: dict = {"suites": {}}
    for suite in suites:
        runs = {g: [cell[(suite, a)] for a in agents] for g, agents in groups.items()}
        stats = aggregate_summaries(runs)
        rows = {g: {"agents": list(groups[g]), **stats[g]} for g in groups}
        out["suites"][suite] = {
            "learned": rows,
            "beside": {a: _per_episode(cell[(suite, a)]) for a in beside if (suite, a) in cell},
        }
    return out


def _per_episode(summary: Mapping) -> dict:
    """A non-learned agent's success and return with its per-episode 95% intervals."""
    ci = summary["ci"]
    return {
        "episodes": summary["episodes"],
        "success": {"mean": summary["success_rate"], "mean_ci": ci["success_rate"]},
        "return": {"mean": summary["mean_return"], "mean_ci": ci["mean_return"]},
    }


def profile_scores(evaluations, groups: Mapping[str, Sequence[str]], beside: Sequence[str] = ()):
    """Name -> ``(runs, suites)`` success rates of each group and each agent ``beside`` (one run),
    for :func:`performance_profile_figure`."""
    suites = list(dict.fromkeys(e.suite.name for e in evaluations))
    rate = {(e.suite.name, e.agent): e.summary()["success_rate"] for e in evaluations}
    members = {**groups, **{a: [a] for a in beside}}
    return {
        name: np.array([[rate[(s, a)] for s in suites] for a in agents])
        for name, agents in members.items()
    }


def seeds_table(data: Mapping) -> str:
    """:func:`aggregate_grid`'s JSON as a Markdown table: learned agents as IQM and mean over their
    training seeds (stratified bootstrap 95% intervals), the agents beside them as means over
    episodes (per-episode 95% intervals: Wilson for the success rate, bootstrap for the return)."""
    lines = [
        "| suite | agent | runs | success IQM | success mean | return IQM | return mean |",
        "|---|---|---|---|---|---|---|",
    ]
    for suite, entry in data["suites"].items():
        for name, row in entry["learned"].items():
            runs = row["success"]["runs"]
            seeds = f"{runs} training seed{'s' if runs != 1 else ''}"
            lines.append(
                f"| {suite} | {name} | {seeds} | {format_estimate(row['success'], 'iqm')} | "
                f"{format_estimate(row['success'], 'mean')} | "
                f"{format_estimate(row['return'], 'iqm', 1)} | "
                f"{format_estimate(row['return'], 'mean', 1)} |"
            )
        for name, row in entry["beside"].items():
            lines.append(
                f"| {suite} | {name} | 1 ({row['episodes']} episodes) | - | "
                f"{format_estimate(row['success'], 'mean')} | - | "
                f"{format_estimate(row['return'], 'mean', 1)} |"
            )
    return "\n".join(lines) + "\n"
