"""Track slots: binding, persistence through drop-outs, release, reassignment, exhaustion."""

from __future__ import annotations

import numpy as np
import pytest

from vision_avoid_env.config import ConfigError, make_config
from vision_avoid_env.core.layout import OUT_OF_RANGE, REASON, VISIBLE
from vision_avoid_env.core.slots import TIME_SLACK, slot_times, update_slots


class TrackSlots:
    """One episode's slots driven through the core's kernels (the env's slot clock and times)."""

    def __init__(self, n_slots, timeout, max_time_since_seen=10.0):
        self.n_slots, self.cap = n_slots, max_time_since_seen
        self.release_after = timeout + TIME_SLACK

    def reset(self, n):
        self.n, self.now, self.n_bound = n, 0.0, 0
        self.slot_obstacle = np.full((1, self.n_slots), -1, dtype=np.int64)  # (one episode)
        self.obstacle_slot = np.full((1, n), -1, dtype=np.int64)
        self.times = np.zeros((1, self.n_slots, 2))

    def update(self, detected, dt):
        truth = np.zeros((1, 4, self.n))
        truth[0, REASON] = np.where(detected, VISIBLE, OUT_OF_RANGE)
        self.now += dt
        n_bound = np.array([self.n_bound])
        update_slots(
            np.zeros(1, dtype=np.int64), truth, np.array([self.n]), np.array([self.now]),
            self.release_after, self.slot_obstacle, self.obstacle_slot, self.times, n_bound,
        )  # fmt: skip
        self.n_bound = int(n_bound[0])
        return self.slot_obstacle[0].copy()

    def _times(self, column):
        times = self.times[0]
        return np.array(
            [
                slot_times(self.slot_obstacle[0, j], *times[j], self.now, self.cap)[column]
                for j in range(self.n_slots)
            ]
        )

    time_since_seen = property(lambda self: self._times(0))
    track_age = property(lambda self: self._times(1))


# ---------------------------------------------------------------------------------------------
# Track slots


def _detect(n, *which):
    d = np.zeros(n, bool)
    d[list(which)] = True
    return d


def test_slots_bind_lowest_free_and_persist():
    dt = 0.05
    slots = TrackSlots(3, timeout=1.0, max_time_since_seen=10.0)
    slots.reset(4)
    np.testing.assert_array_equal(slots.update(_detect(4), dt), [-1, -1, -1])
    np.testing.assert_array_equal(slots.time_since_seen, [10.0, 10.0, 10.0])
    np.testing.assert_array_equal(slots.update(_detect(4, 2), dt), [2, -1, -1])
    np.testing.assert_array_equal(slots.update(_detect(4, 0, 2), dt), [2, 0, -1])
    np.testing.assert_allclose(slots.track_age, [dt, 0.0, 0.0])
    # obstacle 2 drops out for 10 frames (0.5 s < timeout): keeps slot 0, times grow
    for k in range(1, 11):
        obs = slots.update(_detect(4, 0), dt)
        np.testing.assert_array_equal(obs, [2, 0, -1])
        np.testing.assert_allclose(slots.time_since_seen, [k * dt, 0.0, 10.0])
        np.testing.assert_allclose(slots.track_age, [(k + 1) * dt, k * dt, 0.0])
    slots.update(_detect(4, 0, 2), dt)
    np.testing.assert_allclose(slots.time_since_seen, [0.0, 0.0, 10.0])


def test_slots_release_after_timeout_and_rebind():
    dt, timeout = 0.05, 1.0
    slots = TrackSlots(2, timeout=timeout)
    slots.reset(2)
    slots.update(_detect(2, 1), dt)  # obstacle 1 -> slot 0
    for _ in range(20):  # 20 frames unseen = 1.0 s: not more than the timeout yet
        np.testing.assert_array_equal(slots.update(_detect(2), dt), [1, -1])
    np.testing.assert_allclose(slots.time_since_seen[0], 1.0)
    np.testing.assert_array_equal(slots.update(_detect(2), dt), [-1, -1])  # 1.05 s: released
    np.testing.assert_array_equal(slots.time_since_seen, [10.0, 10.0])
    np.testing.assert_array_equal(slots.track_age, [0.0, 0.0])
    slots.update(_detect(2, 0), dt)  # obstacle 0 -> slot 0
    for _ in range(3):
        slots.update(_detect(2, 0), dt)
    np.testing.assert_array_equal(slots.update(_detect(2, 0, 1), dt), [0, 1])
    np.testing.assert_allclose(slots.track_age, [4 * dt, 0.0])  # re-bound: age starts over


def test_slots_exhaustion():
    dt = 0.1
    slots = TrackSlots(2, timeout=0.25)
    slots.reset(3)
    # all three detected at once: the two lowest-index obstacles get the slots
    np.testing.assert_array_equal(slots.update(_detect(3, 0, 1, 2), dt), [0, 1])
    # obstacle 0 disappears; slot 0 is released after > 0.25 s, and obstacle 2 takes it that frame
    np.testing.assert_array_equal(slots.update(_detect(3, 1, 2), dt), [0, 1])
    np.testing.assert_array_equal(slots.update(_detect(3, 1, 2), dt), [0, 1])
    np.testing.assert_array_equal(slots.update(_detect(3, 1, 2), dt), [2, 1])
    np.testing.assert_allclose(slots.track_age, [0.0, 0.3])
    np.testing.assert_allclose(slots.time_since_seen, [0.0, 0.0])


def test_slots_validation():
    with pytest.raises(ConfigError, match="track_timeout"):
        make_config(camera={"track_timeout": 10.0, "max_time_since_seen": 10.0})
    with pytest.raises(ConfigError, match="n_slots"):
        make_config(camera={"n_slots": 0})
