"""One step of N episodes: the rules in order, each a loop over the episodes.

:func:`step_episodes` moves each robot (Eq. 3) and tracks its path (:func:`moves`), takes the
camera frame (:func:`camera_frames`: its numbers, Eq. 14, visibility, drop-outs Eq. 33, track
slots, the camera rows, the clearance), judges the step (:func:`judge`: reward terms,
termination, truncation) and writes the observation (:func:`observe`). :func:`reset_frames`
takes the first frame of episodes that were just loaded. Arrays are those of
:mod:`~vision_avoid_env.core.layout`, written in place; each rule reads one episode at a time,
``a[i, ...]`` for the episode ``i`` of its loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .camera import measure, true_frames, visibilities
from .dropout import advance_dropouts, initial_dropout
from .layout import (
    ALPHA,
    BETA,
    BOUND_AT,
    CAM,
    CLEARANCE,
    COLLISION,
    CORRIDOR,
    COST,
    CROSS,
    CX,
    CY,
    DROPOUT_KIND,
    DROPPED,
    DS,
    DT,
    FILLED,
    FRAMES_PER_DRAW,
    FRAMES_PER_PERIOD,
    GEN,
    GEOMETRY,
    GOAL_TOL2,
    GOAL_X,
    GOAL_Y,
    HALF_FOV,
    HEADING,
    LAST,
    LAST_SEEN,
    LENGTH,
    LOSS_FRACTION,
    LOST,
    LOST_FRAMES,
    MAX_STEPS,
    N_BOUND,
    N_OBSTACLES,
    N_SEGMENTS,
    NOISE,
    NOISE_SCALE,
    NOISE_SHIFT,
    NOW,
    OCCLUSION,
    P_LOSE,
    P_LOSS,
    P_RECOVER,
    PSI,
    R_COLLISION,
    R_CROSS_TRACK,
    R_DANGER,
    R_MAX,
    R_PROGRESS,
    R_SUCCESS,
    RADIUS,
    REASON,
    RELEASE_AFTER,
    REWARD,
    ROBOT_RADIUS,
    ROW,
    S_OLD,
    SAFETY,
    SENSOR_RANGE,
    STEPS,
    SUCCESS,
    TERMINATED,
    TIME_CAP,
    TIME_LIMIT,
    TRUNCATED,
    TX,
    V_HALF,
    V_MID,
    VISIBLE,
    W_COLLISION,
    W_CROSS_TRACK,
    W_DANGER,
    W_PROGRESS,
    W_SUCCESS,
    R,
    S,
    T,
    V,
    X,
    Y,
    Z,
)
from .noise import frame_uniforms
from .pcg64 import advance
from .procedural import SCENARIO, draw_scenario
from .quintic import chain_point
from .slots import slot_times, update_slots
from .tracking import fill, preview, project_window, track, write_table
from .unicycle import arc_step, wrap_angle


@njit(cache=True, inline="always")
def moves(episodes, actions, pf, pose, counts, table, segments, nodes) -> None:
    """Each episode ``i`` of ``episodes``: its action ``(speed, turn)`` (clipped to [-1, 1])
    mapped onto ``(v, r)``, Eq. (3) integrated over ``dt``, its path tracked (``S_OLD`` keeps the
    abscissa before the step)."""
    for i in episodes:
        a0 = min(max(actions[i, 0], -1.0), 1.0)
        a1 = min(max(actions[i, 1], -1.0), 1.0)
        pose[i, V] = v = pf[V_MID] + a0 * pf[V_HALF]
        pose[i, R] = r = a1 * pf[R_MAX]
        x, y, psi = arc_step(pose[i, X], pose[i, Y], pose[i, PSI], v, r, pf[DT])
        pose[i, X], pose[i, Y], pose[i, PSI] = x, y, wrap_angle(psi)
        pose[i, T] += pf[DT]
        counts[i, STEPS] += 1
        pose[i, S_OLD] = s_old = pose[i, S]
        missing = 0
        while missing >= 0:  # (a sample not computed yet: compute it, track again)
            s, cross, heading, missing = track(table, i, counts[i, LAST], pose[i, DS], x, y, s_old)
            if missing >= 0:
                fill(table, segments, nodes, counts, pose, i, missing)
        pose[i, S], pose[i, CROSS], pose[i, HEADING] = s, cross, heading


@njit(cache=True)
def start_block(i, streams, n) -> None:
    """Start episode ``i``'s next block of camera numbers: the camera stream continues from the
    generator, which skips the block's ``3 n K`` draws (:mod:`vision_avoid_env.core`)."""
    for k in range(streams.shape[2]):
        streams[i, CAM, k] = streams[i, GEN, k]
    advance(streams[i, GEN], 3 * n * FRAMES_PER_DRAW)


@njit(cache=True, inline="always")
def frame_numbers(episodes, n, counts, streams, cam, u, pf, pi) -> None:
    """The next frame's numbers of each episode ``i`` of ``episodes`` from its camera stream into
    ``u[i]`` (``cam`` scratch for the stream's words), the block started again when spent."""
    for i in episodes:
        if counts[i, ROW] == FRAMES_PER_DRAW:
            start_block(i, streams, n[i])
            counts[i, ROW] = 0
        counts[i, ROW] += 1
        for k in range(cam.shape[0]):  # (drawn from a scratch copy: no view of the batch's row)
            cam[k] = streams[i, CAM, k]
        frame_uniforms(cam, n[i], pi[NOISE], pf[NOISE_SCALE], pf[NOISE_SHIFT], u, i)
        for k in range(cam.shape[0]):
            streams[i, CAM, k] = cam[k]


@njit(cache=True, inline="always")
def camera_rows(episodes, truth, slot_obstacle, times, u, now, pf, pi, obs) -> None:
    """Each episode's ``[s, alpha, beta, time_since_seen, track_age]`` per slot into ``obs[i]``:
    a slot whose obstacle is detected reports its angles, measured with the frame's noise
    factors ``u[i, 0:2]`` when the camera is noisy."""
    cap = pf[TIME_CAP]
    for i in episodes:
        for slot in range(slot_obstacle.shape[1]):
            obstacle = slot_obstacle[i, slot]
            since, age = slot_times(
                obstacle, times[i, slot, LAST_SEEN], times[i, slot, BOUND_AT], now[i], cap
            )
            obs[i, 5 * slot + 3], obs[i, 5 * slot + 4] = since, age
            if obstacle >= 0 and truth[i, REASON, obstacle] == VISIBLE:
                alpha, beta = truth[i, ALPHA, obstacle], truth[i, BETA, obstacle]
                if pi[NOISE]:
                    alpha, beta = measure(alpha, beta, u[i, 0, obstacle], u[i, 1, obstacle])
                obs[i, 5 * slot], obs[i, 5 * slot + 1], obs[i, 5 * slot + 2] = 1.0, alpha, beta
            else:
                obs[i, 5 * slot] = obs[i, 5 * slot + 1] = obs[i, 5 * slot + 2] = 0.0


@njit(cache=True, inline="always")
def camera_frames(
    episodes, pf, pi, pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times,
    streams, truth, obs, outcome, u, cam,
):  # fmt: skip
    """One camera frame of each episode of ``episodes``: its numbers, truth, visibility,
    drop-outs (naturally visible but lost: ``DROPPED``), slots, the per-slot rows of ``obs`` and
    the clearance (``outcome[i, CLEARANCE]``: distance from the robot centre to the nearest
    obstacle surface, m, inf without any)."""
    n, now = counts[:, N_OBSTACLES], pose[:, NOW]
    frame_numbers(episodes, n, counts, streams, cam, u, pf, pi)
    true_frames(episodes, pose, n, obstacles, pi[GEOMETRY], pf[SENSOR_RANGE], truth)
    visibilities(episodes, pose, n, obstacles, pf[SENSOR_RANGE], pf[HALF_FOV], pi[OCCLUSION], truth)
    advance_dropouts(
        episodes, pi[DROPOUT_KIND], n, dropout, u, 2, pi[FRAMES_PER_PERIOD], pi[LOST_FRAMES],
        pf[P_LOSS], pf[P_RECOVER], pf[P_LOSE],
    )  # fmt: skip
    for i in episodes:
        clearance = math.inf
        for j in range(n[i]):
            if truth[i, REASON, j] == VISIBLE and dropout[i, j, LOST]:
                truth[i, REASON, j] = DROPPED
            gap = truth[i, Z, j] - obstacles[i, j, RADIUS]
            if gap < clearance:
                clearance = gap
        outcome[i, CLEARANCE] = clearance
        now[i] += pf[DT]
    update_slots(
        episodes, truth, n, now, pf[RELEASE_AFTER], slot_obstacle, obstacle_slot, times,
        counts[:, N_BOUND],
    )  # fmt: skip
    camera_rows(episodes, truth, slot_obstacle, times, u, now, pf, pi, obs)


@njit(cache=True, inline="always")
def judge(episodes, pose, counts, pf, pi, outcome, flags) -> None:
    """Reward terms, termination (collision, success) and truncation (time, corridor) of each
    episode's step (its clearance in ``outcome[i, CLEARANCE]``).

    Collision when the robot disc touches an obstacle (``clearance < radius``); cost 1 inside a
    danger zone ``L_i + d`` (``clearance < d``); success within the goal tolerance without a
    collision. Rewards: ``w_progress ds``, ``-w_cross_track |e| dt``, ``-w_danger cost dt``,
    ``-w_collision``, ``+w_success``. Truncation at the time limit or outside the corridor (unless
    terminated), and after ``pi[MAX_STEPS]`` steps when that is positive (as Gymnasium's
    ``TimeLimit``, terminated or not).
    """
    dt = pf[DT]
    for i in episodes:
        clearance = outcome[i, CLEARANCE]
        collision = clearance < pf[ROBOT_RADIUS]
        cost = 1.0 if clearance < pf[SAFETY] else 0.0
        gx, gy = pose[i, GOAL_X] - pose[i, X], pose[i, GOAL_Y] - pose[i, Y]
        success = not collision and gx * gx + gy * gy <= pf[GOAL_TOL2]
        progress = pf[W_PROGRESS] * (pose[i, S] - pose[i, S_OLD])
        cross_track = -pf[W_CROSS_TRACK] * abs(pose[i, CROSS]) * dt
        danger = -pf[W_DANGER] * cost * dt
        hit = -pf[W_COLLISION] if collision else 0.0
        goal = pf[W_SUCCESS] if success else 0.0
        outcome[i, R_PROGRESS], outcome[i, R_CROSS_TRACK] = progress, cross_track
        outcome[i, R_DANGER], outcome[i, R_COLLISION], outcome[i, R_SUCCESS] = danger, hit, goal
        outcome[i, REWARD] = progress + cross_track + danger + hit + goal
        outcome[i, COST] = cost
        terminated = collision or success
        flags[i, TERMINATED], flags[i, SUCCESS] = terminated, success
        flags[i, COLLISION] = collision
        steps = counts[i, STEPS]
        flags[i, TRUNCATED] = (
            not terminated
            and (pose[i, T] >= pose[i, TIME_LIMIT] - 1e-9 or abs(pose[i, CROSS]) > pf[CORRIDOR])
        ) or (pi[MAX_STEPS] > 0 and steps >= pi[MAX_STEPS])


@njit(cache=True, inline="always")
def observe(episodes, pose, counts, table, segments, nodes, distances, low, high, obs) -> None:
    """Each episode's observation after the camera rows (already in ``obs[i]``): ego, path
    part, then every entry clipped to the space's bounds (float32)."""
    a = obs.shape[1] - 8 - 2 * distances.shape[0]  # where the ego part starts
    for i in episodes:
        psi = pose[i, PSI]
        obs[i, a], obs[i, a + 1], obs[i, a + 2] = pose[i, X], pose[i, Y], psi
        obs[i, a + 3], obs[i, a + 4], obs[i, a + 5] = pose[i, V], pose[i, R], pose[i, CROSS]
        obs[i, a + 6] = wrap_angle(psi - pose[i, HEADING])
        obs[i, a + 7] = pose[i, S] / pose[i, LENGTH]
        missing, c, sn = 0, math.cos(psi), math.sin(psi)
        while missing >= 0:  # (as in moves)
            missing = preview(
                table, i, counts[i, LAST], pose[i, DS], pose[i, LENGTH], pose[i, X], pose[i, Y],
                c, sn, pose[i, S], distances, obs, a + 8,
            )  # fmt: skip
            if missing >= 0:
                fill(table, segments, nodes, counts, pose, i, missing)
        for k in range(obs.shape[1]):
            value = obs[i, k]
            if value > high[k]:
                obs[i, k] = high[k]
            if value < low[k]:
                obs[i, k] = low[k]


#: Rows of :func:`gather_outcomes`' float output after the outcome columns.
G_CROSS, G_TIME, G_PROGRESS = 8, 9, 10


@njit(cache=True)
def gather_outcomes(pose, outcome, flags, values, ends) -> int:
    """The last step's results of every episode as rows (one array per quantity, for the vector
    API): ``values`` (11, N) the outcome columns, then cross-track error, time and progress;
    ``ends`` (5, N) the flags, then ``done`` (terminated or truncated). Returns how many are done."""
    n = pose.shape[0]
    for k in range(outcome.shape[1]):  # (row by row: a fourth of the time of episode by episode)
        for i in range(n):
            values[k, i] = outcome[i, k]
    for i in range(n):
        values[G_CROSS, i] = pose[i, CROSS]
        values[G_TIME, i] = pose[i, T]
        values[G_PROGRESS, i] = pose[i, S] / pose[i, LENGTH]
    for k in range(flags.shape[1]):
        for i in range(n):
            ends[k, i] = flags[i, k]
    done = 0
    for i in range(n):
        ends[4, i] = ended = flags[i, TERMINATED] or flags[i, TRUNCATED]
        done += ended
    return done


@njit(cache=True)
def finite_actions(episodes, actions) -> bool:
    """Whether the action of every episode of ``episodes`` is finite (the others' are ignored)."""
    for i in episodes:
        if not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return False
    return True


@njit(cache=True)
def step_episodes(
    episodes, actions, pf, pi, distances, low, high, pose, counts, obstacles, dropout,
    obstacle_slot, slot_obstacle, times, table, segments, nodes, streams, truth, obs, outcome,
    flags, u, cam, values, ends,
) -> int:  # fmt: skip
    """Step every episode of ``episodes`` (int64): move (and track), frame, judge, observe; then
    :func:`gather_outcomes` of every episode into ``values`` and ``ends``, whose count of episodes
    done it returns. -1, changing nothing (drawing nothing), when an action of ``episodes`` is
    not finite.

    Each rule runs over the episodes in its own loop (the episode index ``i`` into the whole
    arrays): numba counts a reference for every array a call passes, which made a quarter of the
    step when the rules were calls inside one loop over episodes."""
    if not finite_actions(episodes, actions):
        return -1
    moves(episodes, actions, pf, pose, counts, table, segments, nodes)
    camera_frames(
        episodes, pf, pi, pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times,
        streams, truth, obs, outcome, u, cam,
    )  # fmt: skip
    judge(episodes, pose, counts, pf, pi, outcome, flags)
    observe(episodes, pose, counts, table, segments, nodes, distances, low, high, obs)
    return gather_outcomes(pose, outcome, flags, values, ends)


@njit(cache=True)
def reset_frames(
    episodes, pf, pi, distances, low, high, pose, counts, obstacles, dropout,
    obstacle_slot, slot_obstacle, times, table, segments, nodes, streams, truth, obs, outcome,
    flags, u, cam,
):  # fmt: skip
    """The first frame of each episode in ``episodes`` (just loaded, at rest): camera frame,
    clearance and cost, zero rewards, the observation."""
    camera_frames(
        episodes, pf, pi, pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times,
        streams, truth, obs, outcome, u, cam,
    )  # fmt: skip
    for i in episodes:
        clearance = outcome[i, CLEARANCE]
        for k in range(outcome.shape[1]):
            outcome[i, k] = 0.0
        outcome[i, CLEARANCE] = clearance
        outcome[i, COST] = 1.0 if clearance < pf[SAFETY] else 0.0
        for k in range(flags.shape[1]):
            flags[i, k] = False
    observe(episodes, pose, counts, table, segments, nodes, distances, low, high, obs)


@njit(cache=True)
def start_episode(
    i, x, y, psi, ds, length, centres, radii, start, lo, hi, time_limit, pf, pi, pose, counts,
    table, obstacles, dropout, obstacle_slot, slot_obstacle, times, truth, streams,
) -> bool:  # fmt: skip
    """Load episode ``i`` at rest on a tabulated path (samples ``x, y, psi`` of spacing ``ds``)
    from ``start`` ``(x, y, psi)``, its projection on the path found among the samples
    ``lo:hi`` (:func:`start_at` for the rest). False, changing nothing but the table's rows
    (drawing nothing), when the path cannot be tracked (two consecutive points coincide)."""
    if not write_table(x, y, psi, table[i]):
        return False
    size = x.shape[0]
    counts[i, N_SEGMENTS] = 0
    counts[i, FILLED] = max(counts[i, FILLED], size)
    s, cross, heading = project_window(x, y, psi, ds, length, start[0], start[1], lo, hi)
    start_at(
        i, start[0], start[1], start[2], s, cross, heading, x[size - 1], y[size - 1], ds, size,
        time_limit, centres, radii, pf, pi, pose, counts, obstacles, dropout, obstacle_slot,
        slot_obstacle, times, truth, streams,
    )  # fmt: skip
    return True


@njit(cache=True)
def start_at(
    i, x, y, psi, s, cross, heading, goal_x, goal_y, ds, size, time_limit, centres, radii, pf,
    pi, pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times, truth, streams,
) -> None:  # fmt: skip
    """Start episode ``i`` (its path in the table) at rest at ``(x, y, psi)``, projected at
    ``(s, cross, heading)``, with obstacles ``centres`` (n, 2) and ``radii``: clocks, slots and
    truth zeroed; then it draws, from its generator, the drop-out model's initial states and
    starts its first block of camera numbers."""
    n = radii.shape[0]
    p = pose[i]
    p[:] = 0.0
    p[X], p[Y], p[PSI] = x, y, psi
    p[S], p[CROSS], p[HEADING] = s, cross, heading
    p[TIME_LIMIT] = time_limit
    p[GOAL_X], p[GOAL_Y] = goal_x, goal_y
    p[LENGTH], p[DS] = (size - 1) * ds, ds
    c = counts[i]
    c[STEPS], c[N_OBSTACLES], c[LAST], c[ROW], c[N_BOUND] = 0, n, size - 2, 0, 0
    obstacles[i] = 0.0
    for j in range(n):
        obstacles[i, j, CX], obstacles[i, j, CY] = centres[j, 0], centres[j, 1]
        obstacles[i, j, RADIUS] = radii[j]
    dropout[i] = 0
    initial_dropout(
        pi[DROPOUT_KIND], streams[i, GEN], n, pi[FRAMES_PER_PERIOD], pf[LOSS_FRACTION], dropout[i]
    )
    start_block(i, streams, n)
    obstacle_slot[i] = -1
    slot_obstacle[i] = -1
    times[i] = 0.0
    truth[i] = 0.0


@njit(cache=True)
def start_procedural(
    episodes, first, gp, max_attempts, max_points, time_factor, speed, drawn_from, drawn, report,
    pf, pi, distances, low, high, pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle,
    times, table, segments, nodes, streams, truth, obs, outcome, flags, u, cam,
) -> int:  # fmt: skip
    """Draw a procedural scenario for each of ``episodes[first:]`` in turn from its generator
    (:func:`~vision_avoid_env.core.procedural.draw_scenario`, parameters ``gp``), load it and
    take the first frames (:func:`reset_frames`); returns how many were started.

    For the ``k``-th of ``episodes``, ``drawn_from[k]`` is its generator's state before the draw
    (the scenario's objects draw it again from there when read:
    :class:`~vision_avoid_env.scenarios.ScenarioDraw`) and ``drawn[k]`` its table's spacing and
    size and its obstacles' oversize flags as the bits of a number. The chain goes into the batch, its
    table is marked not computed (NaN: the samples the episode before wrote, those before
    ``FILLED``): the samples are computed as the robot reads them
    (:mod:`~vision_avoid_env.core.tracking`); the start and the goal are the chain's points
    (:func:`~vision_avoid_env.core.quintic.chain_point`, the same as those samples); the time
    limit is ``time_factor length / speed``. The loop stops before an episode whose scenario
    does not fit the batch's arrays (its generator put back, ``report`` its table size, segment
    and obstacle counts: the caller grows the arrays and starts the rest); -1 when an episode
    drew no scenario (``report``: the outcome, the refusal counts, the longest path)."""
    end = episodes.shape[0]
    for k in range(first, episodes.shape[0]):
        i = episodes[k]
        drawn_from[k] = streams[i, GEN]
        found, seg, nod, ds, size, centres, radii, big, refused, longest = draw_scenario(
            streams[i, GEN], gp, max_attempts, max_points
        )
        if found != SCENARIO:
            report[0], report[1:4], report[4] = found, refused, longest
            return -1
        m, n = seg.shape[0], radii.shape[0]
        if size > table.shape[1] or m > segments.shape[1] or n > obstacles.shape[1]:
            streams[i, GEN] = drawn_from[k]
            report[0], report[1], report[2] = size, m, n
            end = k
            break
        bits = 0
        for j in range(n):
            if big[j]:
                bits |= 1 << j
        drawn[k, 0], drawn[k, 1], drawn[k, 2] = ds, size, bits
        segments[i, :m], nodes[i, :m] = seg, nod
        counts[i, N_SEGMENTS] = m
        table[i, : counts[i, FILLED], TX] = np.nan  # (the samples from FILLED on are NaN)
        counts[i, FILLED] = 0
        x, y, psi = chain_point(segments, nodes, i, m, 0.0)
        goal_x, goal_y, _ = chain_point(segments, nodes, i, m, (size - 1) * ds)
        start_at(
            i, x, y, psi, 0.0, 0.0, psi, goal_x, goal_y, ds, size,
            time_factor * (size - 1) * ds / speed, centres, radii, pf, pi, pose, counts, obstacles,
            dropout, obstacle_slot, slot_obstacle, times, truth, streams,
        )  # fmt: skip
    reset_frames(
        episodes[first:end], pf, pi, distances, low, high, pose, counts, obstacles, dropout,
        obstacle_slot, slot_obstacle, times, table, segments, nodes, streams, truth, obs, outcome,
        flags, u, cam,
    )  # fmt: skip
    return end - first
