# Tuning candidate for Ant-v5 (issue: tuned MuJoCo results), first trained by mujoco_1m.py; the suite runs it with
#   python benchmarks/zoo_suite.py --suite candidates --env Ant-v5 --variants ant_v5_constant_lr --seeds 0
# Base: ant_v5_parallel_lowstd.yml (the shipped Ant-v5 entry: 1273.7 +/- 477.9 at 1M, seed 0, still rising; 256x256
# networks were worse: ant_v5_parallel_lowstd_256.yml). This one: a constant learning rate of 3e-4,
# since the base was still improving when its linearly decayed rate reached 0.
Ant-v5:
  normalize: true
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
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
