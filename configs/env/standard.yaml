# VisionAvoid-v1: procedural scenarios with the paper's sensing settings (the defaults).
# Every key is optional; see vision_avoid_env/config.py (or README "Configuration") for units and ranges.
dt: 0.05
camera:
  sensor_range: 5.0
  fov_deg: 360.0
  noise: {model: uniform, level: 0.01}
  dropout: {kind: periodic, period: 2.0, fraction: 0.1}
task:
  safety_distance: 1.0
  l_min: 0.5
  l_max: 2.0
scenario:
  kind: procedural
  n_obstacles_min: 1
  n_obstacles_max: 4
