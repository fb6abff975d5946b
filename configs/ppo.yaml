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
  env_kwargs:             # the task formulation that made learning work (README, "What mattered")
    action_mode: integral  # the action is the gain (>= 0) of a Cartesian integral loop: bounded damage
    observe: errors        # no reference position / PD command / saturation / phase: transfers across tasks
    agent_period: 0.05     # 20 Hz decisions: 5x more episodes per step budget, shorter credit assignment
  eval_freq: 40000
  eval_episodes: 4
  checkpoint_freq: 40000
