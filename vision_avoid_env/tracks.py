"""Track slots: a fixed number of observation slots, each bound to one obstacle while it is tracked.

The camera reports measurements per slot, never per obstacle, so an agent can associate
measurements over time (and reset an estimator when a slot is reassigned) without being told which
obstacle is which.
"""

from __future__ import annotations

import numpy as np

#: Slack (s) when comparing accumulated frame times with a timeout.
_TIME_SLACK = 1e-9


class TrackSlots:
    """Fixed track slots, so an agent can associate measurements over time without obstacle ids.

    An obstacle gets the lowest free slot on the first frame it is detected (naturally visible and
    not dropped) and keeps it while bound; the slot is released when its obstacle has not been
    detected for more than ``timeout`` seconds, after which the obstacle can get a new slot. When
    all slots are busy a newly detected obstacle is not tracked (lower obstacle index first); it is
    bound on a later frame where it is detected and a slot is free.

    Per slot it reports ``time_since_seen`` (s; 0 on a frame where its obstacle is detected, the
    time since the last detection otherwise, ``max_time_since_seen`` for a free slot, always clipped
    to that cap) and ``track_age`` (s since the slot was bound; 0 on the binding frame and for free
    slots). Times are differences of the clock ``now`` (the sum of the frame periods since reset)
    and the time each slot's obstacle was last detected or bound.
    """

    def __init__(self, n_slots: int, timeout: float, max_time_since_seen: float = 10.0):
        if int(n_slots) != n_slots or n_slots < 1:
            raise ValueError(f"n_slots must be a positive integer, got {n_slots!r}")
        if not 0.0 <= timeout < max_time_since_seen:
            raise ValueError(
                f"track timeout must be in [0, max_time_since_seen = {max_time_since_seen}) s, "
                f"got {timeout!r}"
            )
        self.n_slots = int(n_slots)
        self.timeout = float(timeout)
        self.max_time_since_seen = float(max_time_since_seen)
        # 1 ns of slack: a sum of k frames of dt that equals the timeout in exact arithmetic
        # (20 x 0.05 s = 1.0000000000000002 s) must not release the slot a frame early.
        self.release_after = self.timeout + _TIME_SLACK
        # The slot table of a frame with every slot free: a constant, handed out as copies.
        self._all_free = np.full(self.n_slots, -1, dtype=np.intp)
        self.reset(0)

    def reset(self, n_obstacles: int) -> None:
        """Free every slot for an episode with ``n_obstacles`` obstacles."""
        # Python lists: a frame touches a handful of slots, where numpy calls would cost more.
        self._now = 0.0
        self._n_obstacles = n_obstacles
        self._slot_obstacle = [-1] * self.n_slots
        self._obstacle_slot = [-1] * n_obstacles
        self._last_seen = [0.0] * self.n_slots
        self._bound_at = [0.0] * self.n_slots
        self._n_bound = 0

    @property
    def time_since_seen(self) -> np.ndarray:
        """Seconds since each slot's obstacle was last detected (cap for free slots), fresh array."""
        return self.times()[0]

    @property
    def track_age(self) -> np.ndarray:
        """Seconds since each slot was bound (0 for free slots), fresh array."""
        return self.times()[1]

    @property
    def n_bound(self) -> int:
        """Number of slots bound to an obstacle."""
        return self._n_bound

    def slot_times(self, slot: int) -> tuple[float, float]:
        """``(time_since_seen, track_age)`` of one slot (s)."""
        if self._slot_obstacle[slot] < 0:
            return self.max_time_since_seen, 0.0
        since = self._now - self._last_seen[slot]
        if since > self.max_time_since_seen:
            since = self.max_time_since_seen
        return since, self._now - self._bound_at[slot]

    def times(self) -> np.ndarray:
        """``time_since_seen`` and ``track_age`` as the rows of a fresh (2, n_slots) array."""
        return np.array([self.slot_times(j) for j in range(self.n_slots)]).T.copy()

    def update(self, detected, dt: float, n_detected: int | None = None) -> np.ndarray:
        """Advance one frame of ``dt`` seconds given ``detected`` (bool per obstacle, an array or
        a list).

        ``n_detected`` (the number of True entries, when the caller knows it) saves a count.

        Returns
        -------
        slot_obstacle : ndarray of int, shape (n_slots,)
            Obstacle index bound to each slot, -1 for a free slot.
        """
        is_array = isinstance(detected, np.ndarray)
        if (detected.shape if is_array else (len(detected),)) != (self._n_obstacles,):
            raise ValueError(
                f"detected must have shape ({self._n_obstacles},), got {np.shape(detected)}"
            )
        seen = detected.tolist() if is_array else detected
        self._now += dt
        if n_detected is None:
            n_detected = sum(map(bool, seen))
        if not (n_detected or self._n_bound):
            return self._all_free.copy()
        now, obs = self._now, self._slot_obstacle
        for slot, obstacle in enumerate(obs):
            if obstacle < 0:
                continue
            if seen[obstacle]:
                self._last_seen[slot] = now
            elif now - self._last_seen[slot] > self.release_after:
                obs[slot] = self._obstacle_slot[obstacle] = -1
                self._n_bound -= 1
        if n_detected and self._n_bound < self.n_slots:
            for obstacle, is_seen in enumerate(seen):
                if is_seen and self._obstacle_slot[obstacle] < 0:
                    if self._n_bound == self.n_slots:
                        break  # no free slot: the remaining obstacles stay untracked
                    slot = obs.index(-1)  # the lowest free slot
                    obs[slot], self._obstacle_slot[obstacle] = obstacle, slot
                    self._last_seen[slot] = self._bound_at[slot] = now
                    self._n_bound += 1
        return np.array(obs, dtype=np.intp)
