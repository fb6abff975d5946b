# SAC residual agent. Keys: SB3 SAC arguments plus run keys (n_timesteps, n_envs, env_kwargs,
# normalize, eval_freq, eval_episodes, checkpoint_freq). Entries keyed by env id update `default`.
default:
  n_timesteps: 80000       # 11.5 min measured (116 env steps/s, --threads 1 beside a TD3 run): 20 min budget
  n_envs: 4
  policy: MlpPolicy
  zero_init_policy: true   # start exactly at PD (zero deterministic residual)
  initial_log_std: -3.0    # small initial exploration (std 0.05 of the action: +-0.5 /s of gain)
  target_entropy: -9.0     # and keeps it small: the env integrates the action into an offset
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.01
  gamma: 0.98
  train_freq: 1          # one gradient phase per batched step of n_envs env steps ...
  gradient_steps: 2      # ... with 2 gradient steps: 0.5 updates per env step (CPU budget)
  ent_coef: auto_0.001    # entropy weight starts small (SB3's default start, 1.0, gave worse, noisier eval returns)
  use_sde: false
  policy_kwargs:
    net_arch: [256, 256]
  env_kwargs:             # the task formulation that made learning work (README, "What mattered")
    action_mode: integral  # the action is the gain (>= 0) of a Cartesian integral loop: bounded damage
    observe: errors        # no reference position / PD command / saturation / phase: transfers across tasks
    agent_period: 0.05     # 20 Hz decisions: 5x more episodes per step budget, shorter credit assignment
  eval_freq: 10000
  eval_episodes: 4
  checkpoint_freq: 20000
