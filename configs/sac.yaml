# SAC residual agent. Keys: SB3 SAC arguments plus run keys (n_timesteps, n_envs, env_kwargs,
# normalize, eval_freq, eval_episodes, checkpoint_freq). Entries keyed by env id update `default`.
default:
  n_timesteps: 120000
  n_envs: 4
  policy: MlpPolicy
  zero_init_policy: true   # start exactly at PD (zero deterministic residual)
  learning_rate: 0.0007
  buffer_size: 300000
  learning_starts: 4000
  batch_size: 256
  tau: 0.01
  gamma: 0.98
  train_freq: 1          # one gradient phase per batched step of n_envs env steps ...
  gradient_steps: 2      # ... with 2 gradient steps: 0.5 updates per env step (CPU budget)
  ent_coef: auto
  use_sde: false
  policy_kwargs:
    net_arch: [256, 256]
  env_kwargs: {}
  eval_freq: 20000
  eval_episodes: 4
  checkpoint_freq: 20000
CPRD-Paper2-v0:
  n_timesteps: 60000
