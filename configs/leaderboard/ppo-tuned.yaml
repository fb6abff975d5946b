# Leaderboard PPO tuned for the raw track: the raw track's row "ppo-tuned". Tuned with
#   python -m agents.tune --study leaderboard-raw-ppo --algo ppo --env CPRD-Raw-Mix-v1
#     --config configs/leaderboard/ppo.yaml --search algorithm --trials 20 --timesteps 60000 --episodes 10
#     --evaluations 3 --threads 1 --out out/ppo-raw.yaml
# (20 trials of at most 60 000 steps, 6 stopped early by the pruner, on the tuning seeds 2 000 000 + i;
# best trial 17, mean RMSE / PD 1.569 on its 10 tuning episodes; the search space is agents.tune's ppo_space
# with the track's rollouts). The default entry is that file's: the best trial's settings with ppo.yaml's
# budget (the track's 150 000 steps, exactly 100 rollouts of 12 x 125), eval and checkpoint periods.
default:
  n_timesteps: 150000
  n_envs: 12
  policy: MlpPolicy
  zero_init_policy: true
  n_steps: 125
  batch_size: 1500
  n_epochs: 10
  learning_rate: 5.943587479444985e-05
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.9955591244131746
  normalize: false
  eval_freq: 15000
  eval_episodes: 6
  checkpoint_freq: 15000
CPRD-Raw-Mix-v1:
  best_by: members
