"""Training sweeps: one training run per seed of one algorithm and hyperparameter file.

A sweep into ``OUT`` keeps seed ``k``'s run in ``OUT/seed-<k>/`` (:func:`seed_folder`), exactly the
folder ``vision-avoid train --seed k --out OUT/seed-<k>`` writes (:func:`baselines.training.training.train`),
so runs trained one by one with the same settings are adopted as they are. Before training,
:func:`plan` sorts the seeds:

* ``finished``: the folder's final model is committed (``manifest.json`` matches); it is skipped, once
  its ``run.json`` shows the sweep's settings and hyperparameters (else a one-line error naming what
  differs: a sweep never mixes runs of other settings);
* ``interrupted``: a ``run.json`` without a committed model (the run, or the sweep driving it, was
  stopped, even by SIGKILL); it is resumed from its newest checkpoint (``train --resume``);
* ``new``: trained from the start.

The runs to train are independent jobs on a :class:`~baselines.harness.backends.Backend` (this
process, a local pool, or one Ray task per run, each reserving one CPU), so a killed sweep re-run with
the same command trains only what is missing. Evaluating the runs and aggregating them over the seeds
is the ``sweep`` command's (:mod:`baselines.commands.sweep`).
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from ..agents.manifest import MANIFEST, check_committed
from ..errors import UsageError
from ..harness.backends import Backend
from .checkpoints import read_json_object
from .training import TrainSettings, check_same_run, read_hyperparams, train

#: States of a seed's run folder (see the module docstring).
STATES = ("finished", "interrupted", "new")
_RANGE = re.compile(r"(\d+)(?:-(\d+))?")


def parse_seeds(text: str) -> list[int]:
    """``"0-2,5"`` -> ``[0, 1, 2, 5]`` (sorted, no repeats); anything else is a usage error."""
    seeds: set[int] = set()
    for part in str(text).split(","):
        match = _RANGE.fullmatch(part.strip())
        if match is None or (match.group(2) and int(match.group(2)) < int(match.group(1))):
            raise UsageError(f"--seeds must look like '0-4' or '0,2,5', got '{text}'")
        low = int(match.group(1))
        seeds.update(range(low, int(match.group(2) or low) + 1))
    return sorted(seeds)


def seed_folder(out: str | Path, seed: int) -> Path:
    """The run folder of ``seed`` in the sweep folder ``out``."""
    return Path(out) / f"seed-{seed}"


@dataclass(frozen=True)
class SweepRun:
    """One seed's training run: its settings, folder and whether it continues an interrupted one."""

    settings: TrainSettings
    folder: Path
    resume: bool


def run_state(settings: TrainSettings, folder: Path) -> str:
    """The state of ``folder`` (:data:`STATES`) for a run with ``settings``; a finished or
    interrupted run of other settings is a one-line :class:`~baselines.errors.UsageError`."""
    record = read_json_object(folder / "run.json")
    if not record:
        return "new"
    raw = read_hyperparams(settings.config_path, settings.env_id)
    check_same_run(record, settings, raw, f"'{folder}' holds another run: the sweep must repeat")
    if (folder / MANIFEST).is_file():
        check_committed(folder)
        return "finished"
    return "interrupted"


def plan(settings: TrainSettings, seeds: list[int], out: str | Path) -> dict[int, SweepRun | None]:
    """Seed -> the run to train (None: finished, skipped), each checked as :func:`run_state` says."""
    runs: dict[int, SweepRun | None] = {}
    for seed in seeds:
        settings_k = replace(settings, seed=seed)
        folder = seed_folder(out, seed)
        state = run_state(settings_k, folder)
        runs[seed] = None if state == "finished" else SweepRun(settings_k, folder, state != "new")
    return runs


def train_run(run: SweepRun) -> int:
    """Train (or resume) one seed's run in whatever process; return its final timesteps."""
    record = train(run.settings, run.folder, resume=run.resume)
    return int(record["final_timesteps"])


def sweep(
    settings: TrainSettings, seeds: list[int], out: str | Path, backend: Backend | None = None
) -> dict[int, Path]:
    """Train every seed's run that is not finished (module docstring) on ``backend`` (default:
    this process); return seed -> run folder, for every seed."""
    backend = Backend() if backend is None else backend
    runs = plan(settings, seeds, out)
    todo = [run for run in runs.values() if run is not None]
    for seed, run in runs.items():
        what = "finished: kept" if run is None else ("resuming" if run.resume else "training")
        print(f"sweep: seed {seed}: {what} ({seed_folder(out, seed)})", file=sys.stderr)

    def finish(i: int, timesteps: int) -> None:
        print(f"sweep: seed {todo[i].settings.seed}: {timesteps} timesteps done", file=sys.stderr)

    Path(out).mkdir(parents=True, exist_ok=True)
    backend.run(train_run, todo, finish)
    return {seed: seed_folder(out, seed) for seed in seeds}
