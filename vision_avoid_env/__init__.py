"""vision_avoid_env: a Gymnasium benchmark of vision-only obstacle avoidance for a wheeled robot.

Importing the package registers ``VisionAvoid-v1`` (procedural scenarios) and ``VisionAvoidPaper-v1``
(the paper's Sec. IV scenario), and ``VisionAvoid-Level0-v1`` ... ``VisionAvoid-Level3-v1`` (the
difficulty levels, the suites ``level-0`` ... ``level-3``). All accept nested config overrides through
``gym.make``, which adds no wrapper (no ``TimeLimit`` of a fixed step count: the env's own time
limit, in seconds, ends episodes; no ``OrderEnforcing`` or passive checker: the env enforces the
order itself, and a :meth:`~VisionAvoidEnv.set_state` needs no reset);
``gym.make_vec(id, num_envs=N)`` gives the natively batched :class:`VisionAvoidVectorEnv`.
"""

from gymnasium.envs.registration import register, registry

from .config import CONFIGS_DIR, ConfigError, EnvConfig, load_config, make_config, read_yaml
from .env import VisionAvoidEnv
from .paths import Path, Projection, Waypoint
from .scenarios import Scenario, paper_scenario, procedural_scenario
from .vector_env import VisionAvoidVectorEnv

__all__ = [
    "ConfigError",
    "EnvConfig",
    "Path",
    "Projection",
    "Scenario",
    "VisionAvoidEnv",
    "VisionAvoidVectorEnv",
    "Waypoint",
    "load_config",
    "make_config",
    "paper_scenario",
    "procedural_scenario",
]

#: Registered ids and the config overrides that define them (``configs/env/*.yaml`` mirror these).
ENV_IDS = {
    "VisionAvoid-v1": {},
    "VisionAvoidPaper-v1": {"scenario": {"kind": "paper"}},
}

# ---- difficulty levels: one definition, the suites file's ``level-<k>`` entries ----------------------
#: Suites named ``level-<k>`` in the suites file are the difficulty levels; each is also registered as
#: ``VisionAvoid-Level<k>-v1`` with that suite's ``env`` overrides (so agents can train on a level).
LEVEL_PREFIX = "level-"
#: The suites file (in the project's configs folder, :data:`~vision_avoid_env.config.CONFIGS_DIR`),
#: read here as YAML, so that this package does not import ``baselines``.
_SUITES_FILE = CONFIGS_DIR / "suites.yaml"


def level_env_id(suite_name: str) -> str:
    """``"level-2"`` -> ``"VisionAvoid-Level2-v1"``."""
    return f"VisionAvoid-Level{suite_name[len(LEVEL_PREFIX) :]}-v1"


def level_env_ids() -> dict[str, dict]:
    """Env ids of the difficulty levels and their config overrides, from the suites file (empty when
    none is installed next to this package)."""
    if not _SUITES_FILE.is_file():
        return {}
    suites = (read_yaml(_SUITES_FILE, "suites") or {}).get("suites") or {}
    return {
        level_env_id(name): dict(entry.get("env") or {})
        for name, entry in suites.items()
        if str(name).startswith(LEVEL_PREFIX)
    }


ENV_IDS.update(level_env_ids())
#: Each id's earlier version (``-v0``, whose procedural scenarios the generator of 2026-12 changed:
#: see the changelog) and the id that replaces it. ``gym.make`` of an old id raises Gymnasium's
#: ``DeprecatedEnv``; a model trained on one is evaluated, and trained further, on its successor.
SUPERSEDED = {f"{env_id[:-3]}-v0": env_id for env_id in ENV_IDS}


def current_env_id(env_id: str) -> str:
    """``env_id``, or the id that superseded it (:data:`SUPERSEDED`)."""
    return SUPERSEDED.get(env_id, env_id)


for _env_id, _overrides in ENV_IDS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point="vision_avoid_env.env:VisionAvoidEnv",
            vector_entry_point="vision_avoid_env.vector_env:VisionAvoidVectorEnv",
            # Every episode's state is the env's own, so that a set_state alone restores it (no
            # reset needed): gym.make adds no wrapper keeping state of its own. No TimeLimit (the
            # env's time limit, in seconds, is the one rule that ends episodes in time), no
            # OrderEnforcing (the env refuses step before reset itself), no PassiveEnvChecker
            # (it wants a reset through it before the first step; the tests run its checks).
            max_episode_steps=None,
            order_enforce=False,
            disable_env_checker=True,
            kwargs=_overrides,
        )
