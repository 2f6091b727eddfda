"""Loading trained models as benchmark agents: :func:`load_learned_agent` (any path) and the shipped ones.

A model is a training output folder of :func:`baselines.training.training.train` (or a ``.zip`` in it:
``model.zip``, ``best/best_model.zip``, ``checkpoints/rl_model_<N>_steps.zip``): the SB3 model, the
``VecNormalize`` statistics next to it when the run normalised observations, and ``run.json``
(algorithm, env id, ``env_wrapper``) in its folder or the folder above. The agent replays the
training wrappers on the raw observations (:func:`baselines.agents.learned.wrappers.make_transforms`),
normalises them with the saved statistics (frozen) and acts deterministically; recurrent models keep
their LSTM state over the episode.

Shipped models live in ``baselines/models/<name>/`` (:data:`SHIPPED_MODELS`) with a ``card.json``:
that folder is the name's default training seed (its card and ``run.json`` say which). Further
training seeds of the same algorithm and hyperparameters ship as ``baselines/models/<name>/seeds/seed-<k>/``
(the same files, each with its own card); :func:`shipped_seeds` lists them all, and the registry has
one entry ``<name>@seed-<k>`` per seed (the default one included) beside ``<name>``, so results can
be aggregated over the seeds (:mod:`baselines.harness.aggregate`).

A run's final ``model.zip`` is loaded only once the run committed it: with a ``manifest.json`` that
matches the files (:func:`baselines.agents.manifest.check_committed`); records of the first format,
which had no manifest, with ``status`` ``complete``.

Security: model files are pickles (SB3's ``.zip`` holds cloudpickled objects; ``vecnormalize.pkl`` is a
plain pickle). Loading one can execute arbitrary code: load only files you trust.
"""

from __future__ import annotations

import functools
import importlib
import json
import pickle
import re
import zipfile
from pathlib import Path
from typing import NamedTuple

import numpy as np

from vision_avoid_env.config import EnvConfig

from ...errors import FileError, UsageError
from ..manifest import MANIFEST, check_committed
from ..protocol import BaseAgent
from ..settings import AgentSettings, as_agent_settings

#: Algorithm name -> (module, class) of the SB3 classes a model is loaded (and trained) as.
#: ``recurrent-ppo`` is rl-zoo3's ``ppo_lstm``.
ALGOS = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "recurrent-ppo": ("sb3_contrib", "RecurrentPPO"),
}


class ShippedModel(NamedTuple):
    """A model shipped with the package: its algorithm, hyperparameter file, description and the
    suite its card is measured on (the suite of the env it was trained on)."""

    algo: str
    config_file: str
    description: str
    suite: str = "standard"


#: Folder of the shipped models (``<name>/model.zip``, ``vecnormalize.pkl``, ``run.json``, ``card.json``).
MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
#: Shipped model name -> (algorithm, hyperparameter file, one-line description).
#: The one list of them: the registry (:data:`baselines.agents.registry.AGENTS`) has an entry of
#: family ``learned`` per model here.
SHIPPED_MODELS = {
    "ppo": ShippedModel("ppo", "configs/train/ppo.yaml", "PPO on 4 stacked frames (learned, SB3)"),
    "sac": ShippedModel("sac", "configs/train/sac.yaml", "SAC on 4 stacked frames (learned, SB3)"),
    "td3": ShippedModel("td3", "configs/train/td3.yaml", "TD3 on 4 stacked frames (learned, SB3)"),
    "recurrent-ppo": ShippedModel(
        "recurrent-ppo",
        "configs/train/recurrent-ppo.yaml",
        "recurrent PPO, LSTM policy (learned, sb3-contrib)",
    ),
    "ppo-hybrid": ShippedModel(
        "ppo",
        "configs/train/ppo-hybrid.yaml",
        "PPO on the paper's fast-estimator estimates + camera (learned hybrid, SB3)",
    ),
    "ppo-hybrid-level2": ShippedModel(
        "ppo",
        "configs/train/ppo-hybrid.yaml",
        "ppo-hybrid trained on difficulty level 2 (VisionAvoid-Level2-v0; learned hybrid, SB3)",
        suite="level-2",
    ),
}
#: Subfolder of a shipped model holding its further training seeds (``seed-<k>/``).
SEEDS_DIR = "seeds"
_CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip")
_SEED_FOLDER = re.compile(r"seed-(\d+)")
#: Loaded on purpose with fixed values: schedules are only needed to train further.
_CUSTOM_OBJECTS = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}


def algo_class(algo: str):
    """The SB3 class of ``algo`` (:data:`ALGOS`), imported now; a one-line error without the ``rl``
    extra; a one-line :class:`~baselines.errors.UsageError` for an algorithm not in :data:`ALGOS`."""
    if algo not in ALGOS:
        raise UsageError(
            f"unknown algorithm {str(algo)[:80]!r}: this project trains {', '.join(ALGOS)}"
        )
    module, cls = ALGOS[algo]
    try:
        return getattr(importlib.import_module(module), cls)
    except ImportError:
        raise UsageError(
            f"algorithm '{algo}' needs {module}: install the 'rl' extra (pip install -e '.[rl]')"
        ) from None


def model_files(path: str | Path) -> tuple[Path, Path, Path]:
    """``(model .zip, run.json, VecNormalize statistics)`` of a run folder or of a model file in one."""
    path = Path(path)
    if path.is_dir():
        model = path / "model.zip"
        if not model.is_file():
            raise FileError(f"'{path}' holds no model.zip (not a training output folder)")
    elif path.is_file():
        model = path
    else:
        raise FileError(f"model path '{path}' does not exist")
    match = _CHECKPOINT.fullmatch(model.name)
    if match:
        stats = model.with_name(f"rl_model_vecnormalize_{match.group(1)}_steps.pkl")
    else:
        stats = model.with_name("vecnormalize.pkl")
    for folder in (model.parent, model.parent.parent):
        if (folder / "run.json").is_file():
            return model, folder / "run.json", stats
    raise FileError(f"no run.json next to '{model}' or in its parent folder")


def load_learned_agent(
    path: str | Path, settings: AgentSettings | EnvConfig, deterministic: bool = True
):
    """The trained model at ``path`` as a :class:`LearnedAgent` told ``settings`` (an env
    configuration is reduced to them, :func:`~baselines.agents.settings.as_agent_settings`).

    A missing, corrupt or incompatible file (another env, another observation layout) raises a
    one-line :class:`~baselines.errors.FileError` naming the problem. Model files are pickles:
    trusted files only.
    Sets ``torch.set_num_threads(1)`` (process-wide): one step of these small networks is 10-20
    times slower with more threads competing for the cores.
    """
    import torch

    torch.set_num_threads(1)
    settings = as_agent_settings(settings)
    files = model_files(path)
    model_file = files[0]
    model, normalizer, run = _load(*(str(f.resolve()) for f in files), _versions(files))
    import vision_avoid_env
    from vision_avoid_env.env import VisionAvoidEnv

    from .wrappers import make_transforms

    if vision_avoid_env.current_env_id(run.get("env_id")) not in vision_avoid_env.ENV_IDS:
        raise FileError(
            f"model '{model_file}' was trained on '{run.get('env_id')}', not a VisionAvoid env"
        )
    raw_space = VisionAvoidEnv(settings.env_config()).observation_space
    try:
        transforms = make_transforms(run["hyperparams"].get("env_wrapper"), settings, raw_space)
    except TypeError as exc:
        raise FileError(f"run.json of '{model_file}': bad env_wrapper arguments: {exc}") from None
    space = transforms[-1].observation_space if transforms else raw_space
    expected = {k: tuple(v.shape) for k, v in model.observation_space.spaces.items()}
    got = {k: tuple(v.shape) for k, v in space.spaces.items()}
    if expected != got:
        raise FileError(
            f"model '{model_file}' expects observations {expected} but this env config gives {got}"
        )
    return LearnedAgent(model, transforms, normalizer, deterministic, name=str(path))


def _versions(files) -> tuple:
    """``(mtime, size)`` of each file (None where absent): the cache key of a model's version."""
    out = []
    for f in files:
        try:
            stat = f.stat()
            out.append((stat.st_mtime_ns, stat.st_size))
        except FileNotFoundError:
            out.append(None)
    return tuple(out)


@functools.lru_cache(maxsize=8)
def _load(model_file: str, run_file: str, stats_file: str, versions: tuple):
    """Model, normaliser and run record, cached per version of the files (the harness builds one
    agent per episode)."""
    try:
        run = json.loads(Path(run_file).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise FileError(f"cannot read '{run_file}': {exc}") from None
    if (
        not isinstance(run, dict)
        or run.get("algo") is None
        or not isinstance(run.get("hyperparams"), dict)
    ):
        raise FileError(f"run.json of '{model_file}' is not a training record")
    _check_final_model(Path(model_file), Path(run_file), run)
    cls = algo_class(run["algo"])
    try:
        model = cls.load(model_file, device="cpu", custom_objects=_CUSTOM_OBJECTS)
    except (
        zipfile.BadZipFile,
        KeyError,
        ValueError,
        EOFError,
        pickle.UnpicklingError,
        RuntimeError,
        TypeError,  # e.g. the model of another algorithm than run.json's
    ) as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        raise FileError(
            f"cannot load model '{model_file}' as {run['algo']} ({type(exc).__name__}: {message})"
        ) from None
    from gymnasium import spaces

    if not isinstance(model.observation_space, spaces.Dict) or model.action_space.shape != (2,):
        raise FileError(
            f"model '{model_file}' does not act on a VisionAvoid env (observation "
            f"{model.observation_space}, action {model.action_space})"
        )
    normalizer = None
    if run["hyperparams"].get("normalize"):
        normalizer = _load_normalizer(Path(stats_file))
    return model, normalizer, run


def _check_final_model(model_file: Path, run_file: Path, run: dict) -> None:
    """Refuse a run's final ``model.zip`` that the run has not committed (see the module docstring)."""
    folder = model_file.parent
    if model_file.name != "model.zip" or run_file.parent != folder:
        return  # a checkpoint or the best model: complete when written
    if (folder / MANIFEST).exists():
        check_committed(folder)
    elif run.get("format", 1) >= 2 or run.get("status", "complete") != "complete":
        raise FileError(
            f"the training in '{folder}' has not finished (status '{run.get('status')}', no "
            f"{MANIFEST}): its model.zip is not final; use best/best_model.zip or a checkpoint"
        )


def _load_normalizer(path: Path):
    """The frozen ``VecNormalize`` of a run (used only for ``normalize_obs``)."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with open(path, "rb") as fh:
            normalizer = pickle.load(fh)
    except FileNotFoundError:
        raise FileError(f"normalisation statistics '{path}' are missing") from None
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError) as exc:
        raise FileError(f"cannot load normalisation statistics '{path}' ({exc})") from None
    if not isinstance(normalizer, VecNormalize):
        raise FileError(
            f"'{path}' holds a {type(normalizer).__name__}, not VecNormalize statistics"
        )
    normalizer.training = False
    return normalizer


def shipped_seeds(name: str, models_dir: str | Path | None = None) -> dict[int, Path]:
    """Training seed -> folder of every shipped seed of model ``name`` (in ``models_dir``, default
    :data:`MODELS_DIR`), in seed order: the default folder (its seed from its ``run.json``) and each
    ``seeds/seed-<k>/`` holding a ``model.zip``."""
    folder = Path(MODELS_DIR if models_dir is None else models_dir) / name
    seeds: dict[int, Path] = {}
    if (folder / "model.zip").is_file():
        try:
            seeds[int(json.loads((folder / "run.json").read_text())["seed"])] = folder
        except (OSError, ValueError, KeyError, TypeError):
            pass  # a damaged default folder: loading it says what is wrong
    if (folder / SEEDS_DIR).is_dir():
        for sub in (folder / SEEDS_DIR).iterdir():
            match = _SEED_FOLDER.fullmatch(sub.name)
            if match and (sub / "model.zip").is_file():
                seeds.setdefault(int(match.group(1)), sub)
    return dict(sorted(seeds.items()))


def shipped_folder(
    name: str, training_seed: int | None = None, models_dir: str | Path | None = None
) -> Path:
    """The folder of shipped model ``name`` (in ``models_dir``, default :data:`MODELS_DIR`): its
    default one, or that of ``training_seed``."""
    if name not in SHIPPED_MODELS:
        raise UsageError(f"unknown shipped model '{name}' (known: {', '.join(SHIPPED_MODELS)})")
    if training_seed is None:
        return Path(MODELS_DIR if models_dir is None else models_dir) / name
    seeds = shipped_seeds(name, models_dir)
    if training_seed not in seeds:
        known = ", ".join(str(k) for k in seeds) or "none"
        raise FileError(
            f"model '{name}' has no shipped training seed {training_seed} (shipped: {known})"
        )
    return seeds[training_seed]


def load_shipped_agent(
    settings: AgentSettings | EnvConfig,
    seed: int = 0,
    name: str = "",
    models_dir: str | Path | None = None,
    deterministic: bool = True,
    training_seed: int | None = None,
):
    """The shipped model ``name`` (:data:`SHIPPED_MODELS`; of ``training_seed``, see
    :func:`shipped_folder`) as an agent told ``settings`` (the registry's factory of the learned
    entries; ``seed`` is unused: the agents act deterministically); one-line error if absent."""
    folder = shipped_folder(name, training_seed, models_dir)
    if not (folder / "model.zip").is_file():
        algo, config_file = SHIPPED_MODELS[name].algo, SHIPPED_MODELS[name].config_file
        raise FileError(
            f"model '{name}' is not shipped yet ({folder / 'model.zip'} is missing); train it with "
            f"`vision-avoid train --algo {algo} --config {config_file} --out runs/{name}` and use "
            f"--agent runs/{name}"
        )
    return load_learned_agent(folder, settings, deterministic)


class LearnedAgent(BaseAgent):
    """A trained SB3 model driven through the policy protocol.

    Per step: the training wrappers' transforms (fed the action taken last), the frozen observation
    normalisation, then ``model.predict`` (deterministic by default; recurrent models carry their
    LSTM state, reset at each episode).
    """

    def __init__(self, model, transforms, normalizer, deterministic: bool = True, name: str = ""):
        self.model = model
        self.transforms = transforms
        self.normalizer = normalizer
        self.deterministic = deterministic
        self.name = name
        self.recurrent = hasattr(model.policy, "lstm_actor")

    def reset(self, observation, info) -> None:
        for transform in self.transforms:
            observation = transform.reset(observation)
        self._observation = observation
        self._last_action = None
        self._state = None

    def act(self, observation) -> np.ndarray:
        if self._last_action is not None:
            for transform in self.transforms:
                observation = transform.step(self._last_action, observation)
            self._observation = observation
        obs = self._observation
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        if self.recurrent:
            action, self._state = self.model.predict(
                obs,
                state=self._state,
                episode_start=np.array([self._last_action is None]),
                deterministic=self.deterministic,
            )
        else:
            action, _ = self.model.predict(obs, deterministic=self.deterministic)
        action = np.asarray(action, dtype=np.float32).reshape(2)
        self._last_action = action
        return action

    def diagnostics(self) -> dict:
        out = {}
        for transform in self.transforms:
            out.update(transform.diagnostics())
        return out
