# Recurrent PPO (sb3-contrib RecurrentPPO, an LSTM policy) on VisionAvoid, in rl-zoo3's format.
# The LSTM carries the memory that FrameStack gives the other agents. rl-zoo3 calls it `ppo_lstm`:
#   vision-avoid train --algo recurrent-ppo --out runs/recurrent-ppo
#   python -m rl_zoo3.train --algo ppo_lstm --env VisionAvoid-v1 --gym-packages vision_avoid_env -conf configs/train/recurrent-ppo.yaml
VisionAvoid-v1: &recurrent_ppo
  n_envs: 8
  n_timesteps: !!float 6e5
  policy: MultiInputLstmPolicy
  normalize: true
  n_steps: 128
  batch_size: 512
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  target_kl: 0.02
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(lstm_hidden_size=64, enable_critic_lstm=True, net_arch=dict(pi=[64], vf=[64]), log_std_init=-0.5)"

VisionAvoidPaper-v1: *recurrent_ppo
