# SAC (Stable-Baselines3) on VisionAvoid, in rl-zoo3's hyperparameter format (one entry per env id).
#   vision-avoid train --algo sac --out runs/sac
#   python -m rl_zoo3.train --algo sac --env VisionAvoid-v1 --gym-packages vision_avoid_env -conf configs/train/sac.yaml
# Observations normalised, rewards not (off-policy: the buffer keeps raw rewards). One gradient
# step every 2 env steps: at ~50 gradient steps/s on this 2-core machine, more data per update.
# Budget: 300k steps took 81 min here (validation success 0.35 at 25k, 0.70 at 100k, 0.90 at
# 150k, 1.00 at 300k on 20 episodes); the 80k-step run shipped before reached 0.48 on standard.
VisionAvoid-v1: &sac
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: MultiInputPolicy
  env_wrapper:
    - baselines.learned.wrappers.FrameStack: {n_frames: 4, stride: 5}
  normalize: "dict(norm_obs=True, norm_reward=False)"
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  learning_rate: !!float 3e-4
  train_freq: 2
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256])"

VisionAvoidPaper-v1: *sac
