"""Helpers of the tests that run the CLI as processes and kill them: the command line, the
descendants of a process, whether they live, and waiting for a condition."""

import csv
import sys
import time
from pathlib import Path


def rows(path):
    """``episodes.csv`` without its wall-clock column."""
    with open(path) as fh:
        return [
            {k: v for k, v in r.items() if k != "policy_ms_per_step"} for r in csv.DictReader(fh)
        ]


def cli(*args) -> list[str]:
    return [sys.executable, "-m", "baselines.commands.cli", *args]


def children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pids) -> set[int]:
    out = set()
    for pid in pids:
        try:
            if (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                out.add(pid)
        except OSError:
            pass
    return out


def wait_for(condition, timeout=120.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False
