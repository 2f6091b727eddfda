# TD3 (Stable-Baselines3) on VisionAvoid, in rl-zoo3's hyperparameter format (one entry per env id).
#   vision-avoid train --algo td3 --out runs/td3
#   python -m rl_zoo3.train --algo td3 --env VisionAvoid-v1 --gym-packages vision_avoid_env -conf configs/train/td3.yaml
# As SAC: one gradient step every 2 env steps (more data per update at this machine's ~50-60
# gradient steps/s), a buffer as long as the run.
# Budget: 250k steps took 28 min here (validation success on 20 episodes: 0.05 at 25k, 0.95 at
# 50k, down to 0.50 at 125k, then 0.95-1.00 from 150k; the shipped model is the last, 250k).
VisionAvoid-v1: &td3
  n_envs: 1
  n_timesteps: !!float 2.5e5
  policy: MultiInputPolicy
  env_wrapper:
    - baselines.learned.wrappers.FrameStack: {n_frames: 4, stride: 5}
  normalize: "dict(norm_obs=True, norm_reward=False)"
  buffer_size: 250000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  learning_rate: !!float 1e-3
  train_freq: 2
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"

VisionAvoidPaper-v1: *td3
