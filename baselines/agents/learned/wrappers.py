"""Observation wrappers of the learned agents: frame stacking and the hybrid fast-estimator features.

Each wrapper is a thin :class:`gymnasium.Wrapper` around an :class:`ObservationTransform`, a stateful
map from the env's observation stream to the policy's (``reset(observation)`` on the first one,
``step(action, observation)`` on each next one, with the action that led to it). Training wraps the
env (``env_wrapper`` in ``configs/train/*.yaml``, the rl-zoo3 way); a loaded model runs the *same*
transforms on the raw observations the evaluation harness hands it (:data:`WRAPPERS`,
:func:`make_transforms`), so a policy sees at evaluation exactly what it saw in training.

Both keep the env's ``Dict`` observation (SB3's ``MultiInputPolicy`` takes it as is):

* :class:`FrameStack`: every key becomes the concatenation of ``n_frames`` observations spaced
  ``stride`` steps apart, oldest first. Range is not observed; it shows only in how the angles move
  over time (``alpha`` grows as ``z`` shrinks, Eq. 17), so a memoryless policy needs the history.
* :class:`HybridEstimates`: runs the paper's fast estimator (Eqs. 20-27, 33-35) on the camera slots,
  as :class:`~baselines.agents.reference.agent.ReferenceAgent` does, and adds a key ``estimates``
  ``(5 n_slots,)``: per slot ``[valid, L_hat, z_hat, x_rel, y_rel]``, size (m), range (m) and the
  estimated obstacle centre (Eq. 27) relative to the robot in the robot frame (m, ``x`` ahead,
  ``y`` left); all 0 where the slot has no estimate (``valid = 0``). A learned controller on top of
  the paper's estimator.
"""

from __future__ import annotations

import math
from collections import deque

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from vision_avoid_env.config import ConfigError, EnvConfig

from ..settings import AgentSettings

#: Columns of the ``estimates`` observation of :class:`HybridEstimates`, one row per track slot.
ESTIMATE_COLUMNS = ("valid", "l_hat", "z_hat", "x_rel", "y_rel")


class ObservationTransform:
    """A stateful map from the env's observations to the policy's, the core of a wrapper.

    Attributes
    ----------
    observation_space : the ``Dict`` space of the transformed observations.
    """

    observation_space: spaces.Dict

    def reset(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Start an episode from its first observation; return the transformed one."""
        raise NotImplementedError

    def step(self, action: np.ndarray, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The transformed ``observation`` that followed ``action`` (the env's normalised action)."""
        raise NotImplementedError

    def diagnostics(self) -> dict:
        """What the transform believes (for the evaluation harness); empty by default."""
        return {}


class FrameStackTransform(ObservationTransform):
    """Each key: ``n_frames`` observations ``stride`` steps apart, concatenated, oldest first.

    At the start of an episode the history is filled with the first observation.
    """

    def __init__(self, observation_space: spaces.Dict, n_frames: int = 4, stride: int = 1):
        if not isinstance(observation_space, spaces.Dict):
            raise ConfigError(
                f"FrameStack needs a Dict observation space, got {type(observation_space).__name__}"
            )
        for name, value in (("n_frames", n_frames), ("stride", stride)):
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ConfigError(f"FrameStack {name} must be a positive integer, got {value!r}")
        self.n_frames, self.stride = n_frames, stride
        self.keys = tuple(observation_space.spaces)
        for key, box in observation_space.spaces.items():
            if not isinstance(box, spaces.Box) or len(box.shape) != 1:
                raise ConfigError(f"FrameStack needs flat Box entries; '{key}' is {box}")
        self.observation_space = spaces.Dict(
            {
                key: spaces.Box(
                    np.tile(box.low, n_frames), np.tile(box.high, n_frames), dtype=box.dtype
                )
                for key, box in observation_space.spaces.items()
            }
        )
        # History slots from oldest to newest that make up the output.
        self._depth = (n_frames - 1) * stride + 1
        self._pick = tuple(range(0, self._depth, stride))

    def reset(self, observation):
        self._history = deque([observation] * self._depth, maxlen=self._depth)
        return self._stacked()

    def step(self, action, observation):
        self._history.append(observation)
        return self._stacked()

    def _stacked(self) -> dict[str, np.ndarray]:
        frames = [self._history[i] for i in self._pick]
        return {key: np.concatenate([f[key] for f in frames]) for key in self.keys}


class HybridEstimatesTransform(ObservationTransform):
    """Append the fast estimator's per-slot beliefs to the observation (key ``estimates``).

    The estimator runs as in :class:`~baselines.agents.reference.agent.ReferenceAgent` with
    ``known_input=False`` and ``min_track_age=0.25`` (the plain hold and a size fused after 0.25 s,
    the inputs the shipped hybrid models were trained on): default (20 Hz camera) gains with the
    env's priors, ``observe(camera, x, y, psi, v, t)`` on each frame
    before the command, ``step(camera, v, r)`` over the coming frame with the yaw rate ``r`` of the
    action actually taken (the env's map ``r = clip(a1, -1, 1) r_max``) and ``f`` at the odometry
    speed. Values are clipped to the space: ``L_hat`` to ``[0, 2 L_max]``, ``z_hat`` to
    ``[0, 2 R_s]``, the relative position to ``[-2 R_s, 2 R_s]``.
    """

    def __init__(self, settings: AgentSettings, observation_space: spaces.Dict):
        from ..reference.agent import SIZE_ESTIMATES, FastEstimatorBeliefs, default_gains

        n = settings.camera.n_slots
        camera = (
            observation_space.spaces.get("camera")
            if isinstance(observation_space, spaces.Dict)
            else None
        )
        if camera is None or camera.shape != (5 * n,) or "ego" not in observation_space.spaces:
            raise ConfigError(
                f"HybridEstimates needs the env's raw observation (camera ({5 * n},), ego); "
                f"got {observation_space}"
            )
        if "estimates" in observation_space.spaces:
            raise ConfigError(
                "HybridEstimates is applied twice (observation already has 'estimates')"
            )
        self.settings = settings
        self.n_slots = n
        self.beliefs = FastEstimatorBeliefs(
            settings, default_gains(settings), "guaranteed_min", 0.2, SIZE_ESTIMATES[0], 0.25
        )
        self._r_max = settings.robot.r_max
        size_cap, range_cap = 2.0 * settings.task.l_max, 2.0 * settings.camera.sensor_range
        self._low = np.tile(np.array([0.0, 0.0, 0.0, -range_cap, -range_cap]), n)
        self._high = np.tile(np.array([1.0, size_cap, range_cap, range_cap, range_cap]), n)
        self.observation_space = spaces.Dict(
            {
                **observation_space.spaces,
                "estimates": spaces.Box(
                    self._low.astype(np.float32), self._high.astype(np.float32), dtype=np.float32
                ),
            }
        )

    def reset(self, observation):
        self.beliefs.reset()
        self.t = 0.0
        return self._observe(observation)

    def step(self, action, observation):
        r = min(max(float(np.asarray(action).reshape(-1)[1]), -1.0), 1.0) * self._r_max
        self.beliefs.step(self._camera, self._v, r)
        self.t += self.settings.dt
        return self._observe(observation)

    def _observe(self, observation) -> dict[str, np.ndarray]:
        camera = np.asarray(observation["camera"], dtype=float).reshape(self.n_slots, 5)
        x, y, psi, v, _ = (float(u) for u in observation["ego"])
        est = self.beliefs
        est.observe(camera, x, y, psi, v, self.t)
        self._camera, self._v = camera, v
        valid = est.has_estimate
        dx, dy = est.centre[:, 0] - x, est.centre[:, 1] - y
        c, s = math.cos(psi), math.sin(psi)
        table = np.stack(
            (
                valid.astype(float),
                np.nan_to_num(est.l_hat),
                np.nan_to_num(est.z_hat),
                c * dx + s * dy,
                c * dy - s * dx,
            ),
            axis=1,
        )
        table[~valid] = 0.0
        estimates = np.clip(table.reshape(-1), self._low, self._high).astype(np.float32)
        return {**observation, "estimates": estimates}

    def diagnostics(self) -> dict:
        """The estimator's per-slot beliefs in the harness's format (``l_hat``, ``z_hat``, ...)."""
        from ..planner_agent import estimates_table

        return {"estimates": estimates_table(self.beliefs)}


class TransformWrapper(gym.Wrapper):
    """Apply an :class:`ObservationTransform` to an env's observations."""

    def __init__(self, env: gym.Env, transform: ObservationTransform):
        super().__init__(env)
        self.transform = transform
        self.observation_space = transform.observation_space

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        return self.transform.reset(observation), info

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        return self.transform.step(action, observation), reward, terminated, truncated, info


def env_config(env: gym.Env) -> EnvConfig:
    """The :class:`EnvConfig` of a (wrapped) VisionAvoid env."""
    config = getattr(env.unwrapped, "config", None)
    if not isinstance(config, EnvConfig):
        raise ConfigError(
            f"this wrapper needs a VisionAvoid env, got {type(env.unwrapped).__name__}"
        )
    return config


class FrameStack(TransformWrapper):
    """Stack ``n_frames`` observations ``stride`` steps apart per key (see :class:`FrameStackTransform`)."""

    def __init__(self, env: gym.Env, n_frames: int = 4, stride: int = 1):
        super().__init__(
            env, self.make_transform(None, env.observation_space, n_frames=n_frames, stride=stride)
        )

    @staticmethod
    def make_transform(settings, observation_space, n_frames: int = 4, stride: int = 1):
        """The transform of this wrapper (``settings`` unused)."""
        return FrameStackTransform(observation_space, n_frames, stride)


class HybridEstimates(TransformWrapper):
    """Add the fast estimator's per-slot estimates (see :class:`HybridEstimatesTransform`)."""

    def __init__(self, env: gym.Env):
        settings = AgentSettings.from_env_config(env_config(env))
        super().__init__(env, self.make_transform(settings, env.observation_space))

    @staticmethod
    def make_transform(settings, observation_space):
        """The transform of this wrapper for an agent told ``settings``."""
        return HybridEstimatesTransform(settings, observation_space)


#: Wrappers a saved model may name in its ``env_wrapper`` (import path -> class).
WRAPPERS = {
    f"{__name__}.FrameStack": FrameStack,
    f"{__name__}.HybridEstimates": HybridEstimates,
    # The paths before the rooms move: named by the shipped run.json files and configs/train/*.yaml.
    "baselines.learned.wrappers.FrameStack": FrameStack,
    "baselines.learned.wrappers.HybridEstimates": HybridEstimates,
}


def wrapper_specs(env_wrapper) -> list[tuple[str, dict]]:
    """``env_wrapper`` of an rl-zoo3 config (a name, a ``{name: kwargs}``, or a list) as pairs."""
    if env_wrapper is None:
        return []
    items = env_wrapper if isinstance(env_wrapper, list) else [env_wrapper]
    specs = []
    for item in items:
        if isinstance(item, str):
            specs.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            name, kwargs = next(iter(item.items()))
            specs.append((str(name), dict(kwargs or {})))
        else:
            raise ConfigError(
                f"env_wrapper entries must be a class path or {{path: kwargs}}, got {item!r}"
            )
    return specs


def make_transforms(
    env_wrapper, settings: AgentSettings, observation_space: spaces.Dict
) -> list[ObservationTransform]:
    """The transforms of the wrappers named in ``env_wrapper``, innermost first (as rl-zoo3 applies them)."""
    transforms = []
    space = observation_space
    for name, kwargs in wrapper_specs(env_wrapper):
        if name not in WRAPPERS:
            raise ConfigError(
                f"env_wrapper '{name}' is not one the model loader can rebuild "
                f"(known: {', '.join(WRAPPERS)})"
            )
        transform = WRAPPERS[name].make_transform(settings, space, **kwargs)
        transforms.append(transform)
        space = transform.observation_space
    return transforms
