"""The structure of arrays that holds N episodes: one row per episode, named columns.

Every kernel of the core reads and writes these arrays in place; the names below are the column
indices (module-level integers, which numba compiles as constants).

.. list-table::
   :header-rows: 1

   * - array
     - dtype, shape
     - columns
   * - ``pose``
     - float64 (N, :data:`N_POSE`)
     - robot state, path tracking, clocks (below)
   * - ``counts``
     - int64 (N, :data:`N_COUNTS`)
     - steps, obstacles, last table segment, block row, bound slots, chain segments, the
       table's samples written (``FILLED``: every sample from it on is NaN)
   * - ``obstacles``
     - float64 (N, n_max, 3)
     - ``CX``, ``CY`` (m), ``RADIUS`` (m); padded rows unused
   * - ``truth``
     - float64 (N, 4, n_max)
     - per frame: ``Z`` (m), ``ALPHA``, ``BETA`` (rad, true; within the sensor range only),
       ``REASON``
   * - ``u``
     - float64 (N, 3, n_max)
     - per frame: the camera's numbers (:mod:`~vision_avoid_env.core.noise`)
   * - ``dropout``
     - int64 (N, n_max, 2)
     - drop-out ``STATE`` (phase or Markov lost), ``LOST`` now
   * - ``obstacle_slot``
     - int64 (N, n_max)
     - slot bound to each obstacle, -1 when untracked
   * - ``slot_obstacle``
     - int64 (N, n_slots)
     - obstacle bound to each slot, -1 when free
   * - ``slot_times``
     - float64 (N, n_slots, 2)
     - ``LAST_SEEN``, ``BOUND_AT`` (s, slot clock ``NOW``)
   * - ``table``
     - float64 (N, width, 3)
     - path samples: ``TX``, ``TY`` (m), ``TPSI`` (rad); NaN until computed
   * - ``segments``
     - float64 (N, m_max, 6, 6)
     - the path's quintic chain (:mod:`~vision_avoid_env.core.quintic`)
   * - ``nodes``
     - float64 (N, m_max, ``INTERVALS + 1``, 3)
     - its arclength nodes
   * - ``streams``
     - uint64 (N, 2, :data:`~vision_avoid_env.core.pcg64.N_STREAM`)
     - PCG64 states: ``GEN`` the episode's generator, ``CAM`` the camera's place in its block
   * - ``outcome``
     - float64 (N, :data:`N_OUTCOME`)
     - reward, its terms, clearance, cost of the last step
   * - ``flags``
     - bool (N, 4)
     - ``TERMINATED``, ``TRUNCATED``, ``SUCCESS``, ``COLLISION`` of the last step

Path tables are padded to the longest path loaded so far. A tabulated path (the paper's, a
scenario passed to ``reset``) is written whole at load; a procedural path is loaded as its chain
(``N_SEGMENTS`` segments) and its samples are computed as the robot first reads them
(:mod:`~vision_avoid_env.core.tracking`). A table's samples from ``FILLED`` on are NaN, so a load
marks as not computed only the samples the episode before it wrote. The random streams are described in
:mod:`vision_avoid_env.core`.

Parameters of the configuration travel as two small vectors, ``pf`` (float64, :data:`N_PF`) and
``pi`` (int64, :data:`N_PI`), built once by :func:`vision_avoid_env.core.batch.parameters`.
"""

# pose: robot (Eq. 3), path tracking, time, goal, path size, slot clock, the abscissa before
# the step (for its progress reward)
X, Y, PSI, V, R, T, S, CROSS, HEADING, TIME_LIMIT, GOAL_X, GOAL_Y, LENGTH, DS, NOW, S_OLD = range(
    16
)
N_POSE = 16
# counts
STEPS, N_OBSTACLES, LAST, ROW, N_BOUND, N_SEGMENTS, FILLED = range(7)
N_COUNTS = 7
# obstacles
CX, CY, RADIUS = range(3)
# truth rows
Z, ALPHA, BETA, REASON = range(4)
# dropout columns
STATE, LOST = range(2)
# slot_times columns
LAST_SEEN, BOUND_AT = range(2)
# path table columns
TX, TY, TPSI = range(3)
# outcome columns: the reward, its five terms (in the order of REWARD_TERMS), clearance, cost
REWARD, R_PROGRESS, R_CROSS_TRACK, R_DANGER, R_COLLISION, R_SUCCESS, CLEARANCE, COST = range(8)
N_OUTCOME = 8
REWARD_TERMS = ("progress", "cross_track", "danger", "collision", "success")
# streams rows: the episode's generator, the camera's block
GEN, CAM = range(2)
# flags
TERMINATED, TRUNCATED, SUCCESS, COLLISION = range(4)

# pf: float parameters
(
    DT,
    V_MID,
    V_HALF,
    R_MAX,
    ROBOT_RADIUS,
    SAFETY,
    GOAL_TOL2,
    CORRIDOR,
    W_PROGRESS,
    W_CROSS_TRACK,
    W_DANGER,
    W_COLLISION,
    W_SUCCESS,
    SENSOR_RANGE,
    HALF_FOV,
    TIME_CAP,
    RELEASE_AFTER,
    P_LOSS,
    P_RECOVER,
    P_LOSE,
    LOSS_FRACTION,
    NOISE_SCALE,
    NOISE_SHIFT,
) = range(23)
N_PF = 23
# pi: integer parameters
GEOMETRY, OCCLUSION, NOISE, DROPOUT_KIND, FRAMES_PER_PERIOD, LOST_FRAMES, N_SLOTS, MAX_STEPS = (
    range(8)
)
N_PI = 8

#: Camera geometries (``pi[GEOMETRY]``) and drop-out kinds (``pi[DROPOUT_KIND]``) as codes.
GEOMETRY_CODES = {"paper": 0, "circle": 1}
NO_DROPOUT, PERIODIC, BERNOULLI, MARKOV = range(4)
DROPOUT_CODES = {"none": NO_DROPOUT, "periodic": PERIODIC, "bernoulli": BERNOULLI, "markov": MARKOV}

#: Reason codes, one per obstacle and frame (priority: out of range, out of FOV, occluded).
VISIBLE = 0
OUT_OF_RANGE = 1
OUT_OF_FOV = 2
OCCLUDED = 3
#: Naturally visible but lost by the image processing (drop-out model, ``s = 0`` in Eq. 33).
DROPPED = 4

#: Frames of camera random numbers a block holds (see :mod:`vision_avoid_env.core`).
FRAMES_PER_DRAW = 256
