# Tuning candidate for Ant-v5 (issue: tuned MuJoCo results), first trained by mujoco_1m.py; the suite runs it with
#   python benchmarks/zoo_suite.py --suite candidates --env Ant-v5 --variants ant_v5_parallel_lowstd_256 --seeds 0
# Why: the shipped entry (1 env, lr 1e-4, 256x256, log_std_init -1) works on HalfCheetah (8563 at 1M, seed 0) but
# its Ant-v5 run was at ~400 training return (below standing still, ~1000) at 450k steps. This candidate follows
# the settings of Tianshou's MuJoCo PPO benchmark (thu-ml/tianshou examples/mujoco), not SB3's zoo: parallel envs
# with 2048 steps per rollout, lr 3e-4 decayed linearly to 0, 64x64 networks.
# This one (vs ant_v5_parallel.yml): initial std exp(-1) instead of 1. Ant-v5's control cost is 0.5 |a|^2 over 8
# joints: with unit std the random policy pays ~2.4 a step, more than the healthy reward of 1.
# This one (vs ant_v5_parallel_lowstd.yml, 1273.7 at 1M and still rising): 256x256 networks, as in the HalfCheetah
# entry, where they gave 8563 at 1M.
Ant-v5:
  normalize: true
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
  policy_kwargs: "dict(log_std_init=-1, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  callback: sb3_options.DeliberationCostCallback
