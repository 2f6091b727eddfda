"""The registry of agents: one static table, :data:`AGENTS`, of name -> :class:`AgentEntry`.

An entry names its factory (``"module:attribute"``, imported on first use, so that reading the table
imports no agent), the keyword arguments that make it a variant (the danger-radius variants of the
reference agent are entries with ``danger_radius=...``, not names parsed apart), its family
(``planner``, ``learned``, ``trivial``) and whether it is ``privileged``: only a privileged agent is
handed the info's ground-truth entry (key ``privileged``) by the harness, and plots and tables mark
privileged agents from this flag, never from a name. A factory is called as ``factory(settings, seed=seed,
**kwargs)`` with :class:`~baselines.agents.settings.AgentSettings`.

Worker processes know the entries of this table; :func:`register_agent` adds one at run time (tests,
scripts), which only the process that added it knows.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from vision_avoid_env.config import EnvConfig

from ..errors import UsageError
from .learned.loading import SHIPPED_MODELS, shipped_folder, shipped_seeds
from .protocol import Agent
from .reference.bounds import DANGER_RADIUS_RULES
from .settings import AgentSettings, as_agent_settings

#: Families of agents: the shared planner fed by a belief layer, a trained model, a lower bound.
FAMILIES = ("planner", "learned", "trivial")


@dataclass(frozen=True)
class AgentEntry:
    """One registered agent.

    Attributes
    ----------
    factory : ``"module:attribute"`` of a callable ``(settings, seed=..., **kwargs) -> Agent`` (the
        built-in entries), or the callable itself (an entry a test or script registers).
    description : one line for ``--help`` and tables.
    family : one of :data:`FAMILIES`.
    privileged : True for an agent that reads the info's ground-truth entry (key ``privileged``).
    kwargs : keyword arguments that make this entry a variant of its factory.
    """

    factory: str | Callable[..., Agent]
    description: str
    family: str
    privileged: bool = False
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if self.family not in FAMILIES:
            raise ValueError(f"agent family must be one of {FAMILIES}, got {self.family!r}")

    def build(self, settings: AgentSettings, seed: int = 0, **kwargs) -> Agent:
        """The agent for ``settings`` and ``seed``; ``kwargs`` override the entry's own."""
        factory = self.factory
        if isinstance(factory, str):
            module, _, name = factory.partition(":")
            factory = getattr(importlib.import_module(module), name)
        return factory(settings, seed=seed, **{**self.kwargs, **kwargs})


_REFERENCE = "baselines.agents.reference.agent:ReferenceAgent"

#: Every built-in agent, by registry name.
AGENTS: dict[str, AgentEntry] = {
    "naive": AgentEntry(
        "baselines.agents.trivial:NaiveAgent",
        "path following only, no avoidance (lower bound)",
        "trivial",
    ),
    "random": AgentEntry(
        "baselines.agents.trivial:RandomAgent", "uniform random actions (floor)", "trivial"
    ),
    "reference": AgentEntry(
        _REFERENCE, "the paper's pipeline (danger radius: guaranteed_min)", "planner"
    ),
    **{
        f"reference-{rule}": AgentEntry(
            _REFERENCE,
            f"the paper's pipeline, danger radius '{rule}'",
            "planner",
            kwargs={"danger_radius": rule},
        )
        for rule in DANGER_RADIUS_RULES
    },
    "ekf": AgentEntry(
        "baselines.agents.ekf:EkfAgent",
        "the reference planner fed by an EKF per slot (danger radius: worst_case)",
        "planner",
    ),
    "oracle": AgentEntry(
        "baselines.agents.oracle:OracleAgent",
        "PRIVILEGED: the reference planner fed by true obstacles in range (upper bound)",
        "planner",
        privileged=True,
    ),
    # The models shipped in baselines/models/<name>/, loaded on first use.
    **{
        name: AgentEntry(
            "baselines.agents.learned.loading:load_shipped_agent",
            model.description,
            "learned",
            kwargs={"name": name},
        )
        for name, model in SHIPPED_MODELS.items()
    },
    # One entry per shipped training seed of each (the default one included), for the aggregates.
    **{
        f"{name}@seed-{k}": AgentEntry(
            "baselines.agents.learned.loading:load_shipped_agent",
            f"{model.description}, training seed {k}",
            "learned",
            kwargs={"name": name, "training_seed": k},
        )
        for name, model in SHIPPED_MODELS.items()
        for k in shipped_seeds(name)
    },
}


def register_agent(name: str, entry: AgentEntry) -> None:
    """Add ``entry`` under ``name`` for this process (module docstring)."""
    if name in AGENTS:
        raise ValueError(f"agent '{name}' is already registered")
    AGENTS[name] = entry


def available_agents() -> dict[str, str]:
    """Registered names and their one-line descriptions, sorted by name."""
    return {name: AGENTS[name].description for name in sorted(AGENTS)}


def agent_entry(name: str) -> AgentEntry:
    """The entry of ``name``; a one-line :class:`~baselines.errors.UsageError` if unknown."""
    try:
        return AGENTS[name]
    except KeyError:
        raise UsageError(
            f"unknown agent '{name}' (available: {', '.join(sorted(AGENTS))})"
        ) from None


def make_agent(name: str, settings: AgentSettings | EnvConfig, seed: int = 0, **kwargs) -> Agent:
    """Build the registered agent ``name``; an :class:`EnvConfig` is first reduced to what an agent
    may know (:meth:`AgentSettings.from_env_config`)."""
    return agent_entry(name).build(as_agent_settings(settings), seed, **kwargs)


def danger_radius_variants() -> dict[str, str]:
    """Danger-radius rule -> the registry name of the variant built with it (Remark 2's trade-off)."""
    return {e.kwargs["danger_radius"]: n for n, e in AGENTS.items() if "danger_radius" in e.kwargs}


def training_runs(names) -> dict[str, list[str]]:
    """The learned agents among ``names`` grouped by shipped model: ``{"ppo": ["ppo@seed-0",
    "ppo@seed-1"]}``, one name per training seed (``ppo`` and the entry of its default seed are one
    run: the first given is kept). The results of a group are aggregated over its seeds."""
    groups: dict[str, dict[int, str]] = {}
    for name in names:
        entry = AGENTS.get(name)
        if entry is None or entry.family != "learned" or "name" not in entry.kwargs:
            continue
        model = entry.kwargs["name"]
        seed = entry.kwargs.get("training_seed")
        if seed is None:  # the default folder: its seed is the one whose folder it is
            seeds = {folder: k for k, folder in shipped_seeds(model).items()}
            seed = seeds.get(shipped_folder(model), -1)
        groups.setdefault(model, {}).setdefault(seed, name)
    return {model: list(by_seed.values()) for model, by_seed in groups.items()}


def is_privileged(name: str) -> bool:
    """Whether the agent ``name`` is handed ground truth; False for a model path (not registered)."""
    entry = AGENTS.get(name)
    return entry is not None and entry.privileged
