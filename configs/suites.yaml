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

  # Difficulty levels (also registered as env ids VisionAvoid-Level<k>-v1 by vision_avoid_env, from
  # these entries). Each combines the factors that make perception and planning hard: obstacle count
  # and gaps, path curvature, noise, bursty drop-out, obstacles above L_max, and the field of view,
  # the level's hardness factor, set by scripts/calibrate_levels.py so that the reference agent's
  # success is about 1.0, 0.9, 0.7 and 0.5 (docs/results/levels_calibration.json).
  level-0:
    description: "level 0 (reference success ~1.0): 2-5 obstacles, 1% noise, 10% of every 2 s lost, 360 deg"
    episodes: 200
    seed_start: 20_000_000
    env:
      scenario: {kind: procedural, n_obstacles_min: 2, n_obstacles_max: 5, max_turn_deg: 40.0}
      camera:
        fov_deg: 360.0
        noise: {model: uniform, level: 0.01}
        dropout: {kind: periodic, period: 2.0, fraction: 0.1}

  level-1:
    description: "level 1 (reference success ~0.9): 3-6 obstacles, turns to 50 deg, 2% noise, 15% lost in 0.5 s bursts, 10% oversize, calibrated fov"
    episodes: 200
    seed_start: 21_000_000
    env:
      scenario:
        kind: procedural
        n_obstacles_min: 3
        n_obstacles_max: 6
        max_turn_deg: 50.0
        gap: 2.0
        oversize_probability: 0.1
        oversize_factor: 1.5
      camera:
        fov_deg: 92.0
        noise: {model: uniform, level: 0.02}
        dropout: {kind: markov, loss_fraction: 0.15, mean_burst: 0.5}

  level-2:
    description: "level 2 (reference success ~0.7): 4-7 obstacles, turns to 60 deg, 3% noise, 25% lost in 0.75 s bursts, 20% oversize, calibrated fov"
    episodes: 200
    seed_start: 22_000_000
    env:
      scenario:
        kind: procedural
        n_obstacles_min: 4
        n_obstacles_max: 7
        max_turn_deg: 60.0
        gap: 2.0
        oversize_probability: 0.2
        oversize_factor: 1.5
      camera:
        fov_deg: 90.0
        noise: {model: uniform, level: 0.03}
        dropout: {kind: markov, loss_fraction: 0.25, mean_burst: 0.75}

  level-3:
    description: "level 3 (reference success ~0.5): 5-8 obstacles, turns to 60 deg, 1.5 m gaps, 4% noise, 30% lost in 1 s bursts, 30% oversize, calibrated fov"
    episodes: 200
    seed_start: 23_000_000
    env:
      scenario:
        kind: procedural
        n_obstacles_min: 5
        n_obstacles_max: 8
        max_turn_deg: 60.0
        gap: 1.5
        oversize_probability: 0.3
        oversize_factor: 1.5
      camera:
        fov_deg: 110.0
        noise: {model: uniform, level: 0.04}
        dropout: {kind: markov, loss_fraction: 0.3, mean_burst: 1.0}
