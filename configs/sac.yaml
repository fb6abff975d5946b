# SAC residual agent. Keys: SB3 SAC arguments plus run keys (n_timesteps, n_envs, env_kwargs,
# normalize, eval_freq, eval_episodes, checkpoint_freq). Entries keyed by env id update `default`.
default:
  n_timesteps: 80000       # ~16 min of training on 2 cores at ~85 env steps/s, within the 20 min budget
  n_envs: 4
  policy: MlpPolicy
  zero_init_policy: true   # start exactly at PD (zero deterministic residual)
  initial_log_std: -3.0    # small initial exploration: the env integrates the action
  target_entropy: -9.0     # and keeps it small (std ~0.03): noise becomes a random walk of the offset
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.01
  gamma: 0.98
  train_freq: 1          # one gradient phase per batched step of n_envs env steps ...
  gradient_steps: 2      # ... with 2 gradient steps: 0.5 updates per env step (CPU budget)
  ent_coef: auto
  use_sde: false
  policy_kwargs:
    net_arch: [256, 256]
  env_kwargs:             # the residual formulation that made learning work (see README, "What mattered")
    action_mode: integral  # the action is the signed gain of a Cartesian integral loop: bounded damage
    observe: errors        # no reference position / PD command / saturation / phase: transfers across tasks
  eval_freq: 10000
  eval_episodes: 4
  checkpoint_freq: 20000
