"""Named evaluation suites: an env configuration plus a fixed block of scenario seeds.

The suites live in ``configs/suites.yaml`` and are validated like every config: unknown keys, wrong
types and invalid env overrides give a one-line :class:`~vision_avoid_env.config.ConfigError` naming
the suite and the key.

Seeds. Training uses seeds below :data:`TRAINING_SEED_LIMIT` (1,000,000). Every suite owns a block of
:data:`SEED_BLOCK` seeds starting at its ``seed_start``, a multiple of the block at or above
:data:`SUITE_SEED_BASE` (10,000,000), distinct per suite; so evaluation scenarios are disjoint from
training scenarios and from each other. Episode ``i`` of a run with shift ``S`` (``--seed S``) resets
the env with seed ``seed_start + S + i``, with ``S + episodes`` at most the block size.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

from vision_avoid_env import LEVEL_PREFIX
from vision_avoid_env.config import ConfigError, EnvConfig, make_config, read_yaml

from .. import CONFIGS
from ..errors import UsageError

#: Scenario seeds below this are reserved for training (the learned agents).
TRAINING_SEED_LIMIT = 1_000_000
#: Lowest seed of any evaluation suite.
SUITE_SEED_BASE = 10_000_000
#: Seeds per suite (the largest ``--seed S`` plus episode count).
SEED_BLOCK = 1_000_000
#: The suites file shipped with the project.
DEFAULT_SUITES_FILE = CONFIGS / "suites.yaml"

_REQUIRED = ("description", "episodes", "seed_start")
_OPTIONAL = ("env", "agent")


@dataclass(frozen=True, eq=False)
class Suite:
    """One evaluation suite.

    Attributes
    ----------
    name : the suite's name (``--suite NAME``).
    description : one line saying what the suite tests.
    episodes : default number of episodes.
    seed_start : first scenario seed of the suite's block.
    env : nested env config overrides (the truth the env simulates).
    agent : extra overrides of the config the agents are built with (what they are told), applied
        on top of ``env``; empty when the agents know the env's settings.
    """

    name: str
    description: str
    episodes: int
    seed_start: int
    env: Mapping[str, Any] = field(default_factory=dict)
    agent: Mapping[str, Any] = field(default_factory=dict)

    def env_config(self) -> EnvConfig:
        """The validated env configuration of the suite."""
        return make_config(self.env)

    def agent_config(self) -> EnvConfig:
        """The validated configuration the agents are built with (``env`` then ``agent`` overrides)."""
        return self.env_config().replace(**self.agent)

    def seeds(self, episodes: int | None = None, shift: int = 0) -> list[int]:
        """Scenario seeds of ``episodes`` episodes (default: the suite's count) shifted by ``shift``."""
        n = self.episodes if episodes is None else episodes
        check_seed_range(n, shift)
        return [self.seed_start + shift + i for i in range(n)]


def check_seed_range(episodes: int, shift: int) -> None:
    """Reject an episode count or seed shift that leaves the suite's seed block
    (one-line :class:`~baselines.errors.UsageError`)."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes <= 0:
        raise UsageError(f"episodes must be a positive integer, got {episodes!r}")
    if isinstance(shift, bool) or not isinstance(shift, int) or shift < 0:
        raise UsageError(f"seed must be a non-negative integer, got {shift!r}")
    if shift + episodes > SEED_BLOCK:
        raise UsageError(
            f"seed {shift} + episodes {episodes} exceeds the suite's block of {SEED_BLOCK} seeds"
        )


def _int(name: str, key: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"suite '{name}': '{key}' must be an integer, got {value!r}")
    return value


def _suite_from(name: str, data) -> Suite:
    """Validate one suite entry of the YAML mapping."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"suite '{name}' must be a mapping of keys, not {data!r}")
    known = _REQUIRED + _OPTIONAL
    for key in data:
        if key not in known:
            raise ConfigError(
                f"suite '{name}': unknown key '{key}' (known: {', '.join(sorted(known))})"
            )
    for key in _REQUIRED:
        if key not in data:
            raise ConfigError(f"suite '{name}': missing key '{key}'")
    if not isinstance(data["description"], str):
        raise ConfigError(f"suite '{name}': 'description' must be a string")
    episodes = _int(name, "episodes", data["episodes"])
    if not 0 < episodes <= SEED_BLOCK:
        raise ConfigError(
            f"suite '{name}': 'episodes' must be in [1, {SEED_BLOCK}], got {episodes}"
        )
    start = _int(name, "seed_start", data["seed_start"])
    if start < SUITE_SEED_BASE or start % SEED_BLOCK:
        raise ConfigError(
            f"suite '{name}': 'seed_start' must be a multiple of {SEED_BLOCK} at or above "
            f"{SUITE_SEED_BASE} (training uses seeds below {TRAINING_SEED_LIMIT}), got {start}"
        )
    sections = {}
    for key in _OPTIONAL:
        value = data.get(key) or {}
        if not isinstance(value, Mapping):
            raise ConfigError(f"suite '{name}': '{key}' must be a mapping of config overrides")
        sections[key] = dict(value)
    suite = Suite(name, data["description"], episodes, start, sections["env"], sections["agent"])
    try:
        suite.agent_config()
    except ConfigError as exc:
        raise ConfigError(f"suite '{name}': {exc}") from None
    return suite


def parse_suites(data) -> dict[str, Suite]:
    """Validated suites from the parsed YAML document ``{"suites": {name: {...}, ...}}``."""
    if not isinstance(data, Mapping):
        raise ConfigError("a suites file must hold a mapping with the key 'suites'")
    for key in data:
        if key != "suites":
            raise ConfigError(f"unknown key '{key}' in the suites file (known: suites)")
    entries = data.get("suites")
    if not isinstance(entries, Mapping) or not entries:
        raise ConfigError("'suites' must be a non-empty mapping of suite names to suites")
    suites = {str(name): _suite_from(str(name), entry) for name, entry in entries.items()}
    owner: dict[int, str] = {}
    for suite in suites.values():
        if suite.seed_start in owner:
            raise ConfigError(
                f"suites '{owner[suite.seed_start]}' and '{suite.name}' share seed_start "
                f"{suite.seed_start}: each suite needs its own seed block"
            )
        owner[suite.seed_start] = suite.name
    return suites


def load_suites(path: str | FilePath = DEFAULT_SUITES_FILE) -> dict[str, Suite]:
    """Load and validate a suites YAML file (default: the project's ``configs/suites.yaml``)."""
    return parse_suites(read_yaml(path, "suites"))


def get_suite(name: str, suites: Mapping[str, Suite] | None = None) -> Suite:
    """The suite ``name`` (from the default file unless ``suites`` is given); one-line error if unknown."""
    suites = load_suites() if suites is None else suites
    if name not in suites:
        raise UsageError(f"unknown suite '{name}' (available: {', '.join(suites)})")
    return suites[name]


def level_suites(suites: Mapping[str, Suite] | None = None) -> list[Suite]:
    """The difficulty levels: the suites named ``level-<k>``, in order of ``k`` (each also registered
    as the env id ``VisionAvoid-Level<k>-v1`` from the same entry, by :mod:`vision_avoid_env`)."""
    suites = load_suites() if suites is None else suites
    levels = [s for name, s in suites.items() if name.startswith(LEVEL_PREFIX)]
    return sorted(levels, key=lambda s: int(s.name[len(LEVEL_PREFIX) :]))
