"""Rates of ``vision-avoid bench``: medians of repeated runs, and runs that take turns.

These shared machines change speed by up to 1.6x within a minute, so rates to be compared are
measured in turns and their ratio is taken round by round.
"""

from __future__ import annotations

import statistics


def median_rate(run, repeats: int) -> float:
    """Median of ``repeats`` calls of ``run()`` (each returns a rate) after one warm-up call."""
    run()
    return statistics.median(run() for _ in range(repeats))


def interleaved_rates(runs: dict, repeats: int) -> dict:
    """``runs`` (key -> callable returning a rate) called in turn, one warm-up round and then
    ``repeats`` rounds: key -> the list of its timed rates. Rates compared round by round share
    the machine's state (these shared machines change speed by up to 1.6x within a minute)."""
    for run in runs.values():
        run()
    rates = {key: [] for key in runs}
    for _ in range(repeats):
        for key, run in runs.items():
            rates[key].append(run())
    return rates


def paired_ratio(ours: list, peer: list) -> float:
    """Median over rounds of ``ours / peer`` measured in the same round."""
    return statistics.median(a / b for a, b in zip(ours, peer, strict=True))
