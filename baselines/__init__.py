"""Agents for vision_avoid_env and their evaluation: the paper's reference pipeline, the EKF,
oracle and naive baselines, the learned (SB3) ones, the suites and the ``vision-avoid`` CLI."""

from pathlib import Path

_HERE = Path(__file__).resolve().parent
#: The project's YAML folder (evaluation suites, training hyperparameters, env presets): the copy
#: a wheel installs inside this package (``pip install .``), else the source tree's top-level
#: ``configs/`` (a checkout, an editable install).
CONFIGS = _HERE / "configs" if (_HERE / "configs").is_dir() else _HERE.parent / "configs"
