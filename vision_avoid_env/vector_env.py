"""A natively batched VisionAvoid env: ``num_envs`` episodes stepped together by the compiled core.

:class:`VisionAvoidVectorEnv` is what ``gym.make_vec("VisionAvoid-v1", num_envs=N)`` returns (the
``vector_entry_point`` of both registered ids). It is the core (:mod:`vision_avoid_env.core`) with
N episodes plus Gymnasium's ``VectorEnv`` API; :class:`~vision_avoid_env.env.VisionAvoidEnv` is the
same core with one. Every sub-env has its own ``numpy.random.Generator`` seeded as the single env
would be, so with the same seeds and actions the vector env reproduces ``num_envs`` single envs
step for step, autoreset included (``tests/test_vector_env.py`` checks it).
"""

from __future__ import annotations

import operator
import time
from collections.abc import Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .config import EnvConfig, make_config
from .core import layout as L
from .core.batch import EpisodeBatch
from .core.episode import G_CROSS, G_PROGRESS, G_TIME
from .env import observation_space

#: Info keys of a step (dict-of-arrays, each with its ``_key`` mask); ``rewards`` holds one array
#: per reward term.
STEP_INFO_KEYS = ("is_success", "collision", "cost", "clearance", "cross_track_error", "progress")
#: Extra info keys of a sub-env's reset (object arrays, masked to the sub-envs that reset).
RESET_INFO_KEYS = ("path", "scenario", "oversize")
_MASKED_KEYS = tuple(f"_{key}" for key in (*STEP_INFO_KEYS, "time", "rewards"))
_MASKED_REWARDS = tuple(f"_{key}" for key in L.REWARD_TERMS)
#: The rows of the core's results (:meth:`~vision_avoid_env.core.batch.EpisodeBatch.gather`) that
#: a step's info and rewards are, in the order :meth:`VisionAvoidVectorEnv._step_infos` names them.
_VALUE_ROWS = operator.itemgetter(
    L.REWARD, L.R_PROGRESS, L.R_CROSS_TRACK, L.R_DANGER, L.R_COLLISION, L.R_SUCCESS, L.CLEARANCE,
    L.COST, G_CROSS, G_TIME, G_PROGRESS,
)  # fmt: skip
_END_ROWS = operator.itemgetter(L.TERMINATED, L.TRUNCATED, L.SUCCESS, L.COLLISION, 4)  # 4: done


class VisionAvoidVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` VisionAvoid envs stepped as arrays (see the module docstring).

    ## Spaces

    ``single_observation_space`` and ``single_action_space`` are those of
    :class:`~vision_avoid_env.env.VisionAvoidEnv` with the same config; ``observation_space`` and
    ``action_space`` batch them (a ``Dict`` of ``(num_envs, ...)`` float32 boxes, actions
    ``(num_envs, 2)``). Observations, rewards (float64), terminations and truncations are fresh
    arrays every step.

    ## Autoreset

    ``autoreset_mode`` ``NEXT_STEP`` (default, Gymnasium's): a sub-env that ends returns its last
    observation; the next step resets it (its action is ignored) and returns the first observation
    with reward 0. ``SAME_STEP``: the sub-env resets within the step that ends it; the returned
    observation is the new episode's first and ``info["final_obs"]`` / ``info["final_info"]`` hold
    the last (as :class:`gymnasium.vector.SyncVectorEnv` does). ``DISABLED``: nothing resets by
    itself; reset the ended sub-envs with ``reset(options={"reset_mask": terminated | truncated})``
    before the next step (a step with an ended sub-env raises
    :class:`gymnasium.error.ResetNeeded`). In every mode ``reset_mask`` resets only the sub-envs it
    selects (partial resets); the others keep their episodes, and a mask that selects none is
    refused. ``max_episode_steps`` (none by default: the env's own time limit, in seconds, ends
    episodes) truncates after that many steps, as Gymnasium's ``TimeLimit`` wrapper.

    ## Seeds and attributes

    :attr:`np_random_seed` and :attr:`np_random` are tuples with one entry per sub-env (as
    ``SyncVectorEnv``'s). :meth:`get_attr` gives a tuple of a sub-env attribute per sub-env
    (``config``, ``dt``, ``observation_space``, ``action_space``, ``render_mode``, ``spec``,
    ``scenario``, ``np_random``, ``np_random_seed``), :meth:`call` the same (or the frames for
    ``"render"``); :meth:`set_attr` sets ``render_mode``, the one attribute the sub-envs can change
    after construction (they share one config and one compiled core: make another env for
    another config).

    ## Rendering

    ``render_mode="rgb_array"``: :meth:`render` returns a tuple of ``render_envs`` frames (default
    1: the first sub-env; up to ``num_envs``), each what the single env draws for that episode
    (:func:`gymnasium.wrappers.vector.HumanRendering` tiles such a tuple into one window).

    ## Info

    Gymnasium's dict of arrays, each key with a boolean ``_key`` mask: every step
    ``is_success``, ``collision``, ``cost``, ``clearance``, ``cross_track_error``, ``progress``,
    ``time`` and ``rewards`` (a dict of per-term arrays) for every sub-env; ``path`` (the
    :class:`~vision_avoid_env.paths.Path`), ``scenario`` and ``oversize`` (object arrays) for the
    sub-envs that reset in this call. ``info["privileged"]`` of the single env (per-obstacle ground
    truth) is not built, to keep the step lean: privileged (oracle) agents and evaluation of
    per-obstacle truth use :class:`~vision_avoid_env.env.VisionAvoidEnv`; :attr:`paths` holds each
    sub-env's current prescribed path. Every call's arrays are fresh; the step keys' masks are one
    array shared by those keys (all True on a step).

    ## Counters

    :attr:`episodes_started` counts the episodes loaded since construction (resets and autoresets)
    and :attr:`start_seconds` the wall time they took (the speed benchmark reads both).

    ## Arguments

    ``gym.make_vec("VisionAvoid-v1", num_envs=N, config=None, **overrides)`` (or this class):
    ``config`` and ``overrides`` as for the single env; ``max_episode_steps``;
    ``autoreset_mode``; ``render_mode`` (None or ``"rgb_array"``) and ``render_envs``.
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | Mapping | None = None,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        render_envs: int = 1,
        **overrides,
    ):
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if int(render_envs) != render_envs or not 1 <= render_envs <= num_envs:
            raise ValueError(
                f"render_envs must be an integer from 1 to num_envs ({num_envs}), got {render_envs!r}"
            )
        modes = tuple(AutoresetMode)
        mode = next((m for m in modes if autoreset_mode in (m, m.value)), None)
        if mode is None:
            raise ValueError(
                f"autoreset_mode must be NEXT_STEP, SAME_STEP or DISABLED, got {autoreset_mode!r}"
            )
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be positive, got {max_episode_steps!r}")
        self.config = cfg = make_config(config, **overrides)
        self.num_envs = n = int(num_envs)
        self.dt = cfg.dt
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self.render_envs = int(render_envs)
        self.metadata = {
            **self.metadata,
            "autoreset_mode": mode,
            "render_fps": max(1, round(1.0 / cfg.dt)),
        }
        self.single_observation_space = observation_space(cfg)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        sizes = [box.shape[0] for box in self.single_observation_space.spaces.values()]
        a, b = np.cumsum(sizes)[:-1].tolist()
        # (index tuples made once: a step's three observation views cost 2/3 of building them)
        self._parts = (np.s_[:, :a], np.s_[:, a:b], np.s_[:, b:])
        self._sim = EpisodeBatch(cfg, n, max_episode_steps)
        #: The prescribed path of each sub-env's current episode.
        self._scenarios = self._sim.scenarios  # (each sub-env's current one; None before)
        self._autoreset = np.zeros(n, dtype=bool)
        self._actions = np.empty((n, 2))  # (each step's actions as the core reads them)
        self._everyone = np.ones(n, dtype=bool)  # (copied for each step's masks)
        self._n_ended = 0  # sub-envs that ended on the last step (NEXT_STEP resets them next)
        self._has_reset = False
        self._seeds: list[int | None] = [None] * n  # each sub-env's generator's seed
        self._generators: list[np.random.Generator | None] = [None] * n
        self._lent = False  # whether the generators were handed out (np_random) since
        self._renderers: list = [None] * self.render_envs
        self._trails: list[list[tuple[float, float]]] = [[] for _ in range(self.render_envs)]
        #: Episodes loaded since construction (resets and autoresets), and the seconds they took.
        self.episodes_started = 0
        self.start_seconds = 0.0

    def single_env_attribute(self, name: str):
        """The attribute ``name`` each sub-env has as a single env of this config: ``config``,
        ``dt``, ``observation_space``, ``action_space``, ``render_mode`` (None) or ``spec``."""
        known = {
            "config": self.config,
            "dt": self.dt,
            "observation_space": self.single_observation_space,
            "action_space": self.single_action_space,
            "render_mode": self.render_mode,
            "spec": self.spec,
        }
        if name not in known:
            raise AttributeError(f"a VisionAvoid sub-env has no attribute {name!r} to report")
        return known[name]

    #: Attributes :meth:`get_attr` reads per sub-env (the others are the same for all).
    PER_SUB_ENV = ("scenario", "np_random", "np_random_seed")

    def get_attr(self, name: str) -> tuple:
        """The attribute ``name`` of every sub-env, a tuple (as ``SyncVectorEnv.get_attr``):
        :meth:`single_env_attribute`'s, or the per-sub-env ``scenario`` (None before its first
        reset), ``np_random`` and ``np_random_seed``."""
        if name in self.PER_SUB_ENV:
            return {"scenario": tuple(self._scenarios), "np_random": self.np_random}.get(
                name, self.np_random_seed
            )
        return (self.single_env_attribute(name),) * self.num_envs

    def call(self, name: str, *args, **kwargs) -> tuple:
        """``SyncVectorEnv.call``: ``"render"`` gives :meth:`render`'s frames; an attribute of
        :meth:`get_attr` (which takes no arguments) gives its values."""
        if name == "render":
            return self.render(*args, **kwargs)
        if args or kwargs:
            raise TypeError(f"{name!r} is an attribute of the sub-envs and takes no arguments")
        return self.get_attr(name)

    def set_attr(self, name: str, values) -> None:
        """Set ``render_mode`` (None or ``"rgb_array"``) of every sub-env: one value, or one per
        sub-env, all equal (the sub-envs render alike). Nothing else can change after
        construction."""
        if name != "render_mode":
            raise AttributeError(
                f"cannot set {name!r} of the sub-envs: they share one config and one compiled "
                "core (make another env); only 'render_mode' can be set"
            )
        if isinstance(values, (list, tuple)):
            if len(values) != self.num_envs or len(set(values)) != 1:
                raise ValueError(
                    f"give one render_mode, or {self.num_envs} equal ones, got {values!r}"
                )
            values = values[0]
        if values not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {values!r}")
        if values is not None and self.render_mode is None and self._has_reset:
            self._restart_trails(np.arange(self.render_envs))  # (not kept while not rendering)
        self.render_mode = values

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:
        """Each sub-env's seed: the one its generator was made from (at a seeded reset, or drawn
        from the OS at its first unseeded one); None before its first reset."""
        return tuple(self._seeds)

    @property
    def np_random(self) -> tuple[np.random.Generator | None, ...]:
        """Each sub-env's generator (scenarios, camera noise, drop-outs); None before its first
        reset. Their states are the episodes' streams, which the core keeps while the env steps
        (as the single env's ``np_random``)."""
        if not self._lent:
            for i, rng in enumerate(self._generators):
                if rng is not None:
                    self._sim.give(i, rng)
            self._lent = True
        return tuple(self._generators)

    def _take_back(self) -> None:
        """After :attr:`np_random` was handed out, the episodes go on from the generators."""
        for i, rng in enumerate(self._generators):
            if rng is not None:
                self._sim.take(i, rng)
        self._lent = False

    def render(self) -> tuple[np.ndarray, ...] | None:
        """The frames of the first ``render_envs`` sub-envs, (H, W, 3) uint8 each (a tuple, as
        ``SyncVectorEnv.render``); None with a warning without a ``render_mode``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if not self._has_reset:
            raise gym.error.ResetNeeded("call reset() before render()")
        from .render import Renderer, episode_view

        frames = []
        for i in range(self.render_envs):
            if self._renderers[i] is None:
                self._renderers[i] = Renderer(self.render_mode, self.metadata["render_fps"])
            view = episode_view(self._sim, i, self.config, self._scenarios[i], self._trails[i])
            frames.append(self._renderers[i].draw(view))
        return tuple(frames)

    @property
    def paths(self) -> list:
        """The prescribed path of each sub-env's current episode (None before its first reset)."""
        return [None if scenario is None else scenario.path for scenario in self._scenarios]

    @property
    def nbytes(self) -> int:
        """Bytes held by the episodes' state arrays (the padded path tables included)."""
        return self._sim.nbytes

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | list | None = None, options: Mapping | None = None):
        """Reset sub-envs: all, or those of ``options["reset_mask"]``; seeds as ``SyncVectorEnv``.

        ``seed``: ``None``, an int (sub-env ``i`` gets ``seed + i``) or one seed per sub-env.
        Other ``options`` (``scenario``, ``start_pose``) go to every sub-env's reset.
        """
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"give one seed per sub-env ({n}), got {len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({n},), got "
                    f"{mask.dtype} of shape {mask.shape}"
                )
            if not mask.any():
                raise ValueError(
                    "options['reset_mask'] selects no sub-env: set True for each one to reset"
                )
        if not self._has_reset and not mask.all():
            raise ValueError("the first reset must reset every sub-env (no reset_mask)")
        episodes = np.flatnonzero(mask)
        if self._lent:
            self._take_back()
        for i in episodes:
            if seeds[i] is not None or self._generators[i] is None:
                self._generators[i], self._seeds[i] = seeding.np_random(seeds[i])
                self._sim.take(i, self._generators[i])
        self._start(episodes, options)
        self._autoreset[mask] = False
        self._n_ended = int(np.count_nonzero(self._autoreset))
        self._has_reset = True
        infos = self._step_infos(*self._gathered())[0]
        infos.update(self._reset_infos(episodes))
        mask = mask.copy()
        for key in _MASKED_KEYS:  # the step keys of the sub-envs that reset
            infos[key] = mask
        for key in _MASKED_REWARDS:
            infos["rewards"][key] = mask
        return self._observation(), infos

    def step(self, actions):
        """Step every sub-env (``NEXT_STEP``: those that ended last step reset instead)."""
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        if self.autoreset_mode is AutoresetMode.DISABLED and self._n_ended:
            raise gym.error.ResetNeeded(
                f"sub-env(s) {np.flatnonzero(self._autoreset).tolist()} ended: reset them "
                "(options={'reset_mask': ...}) before the next step (autoreset_mode DISABLED)"
            )
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 2) or a.dtype.kind not in "iuf":
            raise ValueError(
                f"actions must be real numbers of shape ({self.num_envs}, 2), got shape "
                f"{a.shape} of dtype {a.dtype}"
            )
        self._actions[...] = a  # (float64, as the core reads them: cheaper than a fresh array)
        a = self._actions
        if self._lent:
            self._take_back()
        sim = self._sim
        next_step = self.autoreset_mode is AutoresetMode.NEXT_STEP
        resetting = np.flatnonzero(self._autoreset) if next_step and self._n_ended else ()
        values, ends = self._results()
        if len(resetting):  # they reset instead of stepping (their action is ignored)
            sim.step(a, values, ends, np.flatnonzero(~self._autoreset))
            self._start(resetting, {})  # reward 0, not ended, the reset's info
            n_done = sim.gather(values, ends)
        else:
            n_done = sim.step(a, values, ends)
        infos, rewards, (terminated, truncated, done) = self._step_infos(values, ends)
        if self.render_mode is not None:
            self._extend_trails()
        if self.autoreset_mode is not AutoresetMode.SAME_STEP:  # NEXT_STEP or DISABLED
            if len(resetting):
                infos.update(self._reset_infos(resetting))
            self._autoreset, self._n_ended = done, n_done
            return self._observation(), rewards, terminated, truncated, infos
        if n_done:  # SAME_STEP: the ended sub-envs reset now
            obs = self._observation()
            ended = np.flatnonzero(done)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in ended:
                final_obs[i] = {k: v[i].copy() for k, v in obs.items()}
            final_info = _masked(infos, done)
            self._start(ended, {})
            new = self._step_infos(*self._gathered())[0]
            for key in (*STEP_INFO_KEYS, "time"):
                infos[key][done] = new[key][done]
            for key in L.REWARD_TERMS:
                infos["rewards"][key][done] = new["rewards"][key][done]
            infos.update(self._reset_infos(ended))
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return self._observation(), rewards, terminated, truncated, infos

    def __getstate__(self) -> dict:
        """What ``pickle`` and ``copy.deepcopy`` copy: everything but the renderers (drawing
        surfaces; a copy makes its own at its first ``render``)."""
        return {**self.__dict__, "_renderers": [None] * self.render_envs}

    def close_extras(self, **kwargs):
        for renderer in self._renderers:
            if renderer is not None:
                renderer.close()
        self._renderers = [None] * self.render_envs

    # ------------------------------------------------------------------ helpers
    def _start(self, episodes: np.ndarray, options: Mapping) -> None:
        """Load new episodes into ``episodes`` (sorted indices; from each one's generator) and
        take their first frame; count them and their time (:attr:`episodes_started`,
        :attr:`start_seconds`)."""
        t0 = time.perf_counter()
        episodes = episodes.astype(np.int64, copy=False)
        self._sim.start(episodes, options)
        if self.render_mode is not None and episodes[0] < self.render_envs:  # (sorted episodes)
            self._restart_trails(episodes[episodes < self.render_envs])
        self.episodes_started += len(episodes)
        self.start_seconds += time.perf_counter() - t0

    def _restart_trails(self, episodes: np.ndarray) -> None:
        """The trails of the rendered sub-envs of ``episodes`` start again at their position."""
        for i in episodes.tolist():
            self._trails[i] = [tuple(self._sim.pose[i, [L.X, L.Y]].tolist())]

    def _extend_trails(self) -> None:
        """Add the current positions of the rendered sub-envs to their trails."""
        xy = self._sim.pose[: self.render_envs, [L.X, L.Y]].tolist()
        for trail, point in zip(self._trails, xy, strict=True):
            trail.append(tuple(point))

    def _observation(self) -> dict[str, np.ndarray]:
        buf = self._sim.obs.copy()
        camera, ego, path = self._parts
        return {"camera": buf[camera], "ego": buf[ego], "path": buf[path]}

    def _results(self) -> tuple[np.ndarray, np.ndarray]:
        """Fresh ``(values, ends)`` arrays for the results of every sub-env (unfilled: as
        :meth:`~vision_avoid_env.core.batch.EpisodeBatch.gather` fills them)."""
        n = self.num_envs
        return np.empty((11, n)), np.empty((5, n), dtype=bool)

    def _gathered(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_results` filled with every sub-env's current results."""
        values, ends = self._results()
        self._sim.gather(values, ends)
        return values, ends

    def _step_infos(self, values: np.ndarray, ends: np.ndarray) -> tuple:
        """The step keys of every sub-env from the results ``values`` and ``ends``, with all-True
        masks; the rewards and ``(terminated, truncated, done)``.

        Every value is a row of the two fresh arrays the core filled (taken by one
        ``itemgetter`` call per array, the cheapest way to many views), and the masks are one fresh
        array shared by every key: a few allocations a step whatever N.
        """
        (reward, progress, cross_track, danger, collision, success, clearance, cost, cross,
         time_, along) = _VALUE_ROWS(values)  # fmt: skip
        terminated, truncated, is_success, is_collision, done = _END_ROWS(ends)
        every = self._everyone.copy()
        rewards = {
            "progress": progress, "cross_track": cross_track, "danger": danger,
            "collision": collision, "success": success,
            "_progress": every, "_cross_track": every, "_danger": every,
            "_collision": every, "_success": every,
        }  # fmt: skip
        infos = {
            "is_success": is_success, "collision": is_collision, "cost": cost,
            "clearance": clearance, "cross_track_error": cross, "progress": along,
            "time": time_, "rewards": rewards,
            "_is_success": every, "_collision": every, "_cost": every, "_clearance": every,
            "_cross_track_error": every, "_progress": every, "_time": every, "_rewards": every,
        }  # fmt: skip
        return infos, reward, (terminated, truncated, done)

    def _reset_infos(self, episodes: np.ndarray) -> dict:
        """``path``, ``scenario`` and ``oversize`` (object arrays) of the sub-envs that reset, with
        one mask shared by the three keys."""
        n = self.num_envs
        mask = np.zeros(n, dtype=bool)
        mask[episodes] = True
        paths, names, oversize = np.empty((len(RESET_INFO_KEYS), n), dtype=object)  # (None)
        for i in episodes.tolist():
            scenario = self._scenarios[i]
            paths[i], names[i], oversize[i] = scenario.path, scenario.name, scenario.oversize
        return {
            "path": paths, "_path": mask, "scenario": names, "_scenario": mask,
            "oversize": oversize, "_oversize": mask,
        }  # fmt: skip


def _masked(infos: dict, mask: np.ndarray) -> dict:
    """The step keys of ``infos`` for the sub-envs of ``mask`` (Gymnasium's ``final_info``): the
    values copied, the masks set to ``mask``."""
    out = {}
    for key in (*STEP_INFO_KEYS, "time"):
        out[key] = infos[key].copy()
        out[f"_{key}"] = mask.copy()
    rewards = {key: infos["rewards"][key].copy() for key in L.REWARD_TERMS}
    for key in L.REWARD_TERMS:
        rewards[f"_{key}"] = mask.copy()
    out["rewards"], out["_rewards"] = rewards, mask.copy()
    return out
