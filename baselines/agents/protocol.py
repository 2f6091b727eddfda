"""The agent protocol: what the evaluation harness drives, and the one map from inputs to actions.

An agent never receives the env object. It is built from
:class:`~baselines.agents.settings.AgentSettings` (what an agent may know: action limits, the camera
it assumes, ``L_min``, ``L_max``, ``d``, ``dt``) and a seed (:func:`baselines.agents.registry.make_agent`),
then per episode gets ``reset(observation, info)`` (``info["path"]`` is the prescribed path),
``act(observation) -> action`` (the env's normalised action) every step and ``observe_info(info)``
after it. ``diagnostics()`` returns what the agent believes (estimates, planned path, events) for plots
and metrics.

Ground truth. The info's ground-truth entry (key ``privileged``) reaches only an agent whose
registry entry says ``privileged=True`` (:mod:`baselines.agents.registry`); the harness hands every
other agent a copy of ``info`` without that key, at reset and at every step, so an agent that reads
it without declaring it fails (``KeyError``) instead of quietly cheating.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from .settings import AgentSettings


@runtime_checkable
class Agent(Protocol):
    """What the evaluation harness drives."""

    def reset(self, observation: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        """Start an episode from the first observation and the reset ``info`` (with ``path``)."""

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The normalised action ``(2,)`` in ``[-1, 1]`` for this observation."""

    def observe_info(self, info: dict[str, Any]) -> None:
        """Each step's ``info`` after the step (``privileged`` only for a privileged agent)."""

    def diagnostics(self) -> dict[str, Any]:
        """What the agent believes: estimates, planned path, events (for plots and metrics)."""


class BaseAgent:
    """Convenience base: no-op ``reset`` and ``observe_info``, empty ``diagnostics``."""

    def reset(self, observation, info) -> None:  # noqa: D102
        pass

    def act(self, observation) -> np.ndarray:  # noqa: D102
        raise NotImplementedError

    def observe_info(self, info) -> None:  # noqa: D102
        pass

    def diagnostics(self) -> dict[str, Any]:  # noqa: D102
        return {}


def action_from_inputs(v: float, r: float, settings: AgentSettings) -> np.ndarray:
    """Normalised action for speed ``v`` (m/s) and yaw rate ``r`` (rad/s): the env's affine map inverted."""
    robot = settings.robot
    a0 = 2.0 * (v - robot.v_min) / (robot.v_max - robot.v_min) - 1.0
    a1 = r / robot.r_max
    # Clipped as floats (np.clip on two values costs more than the rest of this function).
    return np.array([min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)], dtype=np.float32)
