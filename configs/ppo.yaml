# PPO residual agent (same run keys as sac.yaml). On-policy: many cheap env steps, 16 systems.
default:
  n_timesteps: 1000000    # ~7 min on one core: PPO is cheap per step (the physics is), SAC is not
  n_envs: 16
  policy: MlpPolicy
  zero_init_policy: true
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [256, 256]
    log_std_init: -1.5     # std 0.22 (+-2 /s of gain): at -3 it stayed near PD (measured)
  normalize: false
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
  eval_freq: 40000
  eval_episodes: 4
  checkpoint_freq: 40000
