"""vision_avoid_env: a Gymnasium benchmark of vision-only obstacle avoidance for a wheeled robot.

Importing the package registers ``VisionAvoid-v0`` (procedural scenarios) and ``VisionAvoidPaper-v0``
(the paper's Sec. IV scenario). Both accept nested config overrides through ``gym.make``;
``gym.make_vec(id, num_envs=N)`` gives the natively batched :class:`VisionAvoidVectorEnv`.
"""

from gymnasium.envs.registration import register, registry

from .config import ConfigError, EnvConfig, load_config, make_config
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
    "VisionAvoid-v0": {},
    "VisionAvoidPaper-v0": {"scenario": {"kind": "paper"}},
}
#: A safety cap on steps; the env's own time limit (seconds, ``task.time_limit_factor``) ends episodes.
MAX_EPISODE_STEPS = 20_000

for _env_id, _overrides in ENV_IDS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point="vision_avoid_env.env:VisionAvoidEnv",
            vector_entry_point="vision_avoid_env.vector_env:VisionAvoidVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=_overrides,
        )
