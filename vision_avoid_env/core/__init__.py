"""The simulation core: N episodes as a structure of arrays, stepped by compiled kernels.

One rule, one function, each written for one episode inside the loop over episodes:

.. list-table::
   :header-rows: 1

   * - rule
     - function
   * - unicycle arcs, Eq. (3)
     - :func:`~vision_avoid_env.core.unicycle.arc_step`
   * - path projection and tracking
     - :mod:`vision_avoid_env.core.tracking`
   * - the path's table, sample by sample as the robot first reads it
     - :func:`~vision_avoid_env.core.tracking.fill`
   * - camera frame: Eq. (14), range, field of view, occlusion, measurement
     - :mod:`vision_avoid_env.core.camera`
   * - the camera's random numbers and the noise model (Cephes ``ndtri``)
     - :mod:`vision_avoid_env.core.noise`
   * - drop-outs, Eq. (33): none, periodic, Bernoulli, Markov
     - :mod:`vision_avoid_env.core.dropout`
   * - track slots and their times
     - :mod:`vision_avoid_env.core.slots`
   * - observation into preallocated float32 buffers
     - :func:`~vision_avoid_env.core.episode.observe`
   * - reward terms, termination, truncation
     - :func:`~vision_avoid_env.core.episode.judge`
   * - one step of every episode
     - :func:`~vision_avoid_env.core.episode.step_episodes`
   * - procedural scenarios: obstacle draws, random-walk path, layout checks
     - :mod:`vision_avoid_env.core.procedural`
   * - the quintic path (coefficients, arclength nodes, samples)
     - :mod:`vision_avoid_env.core.quintic`
   * - NumPy's PCG64 draws inside kernels, and the jump ahead
     - :mod:`vision_avoid_env.core.pcg64`

The kernels are compiled with numba (``@njit(cache=True)``: the machine code is cached beside
the sources, or under ``NUMBA_CACHE_DIR`` where the install is read-only; numba checks only the
file of the kernel it loads, so after editing a kernel that others call, delete
``vision_avoid_env/core/__pycache__/*.nb[ic]``, which an install or upgrade does not need); with
``NUMBA_DISABLE_JIT=1`` they run as plain Python, for debuggers and coverage. The arrays and
their columns are described in :mod:`~vision_avoid_env.core.layout`; the state of N episodes is an
:class:`~vision_avoid_env.core.batch.EpisodeBatch`. :class:`~vision_avoid_env.env.VisionAvoidEnv`
is the core with N = 1 plus the Gymnasium ``Env`` API,
:class:`~vision_avoid_env.vector_env.VisionAvoidVectorEnv` the core with N plus the ``VectorEnv``
API.

Calling convention. A rule takes the batch's whole ``(N, ...)`` arrays and the episodes it
applies to, and its loop body reads one episode's scalars ``a[i, ...]``: no row views, and no call
per episode that passes arrays. Numba counts a reference (two atomic operations) for every array
a call passes; with the rules as calls on each episode's rows inside one loop over episodes,
those counts made a quarter of the step (``perf``).

Random streams. Every episode's numbers come from one PCG64 stream, NumPy's default bit
generator reproduced bit for bit inside the kernels (:mod:`~vision_avoid_env.core.pcg64`): the
single env's ``np_random``, seeded by ``reset(seed=s)``; the vector env's sub-env ``i`` is seeded
``s + i``. The batch holds each episode's stream state as words of a uint64 array
(``streams``, :mod:`~vision_avoid_env.core.layout`), so kernels draw without a round trip through
a ``numpy.random.Generator``; the front ends hand a generator's state in at a seeded reset and
read it back out when ``np_random`` is asked for. At reset the episode draws, in this order, its
procedural scenario (when the config generates one: its draws only, the path's table is
computed later from the scenario's chain), the drop-out model's initial state
(periodic phases: ``n`` integers; Markov states: ``n`` uniforms) and then reserves a block of
camera numbers: :data:`~vision_avoid_env.core.layout.FRAMES_PER_DRAW` frames of ``3 n``
uniforms (the two noise factors of each obstacle and its drop-out uniform,
:mod:`~vision_avoid_env.core.noise`), whatever is visible and whatever the models. Reserving is
a jump ahead: the camera's row of ``streams`` starts where the generator stands and the
generator skips the block's ``3 n K`` draws (:func:`~vision_avoid_env.core.pcg64.advance`, in
``O(log K)``); each frame then draws its row from the camera's stream, and the frame after the
last of a block reserves the next one. So the numbers are those of ``rng.random((K, 3, n))``
blocks drawn from the episode's generator, an episode's numbers depend on its seed alone, and
the vector env reproduces single envs seeded ``s, s + 1, ...`` step for step, autoresets
included.
"""
