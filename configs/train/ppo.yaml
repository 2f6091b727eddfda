# PPO (Stable-Baselines3) on VisionAvoid, in rl-zoo3's hyperparameter format (one entry per env id).
#   vision-avoid train --algo ppo --out runs/ppo
#   python -m rl_zoo3.train --algo ppo --env VisionAvoid-v1 --gym-packages vision_avoid_env -conf configs/train/ppo.yaml
# Dict observations go to MultiInputPolicy as they are; FrameStack keeps 4 frames 5 steps (0.25 s)
# apart, a 0.75 s history from which the policy can read how the angles move (range is not observed).
# Budget: the shipped model is seed 1's best validation checkpoint (600k steps of 800k, 50
# validation episodes; 9.7 min). Seed 0 peaked at 400k-600k and collapsed after 700k (approx_kl
# and clip fraction kept growing as the action std shrank); a variant with a linear learning-rate
# decay and target_kl 0.02 was still at 0 success at 460k, and 16 envs with batch 1024 at 500k.
VisionAvoid-v1: &ppo
  n_envs: 8
  n_timesteps: !!float 8e5
  policy: MultiInputPolicy
  env_wrapper:
    - baselines.learned.wrappers.FrameStack: {n_frames: 4, stride: 5}
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-0.5)"

VisionAvoidPaper-v1: *ppo
