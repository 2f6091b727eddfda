"""Calibration and validation of the difficulty levels ``level-0`` ... ``level-3``.

A level is a suite of ``configs/suites.yaml`` (and the env id ``VisionAvoid-Level<k>-v1``) whose mix of
factors (obstacle count and gaps, path curvature, noise, bursty drop-out, obstacles above ``L_max``,
field of view) is chosen by hand, and whose one **hardness factor** (:data:`HARDNESS`, the field of
view: it hides obstacles beside the robot from the camera but not from the privileged oracle, so a
level gets hard to perceive without getting hard to solve) is set by measurement:

- :func:`calibrate_level` bisects the factor inside its bracket until the reference agent's success
  on the level's calibration seeds (shift :data:`CALIBRATION_SEED`, the suite's first episodes) is
  within :data:`STOP_TOLERANCE` of the level's :data:`TARGETS` entry, or the iterations run out; the
  measured value closest to the target is chosen, and the oracle is measured there.
- :func:`validate_levels` measures the levels as the suites file defines them on seeds never used in
  calibration (shift :data:`VALIDATION_SEED`) and checks the acceptance: the reference within
  :data:`VALIDATION_TOLERANCE` of its target, the oracle at least :data:`ORACLE_FLOOR` on the levels of
  :data:`ORACLE_LEVELS`.

Success decreases as the field of view narrows (monotone up to sampling noise; the same seeds are
used at every step, so neighbouring steps differ by the factor, not by the scenarios).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..harness.evaluation import evaluate
from ..harness.suites import Suite

#: Target success of the reference agent per level.
TARGETS = {"level-0": 1.0, "level-1": 0.9, "level-2": 0.7, "level-3": 0.5}
#: Largest allowed distance of the calibrated reference success from its target (200 episodes).
CALIBRATION_TOLERANCE = 0.05
#: The bisection stops when the reference is this close to its target (leaving room for sampling
#: noise on fresh seeds: one standard error of a 0.7 rate over 200 episodes is 0.032).
STOP_TOLERANCE = 0.02
#: Acceptance on fresh seeds: the reference within this of its target.
VALIDATION_TOLERANCE = 0.07
#: Acceptance: the oracle's success at least this on :data:`ORACLE_LEVELS`.
ORACLE_FLOOR = 0.95
ORACLE_LEVELS = ("level-0", "level-1", "level-2")
#: Seed shift (``--seed``) of the calibration episodes, and of the validation episodes (far apart:
#: calibration uses shifts below its episode count).
CALIBRATION_SEED = 0
VALIDATION_SEED = 500_000
#: The agent calibrated against and the privileged upper bound.
REFERENCE, ORACLE = "reference", "oracle"


@dataclass(frozen=True)
class HardnessFactor:
    """A level's one calibrated setting: a dotted config key and the bracket it is searched in.

    ``easy`` is the end at which the reference succeeds more often, ``hard`` the other; values are
    rounded to ``resolution`` (a field of view in whole degrees).
    """

    key: str
    easy: float
    hard: float
    resolution: float = 1.0

    def value_in(self, env: Mapping[str, Any]) -> float:
        """The factor's value in nested env overrides ``env``."""
        node: Any = env
        for part in self.key.split("."):
            node = node[part]
        return float(node)

    def set_in(self, env: Mapping[str, Any], value: float) -> dict[str, Any]:
        """A copy of nested env overrides ``env`` with the factor set to ``value``."""
        out = copy.deepcopy(dict(env))
        node = out
        *parents, leaf = self.key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = float(value)
        return out

    def midpoint(self, easy: float, hard: float) -> float:
        """The bracket's midpoint, rounded to the resolution."""
        return round(0.5 * (easy + hard) / self.resolution) * self.resolution


#: The hardness factor and its search bracket per calibrated level (``level-0`` is measured only).
#: The brackets come from a 40-episode probe of similar mixes (reference success 0.95 at 120 deg
#: with milder factors than level-2, 0.65 at 90 deg, 0.25 at 70 deg with level-3's).
HARDNESS = {
    "level-1": HardnessFactor("camera.fov_deg", easy=130.0, hard=70.0),
    "level-2": HardnessFactor("camera.fov_deg", easy=140.0, hard=60.0),
    "level-3": HardnessFactor("camera.fov_deg", easy=160.0, hard=60.0),
}


def measure(
    agent: str,
    suite: Suite,
    env: Mapping[str, Any],
    episodes: int,
    seed: int,
    workers: int,
    progress: bool = True,
) -> dict[str, Any]:
    """Success, SPL and safe SPL (with their 95% intervals) of ``agent`` on ``suite`` with the env
    overrides ``env`` (the suite's seeds shifted by ``seed``)."""
    variant = Suite(
        suite.name, suite.description, suite.episodes, suite.seed_start, env, suite.agent
    )
    s = evaluate(agent, variant, episodes, seed, workers, progress=progress).summary()
    keys = ("success_rate", "collision_rate", "mean_spl", "mean_safe_spl")
    return {
        "agent": agent,
        "episodes": s["episodes"],
        "seed": seed,
        **{k: s[k] for k in keys},
        "ci": {k: s["ci"][k] for k in keys},
    }


def calibrate_level(
    suite: Suite,
    episodes: int = 200,
    iterations: int = 3,
    workers: int = 2,
    progress: bool = True,
) -> dict[str, Any]:
    """Bisect the level's hardness factor (see the module docstring); the calibration record.

    ``level-0`` (no factor) is measured as the suites file defines it. The record holds the target,
    every step (value and reference measurement), the chosen value, the reference and (on
    :data:`ORACLE_LEVELS`) oracle measurements at it and whether they meet
    :data:`CALIBRATION_TOLERANCE` and :data:`ORACLE_FLOOR`.
    """
    target = TARGETS[suite.name]
    factor = HARDNESS.get(suite.name)
    steps: list[dict[str, Any]] = []
    if factor is None:
        env, chosen = dict(suite.env), None
        reference = measure(REFERENCE, suite, env, episodes, CALIBRATION_SEED, workers, progress)
    else:
        easy, hard = factor.easy, factor.hard
        for _ in range(iterations):
            value = factor.midpoint(easy, hard)
            env = factor.set_in(suite.env, value)
            ref = measure(REFERENCE, suite, env, episodes, CALIBRATION_SEED, workers, progress)
            steps.append({"value": value, "reference": ref})
            success = ref["success_rate"]
            if abs(success - target) <= STOP_TOLERANCE:
                break
            if success > target:
                easy = value  # too easy: search the harder half
            else:
                hard = value
        best = min(steps, key=lambda step: abs(step["reference"]["success_rate"] - target))
        chosen, reference = best["value"], best["reference"]
        env = factor.set_in(suite.env, chosen)
    oracle = None
    if suite.name in ORACLE_LEVELS:
        oracle = measure(ORACLE, suite, env, episodes, CALIBRATION_SEED, workers, progress)
    return {
        "level": suite.name,
        "target": target,
        "factor": None if factor is None else factor.key,
        "bracket": None if factor is None else [factor.easy, factor.hard],
        "steps": steps,
        "chosen": chosen,
        "reference": reference,
        "oracle": oracle,
        "reference_within_tolerance": abs(reference["success_rate"] - target)
        <= CALIBRATION_TOLERANCE,
        "oracle_at_floor": None if oracle is None else oracle["success_rate"] >= ORACLE_FLOOR,
    }


def validate_level(
    suite: Suite,
    episodes: int = 200,
    seed: int = VALIDATION_SEED,
    workers: int = 2,
    progress: bool = True,
) -> dict[str, Any]:
    """Measure a level as defined on seeds shifted by ``seed``; its acceptance record (the oracle is
    measured on :data:`ORACLE_LEVELS` only, where the acceptance asks for it)."""
    target = TARGETS[suite.name]
    factor = HARDNESS.get(suite.name)
    ref = measure(REFERENCE, suite, suite.env, episodes, seed, workers, progress)
    orc = None
    if suite.name in ORACLE_LEVELS:
        orc = measure(ORACLE, suite, suite.env, episodes, seed, workers, progress)
    return {
        "target": target,
        "factor": None if factor is None else factor.key,
        "value": None if factor is None else factor.value_in(suite.env),
        "reference": ref,
        "oracle": orc,
        "reference_within_tolerance": abs(ref["success_rate"] - target) <= VALIDATION_TOLERANCE,
        "oracle_at_floor": None if orc is None else orc["success_rate"] >= ORACLE_FLOOR,
    }


def validation_summary(records: Mapping[str, Mapping[str, Any]], episodes: int, seed: int) -> dict:
    """The validation file: the records of :func:`validate_level` per level and whether all pass."""
    return {
        "seed": seed,
        "episodes": episodes,
        "tolerance": VALIDATION_TOLERANCE,
        "oracle_floor": ORACLE_FLOOR,
        "levels": dict(records),
        "accepted": all(
            r["reference_within_tolerance"] and r["oracle_at_floor"] is not False
            for r in records.values()
        ),
    }
