# Tuning candidate for Ant-v5 (issue: tuned MuJoCo results), first trained by mujoco_1m.py; the suite runs it with
#   python benchmarks/zoo_suite.py --suite candidates --env Ant-v5 --variants ant_v5_shared_trunk --seeds 0
# Base: ant_v5_no_contact_obs.yml (the shipped Ant-v5 entry: 3127.0 +/- 53.0 at 1M, seed 0), whose option values,
# terminations and intra-option policies sit on two separate 64x64 networks (value / policy latents, as in PPO).
# This one: one 64x64 trunk shared by every head (Bacon et al.'s architecture), linear heads on it; the issue asks to
# choose shared or separate networks by measurement.
Ant-v5:
  normalize: true
  env_kwargs:
    include_cfrc_ext_in_observation: false
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_rate: lin_3e-4
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  policy_kwargs: "dict(log_std_init=-1, shared_net_arch=[64, 64], net_arch=dict(pi=[], vf=[]))"
  callback: sb3_options.DeliberationCostCallback
