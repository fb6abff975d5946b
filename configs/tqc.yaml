# TQC (sb3-contrib) residual agent: the SAC settings.
default:
  n_timesteps: 80000       # as SAC; TQC's 5 critics per net make each step slower (not timed)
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
  ent_coef: auto_0.001
  use_sde: false
  policy_kwargs:
    net_arch: [256, 256]
  env_kwargs:             # the default formulation (cprd_gym.task.formulation.DEFAULT_FORMULATION; tuned with SAC only)
    action_mode: integral
    observe: errors_context
    agent_period: 0.05
    integral_period: 0.01
    integral_guard: true
    integral_axes: shared
    feedforward: true
    reward: pd_relative
    reward_weights:
      error_scale: 0.0002
  eval_freq: 10000
  eval_episodes: 4
  checkpoint_freq: 20000
