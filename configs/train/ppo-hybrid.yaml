# PPO on the paper's fast-estimator estimates (a learned controller on top of the paper's estimator).
# Same as ppo.yaml plus HybridEstimates, which runs the fast estimator (Eqs. 20-27) on the camera
# slots and adds per slot [valid, L_hat, z_hat, x_rel, y_rel] to the observation (key `estimates`).
#   vision-avoid train --algo ppo --config configs/train/ppo-hybrid.yaml --out runs/ppo-hybrid
#   python -m rl_zoo3.train --algo ppo --env VisionAvoid-v1 --gym-packages vision_avoid_env -conf configs/train/ppo-hybrid.yaml
VisionAvoid-v1: &ppo_hybrid
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MultiInputPolicy
  env_wrapper:
    - baselines.learned.wrappers.HybridEstimates
    - baselines.learned.wrappers.FrameStack: {n_frames: 4, stride: 5}
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  target_kl: 0.02
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-0.5)"

VisionAvoidPaper-v1: *ppo_hybrid

# The difficulty level 2 (the suite level-2), with the same settings: what training on a hard level buys
#   vision-avoid train --algo ppo --config configs/train/ppo-hybrid.yaml --env VisionAvoid-Level2-v1 --out runs/ppo-hybrid-level2
VisionAvoid-Level2-v1: *ppo_hybrid
