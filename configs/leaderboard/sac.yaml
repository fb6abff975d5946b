# Leaderboard SAC: configs/sac.yaml's settings (the project's default agent) without its env_kwargs:
# each track's training id carries the formulation (agents.leaderboard.TRACKS). Keyed by env id as in
# rl-baselines3-zoo: `default` holds the algorithm's settings, an env-id entry updates them. The step
# budget is the track's (train.py --timesteps), not n_timesteps. Not tuned for the leaderboard: the
# settings tuned for the default formulation (docs/leaderboard/protocol.md, "Hyperparameters").
default:
  n_timesteps: 150000
  n_envs: 6                # 2 systems per member of the three-member training mixtures
  policy: MlpPolicy
  zero_init_policy: true   # start exactly at the track's zero action (PD + u^o, or PD)
  initial_log_std: -3.0
  target_entropy: -9.0
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.01
  gamma: 0.98
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto_0.001
  use_sde: false
  policy_kwargs:
    net_arch: [64, 64]
  eval_freq: 15000
  eval_episodes: 6         # 2 fixed episodes per member
  checkpoint_freq: 15000
CPRD-Mix-v1:
  best_by: members
CPRD-Raw-Mix-v1:
  best_by: members
