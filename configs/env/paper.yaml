# VisionAvoidPaper-v1: the paper's Sec. IV example. Obstacles at (8, 1), L = 1 and (20, 2.5), L = 2.5
# (L2 > L_max = 2: the paper's own example violates its assumption); R_s = 5, d = 1, 1% uniform noise,
# target lost for 10% of every 2 s. Path: quintic segments (0,0,0) -> (15,1.5,atan2(3,32)) -> (32,3,0).
dt: 0.05
camera:
  sensor_range: 5.0
  noise: {model: uniform, level: 0.01}
  dropout: {kind: periodic, period: 2.0, fraction: 0.1}
task:
  safety_distance: 1.0
  l_min: 0.5
  l_max: 2.0
scenario:
  kind: paper
