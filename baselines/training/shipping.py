"""Ship a trained run as ``baselines/models/<name>/``: model, statistics, run record and ``card.json``.

Usage::

    python -m baselines.training.shipping --run runs/ppo --name ppo
    python -m baselines.training.shipping --sweep runs/sweep-ppo --name ppo

copies the run's best validation model (``best/``; ``--source final`` takes ``model.zip``; saved
without optimiser state, see :func:`inference_copy`) with its ``VecNormalize`` statistics and
``run.json`` into ``baselines/models/<name>/``, evaluates it by its
registry name on its card's suite with the evaluation harness (``standard``, or the level a model was
trained on: the numbers of ``vision-avoid evaluate --agent <name> --suite <suite>``; results also in
``<run>/eval-<suite>/``)
and writes ``card.json``: algorithm, env id and config, hyperparameters, timesteps, seed, wall time,
library versions, the commands that reproduce it and the measured success and collision rates with
their 95% intervals.

``--sweep`` ships the further training seeds of a model from a sweep folder
(:mod:`baselines.training.sweep`): every finished ``seed-<k>/`` run except the default folder's own
seed goes to ``baselines/models/<name>/seeds/seed-<k>/``
(:data:`~baselines.agents.learned.loading.SEEDS_DIR`), each evaluated by its path and given its
card; the registry then lists it as ``<name>@seed-<k>``. The runs must have the default folder's
algorithm, env, timesteps, run settings and hyperparameters (all but the seed, the config's path and
the file's ``n_timesteps``, which the run's timesteps override; else a one-line error).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import sys
from pathlib import Path

from ..agents.learned.loading import MODELS_DIR, SEEDS_DIR, SHIPPED_MODELS, algo_class
from ..agents.manifest import MANIFEST
from ..errors import BAD_INPUT, FileError, UsageError
from ..harness.io import commit_folder, uncommit_folder, write_json

#: Files of a shipped model besides ``card.json``.
SHIPPED_FILES = ("model.zip", "vecnormalize.pkl", "run.json")


def copy_model(
    run: Path,
    name: str,
    source: str = "best",
    models_dir: Path = MODELS_DIR,
    training_seed: int | None = None,
) -> Path:
    """Copy the run's ``best`` (or ``final``) model, its statistics and ``run.json`` into model
    ``name``'s folder (or its ``seeds/seed-<training_seed>/``); return the folder."""
    folder = run / "best" if source == "best" else run
    model = folder / ("best_model.zip" if source == "best" else "model.zip")
    if not model.is_file():
        raise FileError(f"'{model}' does not exist (is '{run}' a finished training run?)")
    target = models_dir / name
    if training_seed is not None:
        target = target / SEEDS_DIR / f"seed-{training_seed}"
    target.mkdir(parents=True, exist_ok=True)
    uncommit_folder(target)  # committed again, with the new files, by manifest.json
    for stale in SHIPPED_FILES + ("card.json",):
        (target / stale).unlink(missing_ok=True)
    inference_copy(model, target / "model.zip", json.loads((run / "run.json").read_text())["algo"])
    if (folder / "vecnormalize.pkl").is_file():
        shutil.copyfile(folder / "vecnormalize.pkl", target / "vecnormalize.pkl")
    shutil.copyfile(run / "run.json", target / "run.json")
    commit_folder(target, [name for name in SHIPPED_FILES if (target / name).is_file()])
    return target


def inference_copy(source: Path, target: Path, algo: str) -> None:
    """Save the model at ``source`` to ``target`` without its optimiser state (moments of Adam):
    the weights act the same and the file is about a third of the size; train further from the
    run's checkpoints."""
    import torch

    model = algo_class(algo).load(source, device="cpu")
    names, _ = model._get_torch_save_params()
    for name in names:
        obj = model
        for part in name.split("."):
            obj = getattr(obj, part)
        if isinstance(obj, torch.optim.Optimizer):
            obj.state.clear()
    model.save(target)


def model_card(
    name: str, run: Path, source: str, summary: dict, training_seed: int | None = None
) -> dict:
    """The card of shipped model ``name`` (of ``training_seed``: one of its further seeds) trained
    in ``run``, with the summary of its card's suite (:attr:`ShippedModel.suite`)."""
    import vision_avoid_env
    from vision_avoid_env.config import make_config

    record = json.loads((run / "run.json").read_text())
    hp = record["hyperparams"]
    env_id = vision_avoid_env.current_env_id(record["env_id"])
    env_config = make_config(vision_avoid_env.ENV_IDS[env_id], **hp.get("env_kwargs", {}))
    validation = record.get("validation", {})
    selected = validation.get("best_timesteps") if source == "best" else record["final_timesteps"]
    wall = record["wall_time_s"]
    ci = summary["ci"]
    agent = name if training_seed is None else f"{name}@seed-{training_seed}"
    ship = (
        f"python -m baselines.training.shipping --run {run} --name {name} --source {source}"
        if training_seed is None
        else f"python -m baselines.training.shipping --sweep {run.parent} --name {name} "
        f"--source {source}"
    )
    return {
        "name": agent,
        "description": SHIPPED_MODELS[name].description,
        "algorithm": record["sb3_class"],
        "policy": hp["policy"],
        "env_id": record["env_id"],
        "env_config": env_config.to_dict(),
        "hyperparameter_file": record["config_file"],
        "hyperparams": hp,
        "timesteps": record["final_timesteps"],
        "selected_model": {
            "source": source,
            "timesteps": selected,
            "rule": "best mean return on the validation episodes" if source == "best" else "final",
            "validation": validation,
        },
        "seed": record["seed"],
        "seed_role": "the default seed of its name"
        if training_seed is None
        else f"a further training seed; `--agent {name}` loads the default one",
        "wall_time_s": wall,
        "wall_time": f"{wall / 60:.1f} min of training",
        "hardware": (
            f"{platform.machine()} CPU, {os.cpu_count()} cores shared with other jobs, "
            f"{record['settings'].get('torch_threads', 1)} torch thread(s)"
        ),
        "versions": record["versions"],
        "reproduce": {
            "train": record["command"],
            "ship": ship,
            "evaluate": f"vision-avoid evaluate --agent {agent} --suite {summary['suite']} "
            f"--out results/{agent}",
        },
        "evaluation": {
            "suite": summary["suite"],
            "episodes": summary["episodes"],
            "seed": summary["seed"],
            "measured_by": "baselines.harness.evaluation.evaluate (the harness of vision-avoid evaluate)",
            "success_rate": summary["success_rate"],
            "success_ci95": ci["success_rate"],
            "collision_rate": summary["collision_rate"],
            "collision_ci95": ci["collision_rate"],
            "timeout_rate": summary["timeout_rate"],
            "timeout_ci95": ci["timeout_rate"],
            "mean_return": summary["mean_return"],
            "mean_cost": summary["mean_cost"],
            "policy_ms_per_step": summary["policy_ms_per_step"],
        },
        "files": list(SHIPPED_FILES),
        "note": "model.zip holds the weights without optimiser state (for acting); to train further "
        "start from the run's checkpoints",
        "security": "model.zip and vecnormalize.pkl are pickles: loading them executes code; "
        "load only files from a source you trust",
    }


def ship(run: Path, name: str, source: str = "best", workers: int = 1, episodes=None) -> dict:
    """Copy, evaluate on the model's card suite (``standard`` unless :data:`SHIPPED_MODELS` says
    otherwise) by registry name, write ``card.json``; return the card."""
    from ..harness.evaluation import evaluate, write_evaluation
    from ..harness.io import prepare_out_dir
    from ..harness.suites import get_suite

    if name not in SHIPPED_MODELS:
        raise UsageError(f"unknown shipped model '{name}' (known: {', '.join(SHIPPED_MODELS)})")
    target = copy_model(run, name, source)
    suite = SHIPPED_MODELS[name].suite
    evaluation = evaluate(name, get_suite(suite), episodes=episodes, workers=workers, progress=True)
    summary = write_evaluation(prepare_out_dir(run / f"eval-{suite}"), evaluation)
    card = model_card(name, run, source, summary)
    _write_card(target, card)
    return card


def _write_card(target: Path, card: dict) -> None:
    write_json(target / "card.json", card)
    for name in SHIPPED_FILES + ("card.json",):
        if (target / name).is_file():
            (target / name).chmod(0o644)


def ship_sweep(
    sweep: Path,
    name: str,
    source: str = "best",
    workers: int = 1,
    episodes=None,
    models_dir: Path = MODELS_DIR,
) -> dict[int, dict]:
    """Ship every finished run of ``sweep`` but the default folder's seed as a further training
    seed of ``name`` (module docstring); return seed -> card."""
    from ..agents.manifest import check_committed
    from ..harness.evaluation import evaluate, write_evaluation
    from ..harness.io import prepare_out_dir
    from ..harness.suites import get_suite

    if name not in SHIPPED_MODELS:
        raise UsageError(f"unknown shipped model '{name}' (known: {', '.join(SHIPPED_MODELS)})")
    default = _read_record(models_dir / name / "run.json")
    cards = {}
    runs = [run for run in Path(sweep).glob("seed-*") if re.fullmatch(r"seed-\d+", run.name)]
    for run in sorted(runs):  # (seed-<k> folders only: not a log file beside them)
        if not (run / MANIFEST).is_file():
            print(f"shipping: {run} has not finished: left out", file=sys.stderr)
            continue
        check_committed(run)
        record = _read_record(run / "run.json")
        if record["seed"] == default["seed"]:
            continue  # the default folder's own seed
        differ = [k for k, v in _run_identity(record).items() if _run_identity(default)[k] != v]
        if differ:
            raise UsageError(
                f"'{run}' is not a further seed of '{name}': its {', '.join(differ)} differ"
            )
        target = copy_model(run, name, source, models_dir, training_seed=record["seed"])
        suite = SHIPPED_MODELS[name].suite
        evaluation = evaluate(
            str(target), get_suite(suite), episodes=episodes, workers=workers, progress=True
        )
        summary = write_evaluation(prepare_out_dir(run / f"eval-{suite}"), evaluation)
        summary["policy"] = f"{name}@seed-{record['seed']}"
        card = model_card(name, run, source, summary, training_seed=record["seed"])
        _write_card(target, card)
        cards[record["seed"]] = card
    return cards


def _run_identity(record: dict) -> dict:
    """What seeds of one model share: algorithm, env, total timesteps, the run settings but the
    seed (and the config's path), the hyperparameters but the file's ``n_timesteps`` (which the
    run's ``timesteps`` overrides)."""
    settings = {k: v for k, v in record.get("settings", {}).items() if k not in ("seed", "config")}
    hp = {k: v for k, v in record.get("hyperparams", {}).items() if k != "n_timesteps"}
    return {
        "algo": record.get("algo"),
        "env_id": record.get("env_id"),
        "timesteps": record.get("timesteps"),
        "settings": settings,
        "hyperparams": hp,
    }


def _read_record(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise FileError(f"cannot read '{path}': {exc}") from None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m baselines.training.shipping", description=__doc__
    )
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--run", help="training output folder (ships the default folder)")
    where.add_argument(
        "--sweep", help="sweep folder (ships its finished seeds but the default one)"
    )
    parser.add_argument(
        "--name", required=True, choices=list(SHIPPED_MODELS), help="shipped model name"
    )
    parser.add_argument("--source", choices=("best", "final"), default="best", help="which model")
    parser.add_argument("--workers", type=int, default=1, help="evaluation processes")
    parser.add_argument(
        "--episodes", type=int, default=None, help="episodes (default: the suite's)"
    )
    args = parser.parse_args(argv)
    try:
        if args.sweep is not None:
            cards = ship_sweep(
                Path(args.sweep), args.name, args.source, args.workers, args.episodes
            )
        else:
            cards = {
                None: ship(Path(args.run), args.name, args.source, args.workers, args.episodes)
            }
    except BAD_INPUT as exc:  # anything else is a bug: its traceback
        print(f"shipping: error: {exc}", file=sys.stderr)
        return 2
    for card in cards.values():
        ev = card["evaluation"]
        print(
            f"{card['name']}: success {ev['success_rate']:.3f} {ev['success_ci95']}, "
            f"collision {ev['collision_rate']:.3f} {ev['collision_ci95']} on {ev['episodes']} "
            f"{ev['suite']} episodes"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
