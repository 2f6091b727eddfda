"""Track slots: a fixed number of observation slots, each bound to one obstacle while it is tracked.

An obstacle gets the lowest free slot on the first frame it is detected (naturally visible and not
dropped) and keeps it while bound; the slot is released when its obstacle has not been detected
for more than the track timeout, after which the obstacle can get a new slot. When all slots are
busy a newly detected obstacle is not tracked (lower obstacle index first); it is bound on a later
frame where it is detected and a slot is free.

Per slot the observation reports ``time_since_seen`` (s; 0 on a frame where its obstacle is
detected, the time since the last detection otherwise, the cap for a free slot, always clipped to
the cap) and ``track_age`` (s since the slot was bound; 0 on the binding frame and for free
slots): differences of the slot clock ``now`` (the sum of the frame periods since reset) and the
times each slot's obstacle was last detected or bound.
"""

from __future__ import annotations

from numba import njit

from .layout import BOUND_AT, LAST_SEEN, REASON, VISIBLE

#: Slack (s) when comparing accumulated frame times with a timeout: a sum of k frames of dt that
#: equals the timeout in exact arithmetic (20 x 0.05 s = 1.0000000000000002 s) must not release
#: the slot a frame early.
TIME_SLACK = 1e-9


@njit(cache=True, inline="always")
def update_slots(
    episodes, truth, n, now, release_after, slot_obstacle, obstacle_slot, times, n_bound
):
    """Advance the slots of each episode ``i`` of ``episodes`` one frame at its clock ``now[i]``
    given the frame's reasons of its ``n[i]`` obstacles (detected: ``VISIBLE``); ``n_bound[i]``
    counts its bound slots."""
    n_slots = slot_obstacle.shape[1]
    for i in episodes:
        bound = n_bound[i]
        for slot in range(n_slots):
            obstacle = slot_obstacle[i, slot]
            if obstacle < 0:
                continue
            if truth[i, REASON, obstacle] == VISIBLE:
                times[i, slot, LAST_SEEN] = now[i]
            elif now[i] - times[i, slot, LAST_SEEN] > release_after:
                slot_obstacle[i, slot] = -1
                obstacle_slot[i, obstacle] = -1
                bound -= 1
        for obstacle in range(n[i]):
            if bound == n_slots:
                break  # no free slot: the remaining obstacles stay untracked
            if truth[i, REASON, obstacle] == VISIBLE and obstacle_slot[i, obstacle] < 0:
                slot = 0
                while slot_obstacle[i, slot] >= 0:  # the lowest free slot
                    slot += 1
                slot_obstacle[i, slot] = obstacle
                obstacle_slot[i, obstacle] = slot
                times[i, slot, LAST_SEEN] = times[i, slot, BOUND_AT] = now[i]
                bound += 1
        n_bound[i] = bound


@njit(cache=True, inline="always")
def slot_times(obstacle, last_seen, bound_at, now, cap):
    """``(time_since_seen, track_age)`` of a slot bound to ``obstacle`` (-1: free) since
    ``bound_at``, its obstacle last detected at ``last_seen`` (s, slot clock)."""
    if obstacle < 0:
        return cap, 0.0
    since = now - last_seen
    if since > cap:
        since = cap
    return since, now - bound_at
