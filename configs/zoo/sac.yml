# rl-baselines3-zoo hyperparameters for the cprd-gym ids (zoo format; no policy_kwargs strings).
# python -m rl_zoo3.train --algo sac --env CPRD-v0 --gym-packages cprd_gym -conf configs/zoo/sac.yml
CPRD-v0:
  n_timesteps: 120000
  policy: 'MlpPolicy'
  n_envs: 1
  learning_rate: 0.0007
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.01
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
