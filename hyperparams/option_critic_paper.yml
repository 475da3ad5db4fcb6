# RL Zoo hyperparameters of sb3-options' OptionCritic under the protocol of the paper ("A Flexible Approach to
# Deliberation Cost in the Option-Critic Architecture", Section 5.1): its learning rates and its episode budgets.
#
#   python -m rl_zoo3.train --algo option_critic --env Ant-v5 -conf option_critic_paper.yml
#
# (-conf with this bare name reads the copy shipped with sb3-options.) The paper counts episodes; n_timesteps is its
# episode budget times the maximum episode length (CartPole 1700 x 500, LunarLander 2000 x 1000, Ant 4000 x 1000,
# HalfCheetah 1000 x 1000), an upper bound; benchmarks/zoo_suite.py --suite table1 stops after the episodes. The
# paper gives nothing else: the rest is ours (PPO-style updates, normalisation and networks for MuJoCo).
# The default file, option_critic.yml, holds the entries tuned by measurement (benchmarks/tuning/, docs/benchmark.md);
# where the paper's settings were the best we measured, the two files agree (tests/test_zoo.py checks which).
# Every entry is the flexible deliberation cost; the original option-critic is -params callback:None.

CartPole-v1:
  n_envs: 1
  n_timesteps: !!float 8.5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-4  # paper
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  callback: sb3_options.DeliberationCostCallback

# 8 x 256 steps a rollout: the paper's budget is 2000 episodes (~170k steps while the lander still crashes), and
# 16 x 1024 steps a rollout gave only 10 updates in it (average training return -171.9, seed 0).
LunarLander-v3:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  learning_rate: !!float 7e-4  # paper
  n_steps: 256
  batch_size: 64
  n_epochs: 4
  gamma: 0.999
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.01
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  callback: sb3_options.DeliberationCostCallback

Ant-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 4e6
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-4  # paper
  n_steps: 2048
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

HalfCheetah-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-4  # paper
  n_steps: 2048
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
