# Evaluation suites of `vision-avoid evaluate` and `vision-avoid compare` (validated by baselines/suites.py).
#
# A suite is an env configuration (`env`: nested overrides of vision_avoid_env.config, the same keys as
# configs/env/*.yaml) plus a fixed block of scenario seeds. Episode i of a suite run with `--seed S`
# resets the env with seed `seed_start + S + i`. Seeds below 1_000_000 are for training; every suite owns
# its own block of 1_000_000 seeds from 10_000_000 up, so evaluation never sees a training scenario and
# suites never share one. `--seed S` (0 <= S, S + episodes <= 1_000_000) draws a fresh sample of the
# same suite. `episodes` is the default count of each suite. `agent` (optional) overrides what the
# agents are built with where it differs from the env's truth (e.g. `mismatch`: the camera is 'circle',
# the agents are told 'paper').
suites:
  paper:
    description: "the paper's Sec. IV scenario; noise and drop-out phase vary with the seed"
    episodes: 20
    seed_start: 10_000_000
    env:
      scenario: {kind: paper}
      camera:
        noise: {model: uniform, level: 0.01}
        dropout: {kind: periodic, period: 2.0, fraction: 0.1}

  standard:
    description: "procedural, 1-4 obstacles, 1% uniform noise, 10% of every 2 s lost"
    episodes: 100
    seed_start: 11_000_000
    env:
      scenario: {kind: procedural, n_obstacles_min: 1, n_obstacles_max: 4}
      camera:
        noise: {model: uniform, level: 0.01}
        dropout: {kind: periodic, period: 2.0, fraction: 0.1}

  dense:
    description: "procedural, 6-8 obstacles"
    episodes: 100
    seed_start: 12_000_000
    env:
      scenario: {kind: procedural, n_obstacles_min: 6, n_obstacles_max: 8}

  noisy:
    description: "procedural, 1-4 obstacles, 5% uniform noise"
    episodes: 100
    seed_start: 13_000_000
    env:
      camera:
        noise: {model: uniform, level: 0.05}

  blackout:
    description: "procedural, bursty drop-out: two-state Markov, 30% of frames lost in bursts of 1 s mean"
    episodes: 100
    seed_start: 14_000_000
    env:
      camera:
        dropout: {kind: markov, loss_fraction: 0.3, mean_burst: 1.0}

  narrow-fov:
    description: "procedural, 60 degree field of view (obstacles beside the robot are unseen)"
    episodes: 100
    seed_start: 15_000_000
    env:
      camera: {fov_deg: 60.0}

  mismatch:
    description: "procedural, camera geometry 'circle' (alpha = 2 asin(L/z)) while agents assume 'paper'"
    episodes: 100
    seed_start: 16_000_000
    env:
      camera: {geometry: circle}
    agent:
      camera: {geometry: paper}

  oversize:
    description: "procedural, half the obstacles larger than L_max (up to 1.5 L_max): the paper's violated assumption"
    episodes: 100
    seed_start: 17_000_000
    env:
      scenario: {oversize_probability: 0.5, oversize_factor: 1.5}
