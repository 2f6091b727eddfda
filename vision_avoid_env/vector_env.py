"""A natively batched VisionAvoid env: ``num_envs`` episodes stepped together as NumPy arrays.

:class:`VisionAvoidVectorEnv` is what ``gym.make_vec("VisionAvoid-v0", num_envs=N)`` returns (the
``vector_entry_point`` of both registered ids). One step is a fixed sequence of array operations over
all sub-envs (unicycle arcs, tracked path projections, camera angles, visibility, drop-outs, track
slots, observations, rewards); the only Python loops run over the few sub-envs that reset this step
or whose block of camera random numbers is used up.

Every sub-env is a :class:`~vision_avoid_env.env.VisionAvoidEnv` in all but the data layout: it has
its own ``numpy.random.Generator`` seeded as the single env would be, resets through the single
env's own code (a template env does the reset and hands its state over), and each step repeats the
single env's floating-point operations element by element. With the same seeds and actions the
vector env therefore reproduces ``num_envs`` single envs step for step, autoreset included
(``tests/test_vector_env.py`` checks it). The one difference: the single camera takes ``atan2``
and ``asin`` from :mod:`math`, these arrays from numpy, which can differ in the last bit of an
angle; the float32 observations built from them come out the same.

Layout: per-obstacle arrays are ``(n_max, num_envs)`` and per-slot arrays ``(n_slots, num_envs)``,
so that reductions over obstacles or slots run along the long axis; obstacle counts differ between
sub-envs, so the obstacle arrays are padded to the largest count with entries far out of range
(masked out of the clearance); path tables are padded to the longest path
(:class:`~vision_avoid_env.paths.PathTableBatch`).
"""

from __future__ import annotations

from collections.abc import Mapping

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .camera import FRAMES_PER_DRAW, draw_frame_uniforms, los_angles, measure, visibility
from .config import EnvConfig
from .dropout import markov_step, periodic_phase
from .env import _REWARD_TERMS, VisionAvoidEnv
from .paths import PathTableBatch
from .unicycle import arc_step_batch, wrap_angle_in_place

#: Where padding obstacles sit (m): far beyond any sensor range, so never seen.
_FAR = 1.0e9
#: Info keys of a step (dict-of-arrays, each with its ``_key`` mask); ``rewards`` holds one array
#: per reward term.
STEP_INFO_KEYS = ("is_success", "collision", "cost", "clearance", "cross_track_error", "progress")
#: Extra info keys of a sub-env's reset (object arrays, masked to the sub-envs that reset).
RESET_INFO_KEYS = ("path", "scenario", "oversize")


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
    the last (as :class:`gymnasium.vector.SyncVectorEnv` does). ``max_episode_steps`` truncates like
    ``gym.make``'s ``TimeLimit`` wrapper.

    ## Info

    Gymnasium's dict of arrays, each key with a boolean ``_key`` mask: every step
    ``is_success``, ``collision``, ``cost``, ``clearance``, ``cross_track_error``, ``progress``,
    ``time`` and ``rewards`` (a dict of per-term arrays) for every sub-env; ``path`` (the
    :class:`~vision_avoid_env.paths.Path`), ``scenario`` and ``oversize`` (object arrays) for the
    sub-envs that reset in this call. ``info["privileged"]`` of the single env (per-obstacle ground
    truth) is not built, to keep the step lean: privileged (oracle) agents and evaluation of
    per-obstacle truth use :class:`~vision_avoid_env.env.VisionAvoidEnv`; ``paths`` holds each
    sub-env's current prescribed path.

    ## Arguments

    ``gym.make_vec("VisionAvoid-v0", num_envs=N, config=None, **overrides)`` (or this class):
    ``config`` and ``overrides`` as for the single env; ``max_episode_steps`` (``gym.make_vec``
    passes the registered one); ``autoreset_mode``. Rendering is not supported (render a single
    env).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | Mapping | None = None,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **overrides,
    ):
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("VisionAvoidVectorEnv does not render: render a VisionAvoidEnv")
        modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
        mode = next((m for m in modes if autoreset_mode in (m, m.value)), None)
        if mode is None:
            raise ValueError(
                f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {autoreset_mode!r}"
            )
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be positive, got {max_episode_steps!r}")
        # The template: every reset of a sub-env runs through it (the single env's own code).
        self._template = VisionAvoidEnv(config, **overrides)
        self.config = cfg = self._template.config
        self.num_envs = n = int(num_envs)
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = mode
        self.render_mode = None
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.single_observation_space = self._template.observation_space
        self.single_action_space = self._template.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)

        cam, task = self._template.camera, cfg.task
        self.dt = cfg.dt
        self._camera = cam
        self._dropout = cam.dropout
        self._dropout_kind = cfg.camera.dropout.kind
        self._n_slots = cam.n_slots
        self._preview_distances = np.array(self._template._preview_distances)
        self._obs_low = self._template._obs_low
        self._obs_high = self._template._obs_high
        self._obs_split = self._template._obs_split
        self._w = cfg.reward
        self._robot_radius, self._safety = cfg.robot.radius, task.safety_distance
        self._goal_tol2, self._corridor = task.goal_tolerance**2, task.corridor

        self._rngs: list[np.random.Generator | None] = [None] * n
        self.paths: list = [None] * n
        self._tables = PathTableBatch(n)
        for name in ("x", "y", "psi", "v", "r", "t", "s", "cross", "heading", "time_limit"):
            setattr(self, f"_{name}", np.zeros(n))
        self._goal_x, self._goal_y = np.zeros(n), np.zeros(n)
        self._steps = np.zeros(n, dtype=np.int64)
        self._n_obstacles = np.zeros(n, dtype=np.intp)
        self._n_max = -1
        self._resize_obstacles(max(cfg.scenario.n_obstacles_max, 2))
        s = self._n_slots
        self._slot_obstacle = np.full((s, n), -1, dtype=np.intp)
        self._last_seen, self._bound_at = np.zeros((s, n)), np.zeros((s, n))
        self._now = np.zeros(n)
        self._n_bound = np.zeros(n, dtype=np.intp)
        self._cols = np.arange(n)
        self._autoreset = np.zeros(n, dtype=bool)
        self._has_reset = False

    # ------------------------------------------------------------------ storage
    def _resize_obstacles(self, n_max: int) -> None:
        """Pad the per-obstacle arrays to ``n_max`` obstacles (growing only)."""
        if n_max <= self._n_max:
            return
        n, old = self.num_envs, self._n_max

        def grow(name, fill, dtype=float, trailing=()):
            new = np.full((n_max, *trailing, n) if trailing else (n_max, n), fill, dtype=dtype)
            if old > 0:
                new[:old] = getattr(self, name)
            setattr(self, name, new)

        grow("_cx", _FAR)
        grow("_cy", _FAR)
        grow("_radii", 1.0)
        grow("_valid", False, bool)
        grow("_obstacle_slot", -1, np.intp)
        grow("_phase", 0, np.int64)
        grow("_lost", False, bool)
        # Camera random numbers: (num_envs, frames, 3, n_max), padded obstacles get zeros.
        block = np.zeros((n, FRAMES_PER_DRAW, 3, n_max))
        if old > 0:
            block[..., :old] = self._block
        self._block = block
        if old <= 0:
            self._row = np.full(n, FRAMES_PER_DRAW, dtype=np.intp)
        self._n_max = n_max

    def _load(self, i: int) -> None:
        """Copy the template env's state, just after its reset, into sub-env ``i``."""
        env, cam = self._template, self._template.camera
        n = env._radii.shape[0]
        self._resize_obstacles(n)
        self.paths[i] = env._path
        self._tables.set(i, env._path, env._table)
        self._x[i], self._y[i], self._psi[i] = env._x, env._y, env._psi
        self._v[i] = self._r[i] = self._t[i] = 0.0
        self._steps[i] = 0
        self._s[i], self._cross[i], self._heading[i] = env._s, env._cross, env._heading
        self._time_limit[i] = env._time_limit
        self._goal_x[i], self._goal_y[i] = env._goal
        self._n_obstacles[i] = n
        for name, values, pad in (
            ("_cx", env._centres[:, 0], _FAR),
            ("_cy", env._centres[:, 1], _FAR),
            ("_radii", env._radii, 1.0),
        ):
            column = getattr(self, name)[:, i]
            column[:n], column[n:] = values, pad
        self._valid[:, i] = np.arange(self._n_max) < n
        self._block[i] = 0.0
        self._block[i, :, :, :n] = cam._block
        self._row[i] = cam._row
        if self._dropout_kind == "periodic":
            d = self._dropout
            self._phase[:, i] = 0
            self._phase[:n, i] = periodic_phase(d._offset, d._k, d.frames_per_period)
        elif self._dropout_kind == "markov":
            self._lost[:n, i], self._lost[n:, i] = self._dropout._lost, False
        slots = cam.slots
        self._now[i] = slots._now
        self._slot_obstacle[:, i] = slots._slot_obstacle
        self._last_seen[:, i] = slots._last_seen
        self._bound_at[:, i] = slots._bound_at
        self._n_bound[i] = slots._n_bound
        self._obstacle_slot[:, i] = -1
        self._obstacle_slot[:n, i] = slots._obstacle_slot

    def _reset_one(self, i: int, seed=None, options=None):
        """Reset sub-env ``i`` through the template env; returns its observation and info."""
        env = self._template
        if seed is not None or self._rngs[i] is None:
            self._rngs[i] = seeding.np_random(seed)[0]
        env.np_random = self._rngs[i]
        obs, info = env.reset(options=options)
        self._load(i)
        return obs, info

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
        if seed is not None:
            super().reset(seed=seeds[0])
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        if not self._has_reset and not mask.all():
            raise ValueError("the first reset must reset every sub-env (no reset_mask)")
        obs = _copy_obs(self._last_obs) if self._has_reset else self._empty_obs()
        infos = {}
        for i in np.flatnonzero(mask):
            single_obs, info = self._reset_one(int(i), seeds[i], options or None)
            self._put_obs(obs, i, single_obs)
            infos = self._add_info(infos, _lean_info(info), int(i))
        self._autoreset[mask] = False
        self._has_reset = True
        self._last_obs = obs
        return obs, infos

    def step(self, actions):
        """Step every sub-env (``NEXT_STEP``: those that ended last step reset instead)."""
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError("actions must be finite")
        resetting = (
            self._autoreset.copy() if self.autoreset_mode is AutoresetMode.NEXT_STEP else None
        )
        np.minimum(a, 1.0, out=a)  # clipped to [-1, 1] (np.clip costs more per call)
        np.maximum(a, -1.0, out=a)
        s_old = self._s.copy()
        self._advance(a, resetting)
        obs, rewards, terms, clearance, collision, success, cost = self._evaluate(s_old)
        terminated = collision | success
        truncated = ~terminated & (
            (self._t >= self._time_limit - 1e-9) | (np.abs(self._cross) > self._corridor)
        )
        if self.max_episode_steps is not None:
            truncated |= self._steps >= self.max_episode_steps
        infos = {
            "is_success": success,
            "collision": collision,
            "cost": cost,
            "clearance": clearance,
            "cross_track_error": self._cross.copy(),
            "progress": self._s / self._tables.length,
            "time": self._t.copy(),
            "rewards": terms,
        }
        everyone = np.ones(self.num_envs, dtype=bool)  # every sub-env has every step key
        for key in (*STEP_INFO_KEYS, "time", "rewards"):
            infos[f"_{key}"] = everyone.copy()
        for key in _REWARD_TERMS:
            terms[f"_{key}"] = everyone.copy()
        done = terminated | truncated
        if resetting is not None:
            if resetting.any():
                for i in np.flatnonzero(resetting):
                    single_obs, info = self._reset_one(int(i))
                    self._put_obs(obs, i, single_obs)
                    infos = self._overwrite_info(infos, _lean_info(info), int(i))
                rewards[resetting] = 0.0
                terminated[resetting] = truncated[resetting] = False
                done[resetting] = False
            self._autoreset = done
        elif done.any():  # SAME_STEP
            final_obs = np.full(self.num_envs, None, dtype=object)
            final_info = {}
            for i in np.flatnonzero(done):
                final_obs[i] = {k: v[i].copy() for k, v in obs.items()}
                final_info = self._add_info(final_info, _step_info(infos, i), int(i))
                single_obs, info = self._reset_one(int(i))
                self._put_obs(obs, i, single_obs)
                infos = self._overwrite_info(infos, _lean_info(info), int(i))
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        self._last_obs = obs  # returned as is: later resets copy before writing
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs):
        self._template.close()

    # ------------------------------------------------------------------ the batched step
    def _advance(self, a: np.ndarray, resetting) -> None:
        """Move every robot one step and take the camera frame (the state update)."""
        t = self._template
        dt = self.dt
        self._v = t._v_mid + a[:, 0] * t._v_half
        self._r = a[:, 1] * t._r_max
        x, y, psi = arc_step_batch(self._x, self._y, self._psi, self._v, self._r, dt)
        wrap_angle_in_place(psi)
        self._x, self._y, self._psi = x, y, psi
        self._t += dt
        self._steps += 1
        self._s, self._cross, self._heading = self._tables.track(x, y, self._s)
        self._frame(resetting)

    def _frame_uniforms(self, resetting) -> np.ndarray:
        """This frame's random numbers, shape (3, n_max, num_envs); refills used-up blocks."""
        used_up = self._row == FRAMES_PER_DRAW
        if resetting is not None:
            used_up &= ~resetting  # their reset draws a fresh block from the right stream
        cam = self._camera
        for i in np.flatnonzero(used_up):
            n = self._n_obstacles[i]
            self._block[i, :, :, :n] = draw_frame_uniforms(
                self._rngs[i], n, cam.noise_model, cam.noise_level
            )
            self._row[i] = 0
        row = np.minimum(self._row, FRAMES_PER_DRAW - 1)  # resetting sub-envs read a dummy row
        u = self._block[self._cols, row]  # (num_envs, 3, n_max)
        self._row += 1
        return np.ascontiguousarray(u.transpose(1, 2, 0))

    def _dropout_lost(self, u: np.ndarray) -> np.ndarray:
        """The drop-out models' ``lost`` per obstacle, advanced one frame (Eq. 33)."""
        d, kind = self._dropout, self._dropout_kind
        if kind == "periodic":  # PeriodicDropout's pattern, by phase (offset + frame) mod P
            lost = self._phase < d.lost_frames_per_period
            self._phase += 1
            self._phase[self._phase == d.frames_per_period] = 0
            return lost
        if kind == "bernoulli":
            return u < d.p
        if kind == "markov":
            self._lost = markov_step(self._lost, u, d.p_recover, d.p_lose)
            return self._lost
        return np.zeros_like(self._valid)

    def _frame(self, resetting) -> None:
        """The camera frame of every sub-env: angles, visibility, drop-outs, slots, per-slot table.

        Only the obstacles in range get angles and measurements (the single env computes them for
        every obstacle of a frame with one in range, for its privileged info; the values are the
        same element by element).
        """
        cam = self._camera
        zx, zy = self._cx - self._x, self._cy - self._y
        self._z = z = np.sqrt(zx * zx + zy * zy)  # the single env's operations (not np.hypot)
        near = np.flatnonzero(z <= cam.sensor_range)  # flat (obstacle, env) indices
        env = near % self.num_envs
        alpha, beta = np.zeros(z.shape), np.zeros(z.shape)  # 0 out of range (never detected)
        a_near, b_near, _ = los_angles(
            zx.flat[near],
            zy.flat[near],
            self._psi[env],
            self._radii.flat[near],
            cam.geometry,
            z.flat[near],
        )
        alpha.flat[near], beta.flat[near] = a_near, b_near
        detected, _, _ = visibility(
            zx, zy, z, beta, self._radii, cam.sensor_range, cam.fov, cam.occlusion
        )
        u = self._frame_uniforms(resetting)
        detected &= ~self._dropout_lost(u[2])
        self._update_slots(detected)
        # Measured angles of the obstacles in range (the single env's _slot_rows, element-wise).
        if cam.noise_model == "none":
            alpha_m, beta_m = alpha, beta
        else:
            alpha_m, beta_m = np.zeros(z.shape), np.zeros(z.shape)
            a, b = measure(a_near, b_near, u[0].flat[near], u[1].flat[near])
            alpha_m.flat[near], beta_m.flat[near] = a, b
        obs = self._slot_obstacle
        free = obs < 0
        index = self._flat_index(obs)
        seen = detected.take(index) & ~free
        self._slot_s = seen
        self._slot_alpha = np.where(seen, alpha_m.take(index), 0.0)
        self._slot_beta = np.where(seen, beta_m.take(index), 0.0)
        cap = cam.slots.max_time_since_seen
        since = np.minimum(self._now - self._last_seen, cap)
        self._slot_since = np.where(free, cap, since)
        self._slot_age = np.where(free, 0.0, self._now - self._bound_at)

    def _flat_index(self, obstacle: np.ndarray) -> np.ndarray:
        """Flat index into (n_max, num_envs) arrays of each slot's obstacle (0 for free slots)."""
        return np.maximum(obstacle, 0) * self.num_envs + self._cols

    def _update_slots(self, detected: np.ndarray) -> None:
        """:meth:`~vision_avoid_env.tracks.TrackSlots.update` for every sub-env at once."""
        obs = self._slot_obstacle
        self._now += self.dt
        now = self._now
        bound = obs >= 0
        seen = detected.take(self._flat_index(obs)) & bound
        self._last_seen = np.where(seen, now, self._last_seen)
        expired = bound & ~seen & (now - self._last_seen > self._camera.slots.release_after)
        if expired.any():
            slot, env = np.nonzero(expired)
            self._obstacle_slot[obs[slot, env], env] = -1
            obs[slot, env] = -1
            self._n_bound -= np.count_nonzero(expired, axis=0)
        new = detected & (self._obstacle_slot < 0)
        envs = np.flatnonzero(new.any(axis=0) & (self._n_bound < self._n_slots))
        if envs.size:
            # Lower obstacle index first, each takes the lowest free slot (TrackSlots' rule):
            # one pass per obstacle index, vectorised over the sub-envs that bind something.
            for o in range(self._n_max):
                e = envs[new[o, envs] & (self._n_bound[envs] < self._n_slots)]
                if not e.size:
                    continue
                slot = np.argmax(obs[:, e] < 0, axis=0)
                obs[slot, e] = o
                self._obstacle_slot[o, e] = slot
                self._last_seen[slot, e] = self._bound_at[slot, e] = now[e]
                self._n_bound[e] += 1

    def _evaluate(self, s_old: np.ndarray):
        """Observations, rewards and the step's outcomes from the new state."""
        gaps = np.where(self._valid, self._z - self._radii, np.inf)
        clearance = np.min(gaps, axis=0)
        collision = clearance < self._robot_radius
        cost = np.where(clearance < self._safety, 1.0, 0.0)
        gx, gy = self._goal_x - self._x, self._goal_y - self._y
        success = ~collision & (gx * gx + gy * gy <= self._goal_tol2)
        w, dt = self._w, self.dt
        terms = {
            "progress": w.progress * (self._s - s_old),
            "cross_track": -w.cross_track * np.abs(self._cross) * dt,
            "danger": -w.danger * cost * dt,
            "collision": np.where(collision, -w.collision, 0.0),
            "success": np.where(success, w.success, 0.0),
        }
        rewards = terms["progress"] + terms["cross_track"]
        for key in ("danger", "collision", "success"):
            rewards += terms[key]
        return self._observe(), rewards, terms, clearance, collision, success, cost

    def _observe(self) -> dict[str, np.ndarray]:
        """The batched observation, with the single env's values and clipping."""
        n, k = self.num_envs, self._n_slots
        buf = np.empty((n, self._obs_low.size), dtype=np.float32)
        a, b = self._obs_split
        camera = buf[:, :a].reshape(n, k, 5)
        for column, rows in enumerate(
            (self._slot_s, self._slot_alpha, self._slot_beta, self._slot_since, self._slot_age)
        ):
            camera[:, :, column] = rows.T
        psi = self._psi
        for column, values in enumerate((self._x, self._y, psi, self._v, self._r, self._cross)):
            buf[:, a + column] = values
        heading_error = psi - self._heading
        wrap_angle_in_place(heading_error)
        buf[:, b + 1] = heading_error
        buf[:, b + 2] = self._s / self._tables.length
        buf[:, b + 3 :] = self._tables.preview(
            self._x, self._y, np.cos(psi), np.sin(psi), self._s, self._preview_distances
        )
        np.minimum(buf, self._obs_high, out=buf)
        np.maximum(buf, self._obs_low, out=buf)
        return {"camera": buf[:, :a], "ego": buf[:, a:b], "path": buf[:, b:]}

    # ------------------------------------------------------------------ helpers
    def _empty_obs(self) -> dict[str, np.ndarray]:
        n, (a, b) = self.num_envs, self._obs_split
        buf = np.zeros((n, self._obs_low.size), dtype=np.float32)
        return {"camera": buf[:, :a], "ego": buf[:, a:b], "path": buf[:, b:]}

    @staticmethod
    def _put_obs(obs: dict, i: int, single: dict) -> None:
        for key, value in single.items():
            obs[key][i] = value

    def _overwrite_info(self, infos: dict, info: dict, i: int) -> dict:
        """Replace sub-env ``i``'s entries of a step's ``infos`` with its reset ``info``.

        What ``_add_info`` would do, for the keys known here: every step key (and its mask)
        is there already; the reset keys get object arrays (``_add_info``'s type for them).
        """
        for key in (*STEP_INFO_KEYS, "time"):
            infos[key][i] = info[key]
        rewards = infos["rewards"]
        for key, value in info["rewards"].items():
            rewards[key][i] = value
        for key in RESET_INFO_KEYS:
            if key not in infos:
                infos[key] = np.full(self.num_envs, None, dtype=object)
                infos[f"_{key}"] = np.zeros(self.num_envs, dtype=bool)
            infos[key][i] = info[key]
            infos[f"_{key}"][i] = True
        return infos


def _lean_info(info: dict) -> dict:
    """A single env's info without the privileged ground truth (see the class docstring)."""
    return {key: value for key, value in info.items() if key != "privileged"}


def _step_info(infos: dict, i: int) -> dict:
    """Sub-env ``i``'s step entries of a dict-of-arrays info, as a single env's info."""
    info = {key: infos[key][i].item() for key in (*STEP_INFO_KEYS, "time")}
    info["rewards"] = {key: infos["rewards"][key][i].item() for key in _REWARD_TERMS}
    return info


def _copy_obs(obs: dict) -> dict:
    """Fresh copies of batched observation arrays (one buffer, as the step makes)."""
    buf = np.concatenate([obs[key] for key in ("camera", "ego", "path")], axis=1)
    a = obs["camera"].shape[1]
    b = a + obs["ego"].shape[1]
    return {"camera": buf[:, :a], "ego": buf[:, a:b], "path": buf[:, b:]}
