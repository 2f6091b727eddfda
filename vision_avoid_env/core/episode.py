"""One step of N episodes: the loop over episodes outside, the rules in order inside.

:func:`step_episodes` moves each robot (Eq. 3), tracks its path, takes the camera frame
(:func:`camera_frame`: Eq. 14, visibility, drop-outs Eq. 33, track slots), judges the step
(:func:`judge`: reward terms, termination, truncation) and writes the observation
(:func:`observe`). :func:`reset_frames` takes the first frame of episodes that were just loaded.
Arrays are those of :mod:`~vision_avoid_env.core.layout`, written in place.
"""

from __future__ import annotations

import math

from numba import njit

from .camera import measure, true_frame, visibility
from .dropout import advance_dropout, initial_dropout
from .layout import (
    ALPHA,
    BETA,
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
    LENGTH,
    LOSS_FRACTION,
    LOST,
    LOST_FRAMES,
    MAX_STEPS,
    N_BOUND,
    N_OBSTACLES,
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
    SAFETY,
    SENSOR_RANGE,
    STEPS,
    SUCCESS,
    TERMINATED,
    TIME_CAP,
    TIME_LIMIT,
    TRUNCATED,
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
from .slots import slot_times, update_slots
from .tracking import preview, project_window, track, write_table
from .unicycle import arc_step, wrap_angle


@njit(cache=True)
def move(pose, speed, turn, pf) -> None:
    """Map the action ``(speed, turn)`` (clipped to [-1, 1]) onto ``(v, r)`` and integrate
    Eq. (3) over ``dt``."""
    a0 = min(max(speed, -1.0), 1.0)
    a1 = min(max(turn, -1.0), 1.0)
    pose[V] = v = pf[V_MID] + a0 * pf[V_HALF]
    pose[R] = r = a1 * pf[R_MAX]
    x, y, psi = arc_step(pose[X], pose[Y], pose[PSI], v, r, pf[DT])
    pose[X], pose[Y], pose[PSI] = x, y, wrap_angle(psi)
    pose[T] += pf[DT]


@njit(cache=True)
def camera_frame(
    pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times, u, pf, pi, truth, rows
):
    """One camera frame of one episode: truth, visibility, drop-outs, slots, the per-slot rows.

    ``u`` is the frame's (3, n_max) random numbers: noise factors of alpha and beta, drop-out
    uniforms. ``rows`` receives ``[s, alpha, beta, time_since_seen, track_age]`` per slot.
    """
    n = counts[N_OBSTACLES]
    x, y = pose[X], pose[Y]
    true_frame(x, y, pose[PSI], obstacles, n, pi[GEOMETRY], truth)
    visibility(x, y, obstacles, n, pf[SENSOR_RANGE], pf[HALF_FOV], pi[OCCLUSION], truth)
    advance_dropout(
        pi[DROPOUT_KIND], dropout, u, 2, n, pi[FRAMES_PER_PERIOD], pi[LOST_FRAMES],
        pf[P_LOSS], pf[P_RECOVER], pf[P_LOSE],
    )  # fmt: skip
    for j in range(n):
        if truth[REASON, j] == VISIBLE and dropout[j, LOST]:
            truth[REASON, j] = DROPPED
    pose[NOW] += pf[DT]
    now, cap = pose[NOW], pf[TIME_CAP]
    counts[N_BOUND] = update_slots(
        truth, n, now, pf[RELEASE_AFTER], slot_obstacle, obstacle_slot, times, counts[N_BOUND]
    )
    for slot in range(slot_obstacle.shape[0]):
        obstacle = slot_obstacle[slot]
        since, age = slot_times(slot_obstacle, times, slot, now, cap)
        rows[5 * slot + 3], rows[5 * slot + 4] = since, age
        if obstacle >= 0 and truth[REASON, obstacle] == VISIBLE:
            alpha, beta = truth[ALPHA, obstacle], truth[BETA, obstacle]
            if pi[NOISE]:
                alpha, beta = measure(alpha, beta, u[0, obstacle], u[1, obstacle])
            rows[5 * slot], rows[5 * slot + 1], rows[5 * slot + 2] = 1.0, alpha, beta
        else:
            rows[5 * slot] = rows[5 * slot + 1] = rows[5 * slot + 2] = 0.0


@njit(cache=True)
def clearance_of(obstacles, truth, n) -> float:
    """Distance from the robot centre to the nearest obstacle surface (m), inf without any."""
    clearance = math.inf
    for j in range(n):
        gap = truth[Z, j] - obstacles[j, RADIUS]
        if gap < clearance:
            clearance = gap
    return clearance


@njit(cache=True)
def judge(pose, steps, s_old, clearance, pf, pi, outcome, flags) -> None:
    """Reward terms, termination (collision, success) and truncation (time, corridor) of a step.

    Collision when the robot disc touches an obstacle (``clearance < radius``); cost 1 inside a
    danger zone ``L_i + d`` (``clearance < d``); success within the goal tolerance without a
    collision. Rewards: ``w_progress ds``, ``-w_cross_track |e| dt``, ``-w_danger cost dt``,
    ``-w_collision``, ``+w_success``. Truncation at the time limit or outside the corridor (unless
    terminated), and after ``pi[MAX_STEPS]`` steps when that is positive (as Gymnasium's
    ``TimeLimit``, terminated or not).
    """
    dt = pf[DT]
    collision = clearance < pf[ROBOT_RADIUS]
    cost = 1.0 if clearance < pf[SAFETY] else 0.0
    gx, gy = pose[GOAL_X] - pose[X], pose[GOAL_Y] - pose[Y]
    success = not collision and gx * gx + gy * gy <= pf[GOAL_TOL2]
    progress = pf[W_PROGRESS] * (pose[S] - s_old)
    cross_track = -pf[W_CROSS_TRACK] * abs(pose[CROSS]) * dt
    danger = -pf[W_DANGER] * cost * dt
    hit = -pf[W_COLLISION] if collision else 0.0
    goal = pf[W_SUCCESS] if success else 0.0
    outcome[R_PROGRESS], outcome[R_CROSS_TRACK], outcome[R_DANGER] = progress, cross_track, danger
    outcome[R_COLLISION], outcome[R_SUCCESS] = hit, goal
    outcome[REWARD] = progress + cross_track + danger + hit + goal
    outcome[CLEARANCE], outcome[COST] = clearance, cost
    terminated = collision or success
    flags[TERMINATED], flags[SUCCESS], flags[COLLISION] = terminated, success, collision
    flags[TRUNCATED] = (
        not terminated and (pose[T] >= pose[TIME_LIMIT] - 1e-9 or abs(pose[CROSS]) > pf[CORRIDOR])
    ) or (pi[MAX_STEPS] > 0 and steps >= pi[MAX_STEPS])


@njit(cache=True)
def observe(pose, counts, table, distances, low, high, obs) -> None:
    """The observation after the camera rows (already in ``obs``): ego, path part, then every
    entry clipped to the space's bounds (float32)."""
    a = obs.shape[0] - 8 - 2 * distances.shape[0]  # where the ego part starts
    psi = pose[PSI]
    obs[a], obs[a + 1], obs[a + 2], obs[a + 3], obs[a + 4] = pose[X], pose[Y], psi, pose[V], pose[R]
    obs[a + 5] = pose[CROSS]
    obs[a + 6] = wrap_angle(psi - pose[HEADING])
    obs[a + 7] = pose[S] / pose[LENGTH]
    preview(
        table, counts[LAST], pose[DS], pose[LENGTH], pose[X], pose[Y],
        math.cos(psi), math.sin(psi), pose[S], distances, obs, a + 8,
    )  # fmt: skip
    for k in range(obs.shape[0]):
        value = obs[k]
        if value > high[k]:
            obs[k] = high[k]
        if value < low[k]:
            obs[k] = low[k]


@njit(cache=True)
def start_block(streams, n) -> None:
    """Start an episode's next block of camera numbers: the camera stream continues from the
    generator, which skips the block's ``3 n K`` draws (:mod:`vision_avoid_env.core`)."""
    streams[CAM, :] = streams[GEN, :]
    advance(streams[GEN], 3 * n * FRAMES_PER_DRAW)


@njit(cache=True)
def frame_of(
    pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times, streams, truth, obs,
    u, pf, pi,
):  # fmt: skip
    """One episode's camera frame (the arguments are its rows) with the next numbers of its
    camera stream (``u`` (3, n_max) scratch); returns the clearance (m)."""
    n = counts[N_OBSTACLES]
    if counts[ROW] == FRAMES_PER_DRAW:
        start_block(streams, n)
        counts[ROW] = 0
    counts[ROW] += 1
    frame_uniforms(streams[CAM], n, pi[NOISE], pf[NOISE_SCALE], pf[NOISE_SHIFT], u)
    camera_frame(
        pose, counts, obstacles, dropout, obstacle_slot, slot_obstacle, times, u, pf, pi, truth,
        obs,
    )  # fmt: skip
    return clearance_of(obstacles, truth, n)


@njit(cache=True)
def finite_actions(active, actions) -> bool:
    """Whether every active episode's action is finite (the others' are ignored)."""
    for i in range(actions.shape[0]):
        if active[i] and not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return False
    return True


@njit(cache=True)
def step_episodes(
    active, actions, pf, pi, distances, low, high, pose, counts, obstacles, dropout,
    obstacle_slot, slot_obstacle, times, table, streams, truth, obs, outcome, flags, u,
) -> bool:  # fmt: skip
    """Step every episode with ``active[i]``: move, track, frame, judge, observe. False, changing
    nothing (drawing nothing), when an active episode's action is not finite."""
    if not finite_actions(active, actions):
        return False
    for i in range(pose.shape[0]):
        if not active[i]:
            continue
        p, c, tb, ob = pose[i], counts[i], table[i], obs[i]  # (each row taken once: a row
        s_old = p[S]  # view costs two atomic reference counts)
        move(p, actions[i, 0], actions[i, 1], pf)
        c[STEPS] += 1
        p[S], p[CROSS], p[HEADING] = track(tb, c[LAST], p[DS], p[X], p[Y], s_old)
        clearance = frame_of(
            p, c, obstacles[i], dropout[i], obstacle_slot[i], slot_obstacle[i], times[i],
            streams[i], truth[i], ob, u, pf, pi,
        )  # fmt: skip
        judge(p, c[STEPS], s_old, clearance, pf, pi, outcome[i], flags[i])
        observe(p, c, tb, distances, low, high, ob)
    return True


@njit(cache=True)
def reset_frames(
    episodes, pf, pi, distances, low, high, pose, counts, obstacles, dropout,
    obstacle_slot, slot_obstacle, times, table, streams, truth, obs, outcome, flags, u,
):  # fmt: skip
    """The first frame of each episode in ``episodes`` (just loaded, at rest): camera frame,
    clearance and cost, zero rewards, the observation."""
    for i in episodes:
        clearance = frame_of(
            pose[i], counts[i], obstacles[i], dropout[i], obstacle_slot[i], slot_obstacle[i],
            times[i], streams[i], truth[i], obs[i], u, pf, pi,
        )  # fmt: skip
        outcome[i, :] = 0.0
        outcome[i, CLEARANCE] = clearance
        outcome[i, COST] = 1.0 if clearance < pf[SAFETY] else 0.0
        flags[i, :] = False
        observe(pose[i], counts[i], table[i], distances, low, high, obs[i])


#: Rows of :func:`gather_outcomes`' float output after the outcome columns.
G_CROSS, G_TIME, G_PROGRESS = 8, 9, 10


@njit(cache=True)
def gather_outcomes(pose, outcome, flags, values, ends) -> int:
    """The last step's results of every episode as rows (one array per quantity, for the vector
    API): ``values`` (11, N) the outcome columns, then cross-track error, time and progress;
    ``ends`` (5, N) the flags, then ``done`` (terminated or truncated). Returns how many are done."""
    done = 0
    for i in range(pose.shape[0]):
        for k in range(outcome.shape[1]):
            values[k, i] = outcome[i, k]
        values[G_CROSS, i] = pose[i, CROSS]
        values[G_TIME, i] = pose[i, T]
        values[G_PROGRESS, i] = pose[i, S] / pose[i, LENGTH]
        for k in range(flags.shape[1]):
            ends[k, i] = flags[i, k]
        ends[4, i] = flags[i, TERMINATED] or flags[i, TRUNCATED]
        done += ends[4, i]
    return done


@njit(cache=True)
def start_episode(
    i, x, y, psi, ds, length, centres, radii, start, lo, hi, time_limit, pf, pi, pose, counts,
    table, obstacles, dropout, obstacle_slot, slot_obstacle, times, truth, streams,
) -> bool:  # fmt: skip
    """Load episode ``i`` at rest on a path (samples ``x, y, psi`` of spacing ``ds``) with
    obstacles ``centres`` (n, 2) and ``radii``, from ``start`` ``(x, y, psi)``: its projection on
    the path (samples ``lo:hi`` searched), clocks, slots and truth zeroed; then it draws, from
    its generator, the drop-out model's initial states and starts its first block of camera
    numbers. False, changing nothing but the table's rows (drawing nothing), when the path
    cannot be tracked (two consecutive points coincide)."""
    if not write_table(x, y, psi, table[i]):
        return False
    size, n = x.shape[0], radii.shape[0]
    p = pose[i]
    p[:] = 0.0
    p[X], p[Y], p[PSI] = start[0], start[1], start[2]
    p[S], p[CROSS], p[HEADING] = project_window(x, y, psi, ds, length, p[X], p[Y], lo, hi)
    p[TIME_LIMIT] = time_limit
    p[GOAL_X], p[GOAL_Y] = x[size - 1], y[size - 1]
    p[LENGTH], p[DS] = length, ds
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
    start_block(streams[i], n)
    obstacle_slot[i] = -1
    slot_obstacle[i] = -1
    times[i] = 0.0
    truth[i] = 0.0
    return True


#: Half-width (m) of the window around s = 0 searched for a start on the path's first sample
#: (as :meth:`~vision_avoid_env.paths.Path.project`'s default window).
PROJECTION_WINDOW = 5.0
