"""Typed, validated configuration of the environment: the one place defaults live.

Every parameter is a dataclass field whose metadata gives its unit, its allowed range (or choices) and a
one-line doc. :func:`make_config` is the single entry point for ``gym.make`` keyword overrides, YAML
presets (:func:`load_config`) and the CLI, so a bad value gets the same one-line :class:`ConfigError`
everywhere, naming the key and the allowed range. Defaults reproduce the paper's Sec. IV settings where
the paper gives them (``R_s = 5``, ``d = 1``, ``L_min = 0.5``, ``L_max = 2``, 1% uniform noise, target loss
for 10% of every 2 s) and the project's choices elsewhere (20 Hz camera and control).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

import numpy as np


class ConfigError(ValueError):
    """A configuration value is unknown, of the wrong type, out of range or inconsistent."""


def _param(default, unit: str, doc: str, low=None, high=None, choices=None, low_open=False):
    """A dataclass field carrying its unit, range and doc for validation and documentation."""
    meta = {"unit": unit, "doc": doc, "low": low, "high": high, "choices": choices}
    meta["low_open"] = low_open
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class RobotConfig:
    """The unicycle (Eq. 3) and its input limits; actions in [-1, 1] map affinely onto them."""

    v_min: float = _param(0.0, "m/s", "lowest commanded speed (action -1)", 0.0, 10.0)
    v_max: float = _param(
        2.0, "m/s", "highest commanded speed (action +1)", 0.0, 10.0, low_open=True
    )
    r_max: float = _param(
        1.5, "rad/s", "yaw-rate limit; yaw rate in [-r_max, r_max]", 0.0, 10.0, low_open=True
    )
    radius: float = _param(0.25, "m", "robot disc radius used for collisions", 0.0, 5.0)
    nominal_speed: float = _param(
        1.0,
        "m/s",
        "desired speed along the path (paper: 1 m/s); sets the time limit",
        0.0,
        10.0,
        low_open=True,
    )


@dataclass(frozen=True)
class NoiseConfig:
    """Measurement noise on alpha and beta (Sec. IV: 1% uniform, read as multiplicative)."""

    model: str = _param("uniform", "-", "noise model", choices=("none", "uniform", "gaussian"))
    level: float = _param(
        0.01, "1 (relative)", "half-width (uniform) or std (gaussian) of m (1 + e)", 0.0, 1.0
    )


@dataclass(frozen=True)
class DropoutConfig:
    """Out-of-frame events, Eq. (33): the image processing loses a tracked target (s = 0)."""

    kind: str = _param(
        "periodic", "-", "drop-out model", choices=("none", "periodic", "bernoulli", "markov")
    )
    period: float = _param(
        2.0, "s", "periodic: period of the loss pattern", 0.0, 1e3, low_open=True
    )
    fraction: float = _param(0.1, "1", "periodic: lost fraction of every period", 0.0, 1.0)
    probability: float = _param(0.1, "1", "bernoulli: loss probability per frame", 0.0, 1.0)
    loss_fraction: float = _param(0.3, "1", "markov: long-run lost fraction", 0.0, 1.0)
    mean_burst: float = _param(
        0.5, "s", "markov: mean duration of a loss burst", 0.0, 1e3, low_open=True
    )


@dataclass(frozen=True)
class CameraConfig:
    """Monocular pinhole camera: bearing and subtended angle per Eq. (14), never range or size."""

    geometry: str = _param(
        "paper",
        "-",
        "alpha = 2 atan(L/z) ('paper') or 2 asin(L/z) ('circle')",
        choices=("paper", "circle"),
    )
    sensor_range: float = _param(
        5.0, "m", "R_s: obstacles farther than this are not seen", 0.0, 1e3, low_open=True
    )
    fov_deg: float = _param(
        360.0,
        "deg",
        "horizontal field of view (360: omnidirectional, as the paper's simulation)",
        0.0,
        360.0,
        low_open=True,
    )
    occlusion: bool = _param(True, "-", "nearer obstacles hide farther ones behind them")
    n_slots: int = _param(8, "-", "number of track slots in the observation", 1, 64)
    track_timeout: float = _param(
        1.0, "s", "a slot is released after its obstacle is unseen this long", 0.0, 1e3
    )
    max_time_since_seen: float = _param(
        10.0, "s", "cap of the time-since-seen observation", 0.0, 1e4, low_open=True
    )
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    dropout: DropoutConfig = field(default_factory=DropoutConfig)


@dataclass(frozen=True)
class TaskConfig:
    """The avoidance task's specification and the agents' prior knowledge (Sec. II)."""

    safety_distance: float = _param(
        1.0, "m", "d: danger radius R_d = L + d around each obstacle", 0.0, 100.0
    )
    l_min: float = _param(
        0.5,
        "m",
        "L_min: prior lower bound on obstacle radii (agents' knowledge)",
        0.0,
        100.0,
        low_open=True,
    )
    l_max: float = _param(
        2.0,
        "m",
        "L_max: prior upper bound on obstacle radii (agents' knowledge)",
        0.0,
        100.0,
        low_open=True,
    )
    goal_tolerance: float = _param(
        0.5, "m", "goal reached within this distance of the path's end", 0.0, 100.0, low_open=True
    )
    corridor: float = _param(
        10.0,
        "m",
        "episode truncates when the cross-track error exceeds this",
        0.0,
        1e3,
        low_open=True,
    )
    time_limit_factor: float = _param(
        3.0, "1", "time limit = factor x path length / nominal speed", 0.0, 100.0, low_open=True
    )


@dataclass(frozen=True)
class ScenarioConfig:
    """Obstacle layout: the paper's Sec. IV example or the procedural generator's settings."""

    kind: str = _param("procedural", "-", "scenario family", choices=("procedural", "paper"))
    n_obstacles_min: int = _param(1, "-", "procedural: fewest obstacles", 0, 32)
    n_obstacles_max: int = _param(4, "-", "procedural: most obstacles", 0, 32)
    radius_min: float = _param(
        0.5, "m", "procedural: smallest true obstacle radius", 0.0, 100.0, low_open=True
    )
    radius_max: float = _param(
        2.0, "m", "procedural: largest true obstacle radius", 0.0, 100.0, low_open=True
    )
    oversize_probability: float = _param(
        0.0,
        "1",
        "procedural: chance an obstacle's radius is drawn above l_max (up to oversize_factor l_max)",
        0.0,
        1.0,
    )
    oversize_factor: float = _param(
        1.5, "1", "procedural: largest oversize radius as a multiple of l_max", 1.0, 10.0
    )
    segment_length_min: float = _param(
        8.0, "m", "procedural: shortest chord between path waypoints", 0.0, 1e3, low_open=True
    )
    segment_length_max: float = _param(
        14.0, "m", "procedural: longest chord between path waypoints", 0.0, 1e3, low_open=True
    )
    max_turn_deg: float = _param(
        40.0, "deg", "procedural: largest heading change between waypoints", 0.0, 90.0
    )
    lead_in: float = _param(
        8.0, "m", "procedural: obstacle-free path length after the start", 0.0, 1e3
    )
    lead_out: float = _param(
        6.0, "m", "procedural: obstacle-free path length before the goal", 0.0, 1e3
    )
    gap: float = _param(
        2.0,
        "m",
        "procedural: least distance between danger zones of distinct obstacles",
        0.0,
        100.0,
    )


@dataclass(frozen=True)
class ObservationConfig:
    """What the path part of the observation shows."""

    preview_points: int = _param(8, "-", "number of path points previewed ahead", 1, 128)
    preview_spacing: float = _param(
        1.0, "m", "arclength between previewed points", 0.0, 100.0, low_open=True
    )


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms (each reported separately in ``info['rewards']``)."""

    progress: float = _param(
        1.0, "1/m", "reward per metre of progress along the prescribed path", -1e3, 1e3
    )
    cross_track: float = _param(
        0.1, "1/(m s)", "penalty per metre of cross-track error per second", 0.0, 1e3
    )
    danger: float = _param(
        1.0, "1/s", "penalty per second inside a true danger zone L + d", 0.0, 1e3
    )
    collision: float = _param(50.0, "1", "penalty on collision", 0.0, 1e6)
    success: float = _param(50.0, "1", "bonus on reaching the goal", 0.0, 1e6)


@dataclass(frozen=True)
class EnvConfig:
    """Full configuration of :class:`vision_avoid_env.env.VisionAvoidEnv`."""

    dt: float = _param(
        0.05,
        "s",
        "time step: one camera frame and one control update (20 Hz); at least 0.1 ms (10 kHz)",
        1e-4,
        1.0,
    )
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain-dict form (what YAML presets and ``gym.make`` overrides look like)."""
        return dataclasses.asdict(self)

    def replace(self, **overrides) -> EnvConfig:
        """A copy with nested overrides applied and validated (same rules as :func:`make_config`)."""
        return make_config(_merge(self.to_dict(), overrides))


def _merge(base: dict, overrides: Mapping, prefix: str = "") -> dict:
    """Recursively merge ``overrides`` into a copy of ``base``; unknown keys raise ConfigError."""
    out = dict(base)
    for key, value in overrides.items():
        name = f"{prefix}{key}"
        if key not in base:
            raise ConfigError(f"unknown config key '{name}' (known: {', '.join(sorted(base))})")
        if isinstance(base[key], dict):
            if not isinstance(value, Mapping):
                raise ConfigError(
                    f"config key '{name}' is a section: give a mapping, not {value!r}"
                )
            out[key] = _merge(base[key], value, name + ".")
        else:
            out[key] = value
    return out


#: Python and numpy scalar types a config value may have (``np.float32(0.05)`` is a number).
_BOOLS = (bool, np.bool_)
_INTEGERS = (int, np.integer)
_NUMBERS = (int, float, np.integer, np.floating)


def _check_value(name: str, f: dataclasses.Field, value):
    """Type- and range-check one leaf value; return it converted to the field's type."""
    kind = (
        f.type
        if isinstance(f.type, type)
        else {"float": float, "int": int, "bool": bool, "str": str}[f.type]
    )
    meta = f.metadata
    if kind is bool:
        if not isinstance(value, _BOOLS):
            raise ConfigError(f"config key '{name}' must be true or false, got {value!r}")
        return bool(value)
    if kind is str:
        if not isinstance(value, str) or value not in meta["choices"]:
            raise ConfigError(
                f"config key '{name}' must be one of {list(meta['choices'])}, got {value!r}"
            )
        return str(value)
    if isinstance(value, _BOOLS) or not isinstance(value, _NUMBERS):
        raise ConfigError(f"config key '{name}' must be a number ({meta['unit']}), got {value!r}")
    if kind is int:
        if not isinstance(value, _INTEGERS) and not float(value).is_integer():
            raise ConfigError(f"config key '{name}' must be an integer, got {value!r}")
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"config key '{name}' must be finite, got {value!r}")
    low, high = meta["low"], meta["high"]
    too_low = low is not None and (value <= low if meta["low_open"] else value < low)
    if too_low or (high is not None and value > high):
        bracket = "(" if meta["low_open"] else "["
        raise ConfigError(
            f"config key '{name}' = {value} is out of range {bracket}{low}, {high}] {meta['unit']}"
        )
    return value


def _build(cls, data: Mapping, prefix: str = ""):
    """Build dataclass ``cls`` from a complete nested dict, validating every leaf."""
    kwargs = {}
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        value = data[f.name]
        if dataclasses.is_dataclass(
            f.default_factory if f.default_factory is not dataclasses.MISSING else None
        ):
            kwargs[f.name] = _build(f.default_factory, value, name + ".")
        else:
            kwargs[f.name] = _check_value(name, f, value)
    return cls(**kwargs)


def _check_consistency(cfg: EnvConfig) -> None:
    """Cross-field rules: the relations a single range cannot express."""
    rules = [
        (cfg.robot.v_min < cfg.robot.v_max, "robot.v_min must be below robot.v_max"),
        (
            cfg.robot.v_min <= cfg.robot.nominal_speed <= cfg.robot.v_max,
            "robot.nominal_speed must lie between robot.v_min and robot.v_max",
        ),
        (cfg.task.l_min <= cfg.task.l_max, "task.l_min must not exceed task.l_max"),
        (
            cfg.scenario.radius_min <= cfg.scenario.radius_max,
            "scenario.radius_min must not exceed scenario.radius_max",
        ),
        (
            cfg.scenario.n_obstacles_min <= cfg.scenario.n_obstacles_max,
            "scenario.n_obstacles_min must not exceed scenario.n_obstacles_max",
        ),
        (
            cfg.scenario.segment_length_min <= cfg.scenario.segment_length_max,
            "scenario.segment_length_min must not exceed scenario.segment_length_max",
        ),
        (
            cfg.camera.sensor_range > cfg.task.safety_distance,
            "camera.sensor_range must exceed task.safety_distance (else a danger zone is entered unseen)",
        ),
        (
            cfg.camera.track_timeout < cfg.camera.max_time_since_seen,
            "camera.track_timeout must be below camera.max_time_since_seen (a slot is released "
            "before its time since seen reaches the cap)",
        ),
        (
            cfg.camera.dropout.kind != "periodic" or cfg.camera.dropout.period >= cfg.dt,
            "camera.dropout.period must be at least one time step dt",
        ),
    ]
    drop = cfg.camera.dropout
    if drop.kind == "markov":
        p_recover = cfg.dt / drop.mean_burst
        p_lose = drop.loss_fraction / max(1.0 - drop.loss_fraction, 1e-12) * p_recover
        rules.append(
            (
                p_recover <= 1.0 and p_lose <= 1.0,
                f"camera.dropout: loss_fraction {drop.loss_fraction} with mean_burst {drop.mean_burst} s "
                f"needs a loss probability of {p_lose:.3g} per frame (> 1): lower loss_fraction or raise "
                "mean_burst",
            )
        )
    for ok, message in rules:
        if not ok:
            raise ConfigError(message)


def make_config(
    overrides: Mapping | EnvConfig | str | os.PathLike | None = None, **kwargs
) -> EnvConfig:
    """Validated :class:`EnvConfig` from defaults plus nested overrides (dicts or keyword arguments).

    ``overrides`` may also be a preset name or the path of a YAML file (what :func:`load_config`
    reads), so ``gym.make(id, config="paper")`` and ``config="my.yaml"`` work.

    >>> make_config(camera={"sensor_range": 6.0}).camera.sensor_range
    6.0
    """
    if isinstance(overrides, (str, os.PathLike)):
        overrides = load_config(overrides)
    if isinstance(overrides, EnvConfig):
        overrides = overrides.to_dict()
    elif overrides is not None and not isinstance(overrides, Mapping):
        raise ConfigError(
            "config must be an EnvConfig, a mapping of overrides, a preset name "
            f"({', '.join(preset_names())}) or the path of a YAML file, got {type(overrides).__name__}"
        )
    merged = _merge(EnvConfig().to_dict(), dict(overrides or {}))
    merged = _merge(merged, kwargs)
    cfg = _build(EnvConfig, merged)
    _check_consistency(cfg)
    return cfg


#: Largest YAML file read (a config is a few kB; ``/dev/zero`` or a huge file is refused at once).
YAML_MAX_BYTES = 1 << 20
#: Most nodes a YAML document may expand to with its aliases resolved (an alias bomb is refused).
YAML_MAX_NODES = 100_000


def read_yaml(path: str | FilePath, what: str = "config"):
    """The parsed content of a YAML file; a one-line :class:`ConfigError` if unreadable or malformed.

    Bounded: only a regular file is read (a device, FIFO or folder is refused without reading), at
    most :data:`YAML_MAX_BYTES`, and a document whose aliases expand to more than
    :data:`YAML_MAX_NODES` nodes is refused before it is built (a "billion laughs" file).
    """
    import os
    import stat

    import yaml

    path = FilePath(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens without waiting for a writer
        with os.fdopen(fd, "rb") as fh:
            mode = os.fstat(fh.fileno()).st_mode
            if stat.S_ISDIR(mode):
                raise IsADirectoryError(21, "Is a directory")
            if not stat.S_ISREG(mode):
                raise ConfigError(f"{what} file '{path}' is not a regular file")
            data = fh.read(YAML_MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {what} file '{path}': {exc.strerror or exc}") from None
    if len(data) > YAML_MAX_BYTES:
        raise ConfigError(f"{what} file '{path}' is larger than {YAML_MAX_BYTES} bytes")
    try:
        loader = yaml.SafeLoader(data.decode("utf-8"))
        try:
            node = loader.get_single_node()
            if node is not None and _expanded_size(node, {}) > YAML_MAX_NODES:
                raise ConfigError(
                    f"{what} file '{path}' expands to more than {YAML_MAX_NODES} values "
                    "(aliases repeated too often)"
                )
            return loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except UnicodeDecodeError:
        raise ConfigError(f"{what} file '{path}' is not UTF-8 text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"malformed YAML in '{path}'{where}") from None
    except RecursionError:
        raise ConfigError(f"{what} file '{path}' is nested too deeply") from None


def _expanded_size(node, memo: dict) -> int:
    """Nodes of a composed YAML graph with every alias expanded (shared nodes counted each time
    they are reached; memoised, so a bomb is measured without being expanded)."""
    import yaml

    key = id(node)
    if key not in memo:
        memo[key] = 0  # a recursive alias reaches itself: counted once
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(_expanded_size(n, memo) for n in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
        else:
            size = 1
        memo[key] = size
    return memo[key]


#: The project's YAML folder (env presets, evaluation suites, training hyperparameters): the copy a
#: wheel installs as ``baselines/configs`` beside this package, else the source tree's top-level
#: ``configs/`` (a checkout, an editable install).
_SITE = FilePath(__file__).resolve().parents[1]
CONFIGS_DIR = (
    _SITE / "baselines" / "configs"
    if (_SITE / "baselines" / "configs").is_dir()
    else _SITE / "configs"
)
#: The shipped env presets, ``<name>.yaml``: ``load_config("paper")``.
PRESETS_DIR = CONFIGS_DIR / "env"


def preset_names() -> list[str]:
    """Names of the shipped env presets (:data:`PRESETS_DIR`), for :func:`load_config`."""
    return sorted(p.stem for p in PRESETS_DIR.glob("*.yaml"))


def load_config(name_or_path: str | FilePath, **overrides) -> EnvConfig:
    """Load an env preset through the same validation: a shipped preset by name (``"paper"``,
    ``"standard"``: :func:`preset_names`), found wherever the package is installed, or any YAML
    file by path (``configs/env/paper.yaml``)."""
    path = FilePath(name_or_path)
    if isinstance(name_or_path, str) and path.name == name_or_path and not path.suffix:
        path = PRESETS_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ConfigError(
                f"unknown config preset '{name_or_path}' (shipped: {', '.join(preset_names())}; "
                "or give the path of a YAML file)"
            )
    data = read_yaml(path)
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"config file '{path}' must hold a mapping of keys, not {type(data).__name__}"
        )
    return make_config(_merge(make_config(data).to_dict(), overrides))


def describe(cls=EnvConfig, prefix: str = "") -> list[tuple[str, Any, str, str]]:
    """Rows ``(key, default, unit, doc)`` for every parameter: the configuration reference table."""
    rows = []
    for f in dataclasses.fields(cls):
        if f.default_factory is not dataclasses.MISSING:
            rows += describe(f.default_factory, f"{prefix}{f.name}.")
        else:
            rows.append((f"{prefix}{f.name}", f.default, f.metadata["unit"], f.metadata["doc"]))
    return rows
