# Tuning candidate for Ant-v5 (issue: tuned MuJoCo results), first trained by mujoco_1m.py; the suite runs it with
#   python benchmarks/zoo_suite.py --suite candidates --env Ant-v5 --variants ant_v5_no_contact_obs --seeds 0
# Base: ant_v5_parallel_lowstd.yml (the shipped Ant-v5 entry: 1273.7 +/- 477.9 at 1M, seed 0, still rising; 256x256
# networks were worse: ant_v5_parallel_lowstd_256.yml). This one: without the contact forces in the
# observation (Ant-v5 adds 78 cfrc_ext values by default; v4 left them out), so 27 inputs instead of 105.
# It was the shipped Ant-v5 entry until ant_v5_shared_trunk.yml beat it; seeds 1-2 of the flexible cost and seeds 0-2
# of the original option-critic (variant ant_v5_no_contact_obs_original) were run then, on the shipped entry (their
# "trained_conf" field says hyperparams/option_critic.yml), and moved here when the entry changed.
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
  policy_kwargs: "dict(log_std_init=-1, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  callback: sb3_options.DeliberationCostCallback
