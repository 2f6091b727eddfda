"""Agents for vision_avoid_env and their evaluation: the paper's reference pipeline, the EKF,
oracle and naive baselines, the learned (SB3) ones, the suites and the ``vision-avoid`` CLI."""

from pathlib import Path

_HERE = Path(__file__).resolve().parent
#: The project's YAML folder (evaluation suites, training hyperparameters, env presets): the copy
#: a wheel installs inside this package (``pip install .``), else the source tree's top-level
#: ``configs/`` (a checkout, an editable install).
CONFIGS = _HERE / "configs" if (_HERE / "configs").is_dir() else _HERE.parent / "configs"
#: Top-level modules of the ``rl`` extra (``pip install 'vision-avoid-env[rl]'``).
RL_EXTRA = ("torch", "stable_baselines3", "sb3_contrib", "tensorboard", "tqdm", "rich")


def rl_extra_hint(exc: ModuleNotFoundError) -> str | None:
    """The one-line message for a missing module of the ``rl`` extra; None for any other module."""
    missing = (exc.name or "").split(".")[0]
    if missing not in RL_EXTRA:
        return None
    return f"this needs {missing}, of the rl extra: pip install 'vision-avoid-env[rl]'"


def rl_extra_installed() -> bool:
    """Whether the learned agents can load: torch, stable-baselines3 and sb3-contrib importable."""
    from importlib.util import find_spec

    return all(
        find_spec(name) is not None for name in ("torch", "stable_baselines3", "sb3_contrib")
    )
