"""Compute per frame of the reference agent, paired between two checkouts (issue 18: "compute per
frame does not grow").

Each source tree (a checkout of the base commit, and this one) runs in a worker process whose
``PYTHONPATH`` is that tree. The workers take turns over the same episodes, a chunk of episodes
at a time, the order alternating from chunk to chunk and round to round, so that the shared
machine's speed phases (up to 1.6x within a minute) hit both trees alike. The figure is the CPU
time (``time.process_time``) spent inside ``agent.act``, summed over the episodes' frames and
divided by their number; each round gives one ratio ``new / base``, and the result is the
median of the rounds with their range. The trees' episodes differ in frames where their
decisions differ, so the figure is per frame, not per episode. With ``actions`` the first round
also returns every action, and the result holds the largest absolute difference between the two
trees' actions (0: the same decisions, frame by frame).

The worker is this file run as a script; it imports the tree under test only inside
:func:`act_episode`, through what every checkout since the agent registry has:
``get_suite``, ``VisionAvoidEnv``, ``AgentSettings``, ``resolve_agent``, ``agent_info``.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

#: Thread counts pinned in the workers: ``act`` runs on one core, as in an evaluation pool.
ONE_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}


def act_episode(suite_name: str, seed: int, actions: bool = False) -> dict:
    """One episode of the reference agent on a suite's scenario ``seed``: CPU seconds inside
    ``act``, frames, success, and with ``actions`` the actions as lists."""
    import numpy as np

    from baselines.agents.settings import AgentSettings
    from baselines.harness.episode import agent_info, resolve_agent
    from baselines.harness.suites import get_suite
    from vision_avoid_env.env import VisionAvoidEnv

    suite = get_suite(suite_name)
    env = VisionAvoidEnv(suite.env_config())
    settings = AgentSettings.from_env_config(suite.agent_config())
    agent = resolve_agent("reference", settings, seed=seed)
    observation, info = env.reset(seed=seed)
    agent.reset(observation, agent_info(info, False))
    cpu, taken = 0.0, []
    while True:
        start = time.process_time()
        action = agent.act(observation)
        cpu += time.process_time() - start
        taken.append(action)
        observation, _, terminated, truncated, info = env.step(action)
        agent.observe_info(agent_info(info, False))
        if terminated or truncated:
            break
    env.close()
    out = {"cpu_s": cpu, "frames": len(taken), "success": bool(info["is_success"])}
    if actions:
        out["actions"] = np.asarray(taken, dtype=float).reshape(-1, 2).tolist()
    return out


def _serve() -> None:
    """Worker loop: one JSON request per line on stdin (``episodes``: ``[suite, seed]`` pairs,
    ``actions``), one JSON list of :func:`act_episode` results per line on stdout."""
    for line in sys.stdin:
        request = json.loads(line)
        results = [act_episode(s, seed, request["actions"]) for s, seed in request["episodes"]]
        sys.stdout.write(json.dumps(results) + "\n")
        sys.stdout.flush()


class _Worker:
    """A worker process running the tree at ``root``."""

    def __init__(self, root: Path):
        env = dict(os.environ, PYTHONPATH=str(root), **ONE_THREAD)
        # Run as a file through -c, so that sys.path holds the tree (cwd, PYTHONPATH), not this
        # file's folder.
        serve = "import runpy, sys; runpy.run_path(sys.argv[1], run_name='__main__')"
        self.process = subprocess.Popen(
            [sys.executable, "-c", serve, __file__],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=root,
            env=env,
        )

    def run(self, episodes: list, actions: bool = False) -> list[dict]:
        self.process.stdin.write(json.dumps({"episodes": episodes, "actions": actions}) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker of {self.process.args} ended (see its stderr)")
        return json.loads(line)

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def tree_commit(root: Path) -> str:
    """The commit checked out at ``root``, ``+dirty`` when its tracked files differ from it."""
    git = ["git", "-C", str(root)]
    commit = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True)
    if commit.returncode:
        return "unknown"
    dirty = subprocess.run([*git, "status", "--porcelain", "-uno"], capture_output=True, text=True)
    return commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def paired_act_time(
    base: Path,
    new: Path,
    episodes: list[tuple[str, int]],
    rounds: int,
    chunk: int = 5,
    actions: bool = False,
) -> dict:
    """CPU time of ``act`` per frame of the trees ``base`` and ``new`` over ``episodes``
    (``(suite, seed)`` pairs), ``rounds`` rounds in alternating chunks (module docstring)."""
    trees = {"base": Path(base).resolve(), "new": Path(new).resolve()}
    load_start = os.getloadavg()[0]
    workers = {name: _Worker(root) for name, root in trees.items()}
    try:
        for worker in workers.values():  # imports, compiled kernels, first allocations
            worker.run(episodes[:1])
        per_round = {name: [] for name in trees}
        diff = None
        for r in range(rounds):
            cpu, count, taken = dict.fromkeys(trees, 0.0), dict.fromkeys(trees, 0), {}
            keep = actions and r == 0
            for j in range(0, len(episodes), chunk):
                names = list(trees) if (j // chunk + r) % 2 == 0 else list(trees)[::-1]
                for name in names:
                    results = workers[name].run(episodes[j : j + chunk], keep)
                    cpu[name] += sum(e["cpu_s"] for e in results)
                    count[name] += sum(e["frames"] for e in results)
                    if keep:
                        taken.setdefault(name, []).extend(e["actions"] for e in results)
            for name in trees:
                per_round[name].append(1e3 * cpu[name] / count[name])
            if keep:
                diff = _largest_difference(taken["base"], taken["new"])
    finally:
        for worker in workers.values():
            worker.close()
    ratios = [n / b for n, b in zip(per_round["new"], per_round["base"], strict=True)]
    return {
        "commits": {name: tree_commit(root) for name, root in trees.items()},
        "episodes": [list(e) for e in episodes],
        "rounds": rounds,
        "chunk": chunk,
        "frames_per_round": count,
        "ms_per_frame": per_round,
        "ratio": {"median": statistics.median(ratios), "min": min(ratios), "max": max(ratios)},
        "ratios": ratios,
        "max_abs_action_difference": diff,
        "load_average_1min": [load_start, os.getloadavg()[0]],
    }


def _largest_difference(base: list, new: list) -> float:
    """Largest ``|a - b|`` over the actions of the same episodes; inf where an episode's lengths
    differ (the decisions parted)."""
    worst = 0.0
    for a, b in zip(base, new, strict=True):
        if len(a) != len(b):
            return float("inf")
        for (a1, a2), (b1, b2) in zip(a, b):
            worst = max(worst, abs(a1 - b1), abs(a2 - b2))
    return worst


if __name__ == "__main__":
    _serve()
