# RL Zoo hyperparameters of OptionCritic under the paper's protocol (Section 5.1): its learning rates and budgets.
#
#   python -m rl_zoo3.train --algo option_critic --env Ant-v5 -conf option_critic_paper.yml
#
# n_timesteps is the paper's episode budget times the maximum episode length (an upper bound; benchmarks/zoo_suite.py
# --suite table1 stops after the episodes). The paper gives nothing else: the PPO-style updates, normalisation and
# networks are ours (foreach Adam, as its results were measured). Where the paper's settings measured best,
# option_critic.yml agrees (tests/test_zoo.py checks).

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
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: false
  intra_option_values: false
  normalize_termination_advantage: false
  intra_option_clip: behaviour
  policy_kwargs: "dict(termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0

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
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: false
  intra_option_values: false
  normalize_termination_advantage: false
  intra_option_clip: behaviour
  policy_kwargs: "dict(termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0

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
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: false
  intra_option_values: false
  normalize_termination_advantage: false
  intra_option_clip: behaviour
  policy_kwargs: "dict(log_std_init=-1, net_arch=dict(pi=[256, 256], vf=[256, 256]), termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0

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
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: false
  intra_option_values: false
  normalize_termination_advantage: false
  intra_option_clip: behaviour
  policy_kwargs: "dict(log_std_init=-1, net_arch=dict(pi=[256, 256], vf=[256, 256]), termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0
