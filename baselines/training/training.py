"""Training of the learned baselines (Stable-Baselines3): one function, :func:`train`, behind every CLI.

Hyperparameters live in ``configs/train/<name>.yaml`` in rl-zoo3's format: one entry per env id with
``n_timesteps``, ``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` (a string such as
``"dict(net_arch=[64, 64])"``, parsed here as a safe literal, see :func:`parse_literal`),
``env_wrapper``, ``env_kwargs``, ``noise_type``/``noise_std`` and ``lin_<value>`` schedules; every other
key goes to the algorithm's constructor. So the same file runs under
``python -m rl_zoo3.train --algo ppo --env VisionAvoid-v1 --gym-packages vision_avoid_env -conf
configs/train/ppo.yaml``.

One run writes into its output folder ``OUT``:

* ``run.json``: the settings, the resolved hyperparameters, library versions, the command that
  reproduces it, one entry per training session (timesteps covered, wall time) and ``status``
  (``running``, ``interrupted`` or ``complete``);
* ``model.zip`` and ``vecnormalize.pkl`` (the ``VecNormalize`` statistics, when ``normalize``):
  the final model, committed with ``run.json`` as a whole by ``manifest.json``, written last
  (:func:`baselines.harness.io.commit_folder`; a loader trusts ``model.zip`` only with a matching manifest or
  a ``complete`` run record);
* ``best/best_model.zip`` and ``best/vecnormalize.pkl``: the model with the best mean return on the
  held-out validation episodes (:data:`VALIDATION_SEED`), and ``eval/evaluations.npz`` (SB3's
  ``EvalCallback`` log, with ``successes`` from ``info["is_success"]``);
* ``checkpoints/``: every ``checkpoint_freq`` timesteps (at the next rollout start) the model, its
  replay buffer (SAC, TD3), the normalisation statistics and the training state;
  ``checkpoints/latest.json`` names the newest complete one (written last, atomically) and only the
  newest ``keep_checkpoints`` are kept;
* ``tb/``: TensorBoard logs (``tensorboard --logdir OUT/tb``).

``resume=True`` continues an interrupted run from its newest complete checkpoint with the same
settings (the same command plus ``--resume``): the same total timesteps, the same TensorBoard run and
the same evaluation log, and bit for bit the final model, normalisation statistics and validation
curve of the run had it not stopped (the checkpoint holds the envs mid-episode, the random
generators and the callbacks' state: :mod:`baselines.training.checkpoints`, which also says what
gSDE and Ornstein-Uhlenbeck noise leave out). If the checkpoint ``latest.json`` names is gone, it
continues from the newest one that is left (and says so); if none is left it fails in one line;
with no checkpoint yet it starts from 0. The sessions already in ``run.json`` are always kept. One
run at a time writes into a folder (:class:`baselines.harness.io.RunLock`).

Seeds. Training env ``i`` is seeded ``seed + i`` at its first reset (its later episodes follow its
``np_random``), so with ``seed + n_envs <= TRAINING_SEED_LIMIT`` training stays in the seed block
reserved for it (:mod:`baselines.harness.suites`). The validation episodes start from
:data:`VALIDATION_SEED`, a block below the evaluation suites and above training, reseeded before
every evaluation so each one runs the same episodes.

Model files (``.zip``, ``.pkl``) are pickles, as in SB3: loading one can execute code; load only
files you trust.
"""

from __future__ import annotations

import datetime
import io
import json
import pickle
import platform
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from .. import CONFIGS
from ..agents.learned.loading import ALGOS, algo_class
from ..errors import ConfigError, UsageError
from ..harness.io import (
    MANIFEST,
    RunLock,
    atomic_write_bytes,
    commit_folder,
    prepare_out_dir,
    uncommit_folder,
    write_json,
)
from ..harness.suites import TRAINING_SEED_LIMIT
from .checkpoints import (
    checkpoint_files,
    load_checkpoint_file,
    read_json_object,
    read_training_state,
    restore_training_state,
    resume_point,
)
from .envs import VEC_ENVS, check_env, close_vec_env, make_vec_env
from .hyperparams import (  # noqa: F401  (re-exported: the training API reads hyperparameters)
    Hyperparams,
    LinearSchedule,
    _action_noise,
    _check_int,
    parse_literal,
    read_hyperparams,
    resolve_hyperparams,
    shown,
)

#: The hyperparameter files shipped with the project.
CONFIG_DIR = CONFIGS / "train"
#: Longest default interval between validation evaluations (timesteps).
MAX_EVAL_FREQ = 50_000
#: Fewest validation evaluations of a run whose ``eval_freq`` is not given.
MIN_EVALUATIONS = 5
#: First env seed of the validation episodes (between the training block and the suites' blocks).
VALIDATION_SEED = 5_000_000
#: ``run.json`` layout version (2: the final model is committed by ``manifest.json``).
RUN_FORMAT = 2


@dataclass(frozen=True)
class TrainSettings:
    """What defines a training run (besides the hyperparameter file's content).

    Attributes
    ----------
    algo : one of :data:`ALGOS`.
    config : hyperparameter file (rl-zoo3 format); None: ``configs/train/<algo>.yaml``.
    env_id : the entry of the file to use, and the env trained on.
    timesteps : total env steps; None: the file's ``n_timesteps``.
    seed : seed of the model and of the training envs (``seed + i`` for env ``i``).
    n_envs : parallel training envs; None: the file's ``n_envs``.
    vec_env : ``dummy`` (one process), ``subproc`` (one process per env) or ``batched`` (the
        natively batched env of :mod:`baselines.training.sb3_vec`; configs without ``env_wrapper``).
    eval_freq : timesteps between evaluations on the validation episodes (0: none); None: derived
        from the run's length (:meth:`evaluation_interval`).
    eval_episodes : episodes per evaluation.
    checkpoint_freq : timesteps between checkpoints (0: none; then ``resume`` restarts).
    keep_checkpoints : how many of the newest checkpoints to keep.
    torch_threads : ``torch.set_num_threads`` for the run.
    """

    algo: str
    config: str | None = None
    env_id: str = "VisionAvoid-v1"
    timesteps: int | None = None
    seed: int = 0
    n_envs: int | None = None
    vec_env: str = "dummy"
    eval_freq: int | None = None
    eval_episodes: int = 20
    checkpoint_freq: int = 50_000
    keep_checkpoints: int = 2
    torch_threads: int = 1

    def __post_init__(self):
        if self.algo not in ALGOS:
            raise UsageError(f"unknown algorithm '{self.algo}' (known: {', '.join(ALGOS)})")
        if self.vec_env not in VEC_ENVS:
            raise UsageError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        for name in ("checkpoint_freq", "seed"):
            _check_int(name, getattr(self, name), low=0)
        if self.eval_freq is not None:
            _check_int("eval_freq", self.eval_freq, low=0)
        for name in ("eval_episodes", "keep_checkpoints", "torch_threads"):
            _check_int(name, getattr(self, name), low=1)
        for name in ("timesteps", "n_envs"):
            if getattr(self, name) is not None:
                _check_int(name, getattr(self, name), low=1)

    def evaluation_interval(self, timesteps: int) -> int:
        """Timesteps between validation evaluations of a run of ``timesteps``: ``eval_freq`` when
        given, else :data:`MAX_EVAL_FREQ` or less, so that the run evaluates at least
        :data:`MIN_EVALUATIONS` times (and ``best/`` is never empty after a short run)."""
        if self.eval_freq is not None:
            return self.eval_freq
        return max(1, min(MAX_EVAL_FREQ, timesteps // MIN_EVALUATIONS))

    @property
    def config_path(self) -> Path:
        """The hyperparameter file actually read."""
        return Path(self.config) if self.config is not None else CONFIG_DIR / f"{self.algo}.yaml"


# ---------------------------------------------------------------------------------- the run
def library_versions() -> dict[str, str]:
    """Versions of the libraries a model depends on."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in (
        "vision-avoid-env",
        "stable-baselines3",
        "sb3-contrib",
        "torch",
        "gymnasium",
        "numpy",
    ):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def train_command(settings: TrainSettings, out: str | Path) -> str:
    """The ``vision-avoid train`` command line that reproduces a run with ``settings``."""
    default = TrainSettings(settings.algo)
    flags = {
        "--config": "config",
        "--env": "env_id",
        "--timesteps": "timesteps",
        "--seed": "seed",
        "--n-envs": "n_envs",
        "--vec-env": "vec_env",
        "--eval-freq": "eval_freq",
        "--eval-episodes": "eval_episodes",
        "--checkpoint-freq": "checkpoint_freq",
        "--keep-checkpoints": "keep_checkpoints",
        "--torch-threads": "torch_threads",
    }
    words = ["vision-avoid", "train", "--algo", settings.algo]
    for flag, name in flags.items():
        value = getattr(settings, name)
        if value is None:  # the file's value (its n_timesteps, n_envs)
            continue
        if value != getattr(default, name) or name in ("timesteps", "seed"):
            words += [flag, str(value)]
    words += ["--out", str(out)]
    return shlex.join(words)


def _display_path(path: Path) -> str:
    """``path`` relative to the project root when inside it (as in ``configs/train/ppo.yaml``)."""
    try:
        return str(path.resolve().relative_to(CONFIG_DIR.parents[1]))
    except ValueError:
        return str(path)


def train(
    settings: TrainSettings,
    out: str | Path,
    resume: bool = False,
    progress_bar: bool = False,
    verbose: int = 0,
    callback=None,
) -> dict:
    """Train (or resume) a model as ``settings`` say, writing into ``out``; return the run record.

    Parameters
    ----------
    settings : the run's settings.
    out : output folder (created; one run per folder).
    resume : continue the run in ``out`` from its newest complete checkpoint, with the same settings
        and hyperparameters (:class:`~baselines.errors.UsageError` naming what differs otherwise);
        with no checkpoint yet it starts over.
    progress_bar : show SB3's progress bar (tqdm/rich).
    verbose : SB3 verbosity.
    callback : an extra SB3 callback (e.g. to stop early).

    Returns
    -------
    The content of ``out/run.json``.
    """
    out = Path(out)
    cls = algo_class(settings.algo)
    raw = read_hyperparams(settings.config_path, settings.env_id)
    hp = resolve_hyperparams(raw, source=f"{settings.config_path}[{settings.env_id}]")
    n_envs = settings.n_envs or hp.n_envs
    if settings.seed + n_envs > TRAINING_SEED_LIMIT:
        raise UsageError(
            f"seed + n_envs = {settings.seed + n_envs} exceeds the training seed block "
            f"(< {TRAINING_SEED_LIMIT})"
        )
    record_file = out / "run.json"
    if resume and not record_file.is_file():
        raise UsageError(f"nothing to resume: '{record_file}' does not exist")
    if not resume and record_file.exists():
        raise UsageError(
            f"'{out}' already holds a run; pass --resume to continue it or pick another --out"
        )
    check_env(settings.env_id, hp, settings.seed)
    with RunLock(prepare_out_dir(out)):
        return _train_locked(settings, out, resume, cls, raw, hp, progress_bar, verbose, callback)


def _train_locked(settings, out: Path, resume, cls, raw, hp, progress_bar, verbose, callback):
    """:func:`train` once the arguments are checked and the run folder is locked."""
    import torch

    timesteps = settings.timesteps or hp.n_timesteps
    n_envs = settings.n_envs or hp.n_envs
    record_file = out / "run.json"
    record = read_json_object(record_file)
    if not resume and record:
        raise UsageError(
            f"'{out}' already holds a run; pass --resume to continue it or pick another --out"
        )
    ckpt_dir = out / "checkpoints"
    start = None
    if resume:
        if record.get("status") == "complete":
            if not (out / MANIFEST).exists():  # killed between run.json and the manifest
                _commit_finished(out)
                return record
            raise UsageError(f"the run in '{out}' is complete; there is nothing to resume")
        check_same_run(record, settings, raw)
        start = resume_point(ckpt_dir)
        if start is None:
            print(
                f"no checkpoint in '{ckpt_dir}' yet: training from 0 timesteps (the earlier "
                "sessions stay in run.json)",
                file=sys.stderr,
            )
    if not record:
        record = {
            "format": RUN_FORMAT,
            "algo": settings.algo,
            "sb3_class": f"{ALGOS[settings.algo][0]}.{ALGOS[settings.algo][1]}",
            "env_id": settings.env_id,
            "settings": asdict(settings),
            "config_file": _display_path(settings.config_path),
            "hyperparams": raw,
            "timesteps": timesteps,
            "n_envs": n_envs,
            "seed": settings.seed,
            "validation_seed": VALIDATION_SEED,
            "command": train_command(settings, out),
            "sessions": [],
            "status": "running",
        }
    record["versions"] = library_versions()

    threads = torch.get_num_threads()
    torch.set_num_threads(settings.torch_threads)
    env = eval_env = None
    finished = False
    try:
        from stable_baselines3.common.callbacks import CallbackList
        from stable_baselines3.common.vec_env import VecNormalize

        from .callbacks import Checkpoint, HeldOutEval, SaveVecNormalize, validation_summary

        env = make_vec_env(settings.env_id, hp, n_envs, settings.seed, settings.vec_env)
        # The same vectorisation for evaluation (SB3 syncs the normalisation wrapper by wrapper).
        eval_kind = "batched" if settings.vec_env == "batched" else "dummy"
        eval_env = make_vec_env(settings.env_id, hp, 1, VALIDATION_SEED, eval_kind)
        state = None
        if start is not None:
            files = checkpoint_files(ckpt_dir, start)
            if hp.normalize is not None:
                env = load_checkpoint_file(files["vecnormalize"], VecNormalize.load, env)
            if files["state"].is_file():
                state = load_checkpoint_file(files["state"], read_training_state)
            else:
                print(
                    f"checkpoint {start} predates saved training states: the envs start new "
                    "episodes (the run continues, not bit for bit)",
                    file=sys.stderr,
                )
            model = load_checkpoint_file(
                files["model"],
                cls.load,
                env=env,
                device="cpu",
                tensorboard_log=str(out / "tb"),
                force_reset=state is None,
            )
            if files["replay_buffer"].is_file():
                load_checkpoint_file(files["replay_buffer"], model.load_replay_buffer)
            callback_state = {} if state is None else restore_training_state(model, state)
        else:
            if hp.normalize is not None:
                env = VecNormalize(env, **hp.normalize)
            kwargs = dict(hp.algo_kwargs)
            _action_noise(kwargs)
            try:
                model = cls(
                    hp.policy,
                    env,
                    seed=settings.seed,
                    device="cpu",
                    tensorboard_log=str(out / "tb"),
                    verbose=verbose,
                    **kwargs,
                )
            except (TypeError, ValueError, AssertionError) as exc:  # SB3 asserts on bad values
                raise ConfigError(
                    f"{settings.config_path}: bad hyperparameter for {cls.__name__}: {exc}"
                ) from None
        if hp.normalize is not None:
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
        callbacks = []
        eval_every = settings.evaluation_interval(timesteps)
        if eval_every > 0:
            (out / "best").mkdir(exist_ok=True)
            evaluation = HeldOutEval(
                eval_env,
                every=eval_every,
                eval_seed=VALIDATION_SEED,
                n_eval_episodes=settings.eval_episodes,
                log_path=str(out / "eval"),
                best_model_save_path=str(out / "best"),
                callback_on_new_best=SaveVecNormalize(out / "best" / "vecnormalize.pkl"),
                deterministic=True,
                verbose=verbose,
            )
            if state is not None and "evaluation" in callback_state:
                evaluation.load_state(callback_state["evaluation"])
            elif start is not None and (out / "eval" / "evaluations.npz").is_file():
                evaluation.restore(out / "eval" / "evaluations.npz", up_to=start)
            callbacks.append(evaluation)
        if settings.checkpoint_freq > 0:
            callbacks.append(
                Checkpoint(
                    ckpt_dir,
                    settings.checkpoint_freq,
                    settings.keep_checkpoints,
                    evaluation if eval_every > 0 else None,
                )
            )
        if callback is not None:
            callbacks.append(callback)

        begun = 0 if start is None else start
        session = {
            "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
            "start_timesteps": begun,
            "end_timesteps": begun,
            "wall_s": 0.0,
            "resumed_from_checkpoint": start is not None,
        }
        record["sessions"].append(session)
        write_json(record_file, record)
        tic = time.perf_counter()
        try:
            model.learn(
                total_timesteps=max(timesteps - begun, 0),
                callback=CallbackList(callbacks),
                tb_log_name="run",
                reset_num_timesteps=start is None,
                progress_bar=progress_bar,
            )
        except BaseException:
            record["status"] = "interrupted"
            raise
        finally:
            session["end_timesteps"] = int(model.num_timesteps)
            session["wall_s"] = round(time.perf_counter() - tic, 1)
            record["wall_time_s"] = round(sum(s["wall_s"] for s in record["sessions"]), 1)
            write_json(record_file, record)
        record["status"] = "complete"
        record["final_timesteps"] = int(model.num_timesteps)
        if eval_every > 0 and evaluation.evaluations_results:
            record["validation"] = validation_summary(evaluation)
        commit_final_model(out, model, record)
        finished = True
        return record
    finally:
        torch.set_num_threads(threads)
        for e in (env, eval_env):
            if e is not None:
                close_vec_env(e, interrupted=not finished)


def commit_final_model(out: Path, model, record: dict) -> None:
    """Write ``model.zip``, ``vecnormalize.pkl`` (when normalising) and ``run.json`` (status
    ``complete``), each atomically, then ``manifest.json`` naming them: the final model commits as a
    whole (a reader of a folder without the manifest sees a run that has not finished)."""
    uncommit_folder(out)
    buffer = io.BytesIO()
    model.save(buffer)
    atomic_write_bytes(out / "model.zip", buffer.getvalue())
    names = ["model.zip"]
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:  # what VecNormalize.save writes (its __getstate__ drops the envs)
        atomic_write_bytes(out / "vecnormalize.pkl", pickle.dumps(vec_normalize))
        names.append("vecnormalize.pkl")
    write_json(out / "run.json", record)
    commit_folder(out, [*names, "run.json"])


def _commit_finished(out: Path) -> None:
    """Commit the final files of a run that was stopped after writing them all (``run.json`` says
    ``complete``, written after the model) but before its manifest."""
    names = [name for name in ("model.zip", "vecnormalize.pkl") if (out / name).is_file()]
    commit_folder(out, [*names, "run.json"])
    print(f"the run in '{out}' had finished: committed its final model", file=sys.stderr)


def check_same_run(
    record: dict, settings: TrainSettings, raw: dict, action: str = "--resume must repeat"
) -> None:
    """Refuse to resume (or adopt, ``action``) a run with other settings or hyperparameters than
    it started with: a one-line :class:`~baselines.errors.UsageError` naming what differs."""
    stored = record.get("settings", {})
    now = asdict(settings)
    diff = [k for k in now if k != "config" and stored.get(k) != now[k]]
    if record.get("hyperparams") != json.loads(json.dumps(raw)):
        diff.append(f"hyperparameters in {settings.config_path}")
    if diff:
        raise UsageError(
            f"{action} the run's settings; these differ from run.json: {', '.join(diff)}"
        )
