# RL Zoo hyperparameters of OptionCritic, one entry per environment of the paper, each with the flexible cost:
#
#   python -m rl_zoo3.train --algo option_critic --env CartPole-v1
#
# Every entry writes its option settings in full (the keys after `# options`) and the optimizer its results were
# measured with (foreach Adam; OptionCritic defaults to the fused kernel), so that no entry changes when a default
# does. The paper's settings: option_critic_paper.yml; the measurements behind each entry: docs/benchmark.md. An env
# without an entry gets PPO's zoo entry with the option settings of `default:` (docs/zoo.md, "Your own environment").

default:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  intra_option_clip: own
  policy_kwargs: "dict(termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold')"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0

# Tuned: trial 19 of the Optuna study oc-cartpole-v1 (benchmarks/tuning/studies/), with the learning rate decaying
# linearly and batch_size 128; the three intra-option keys keep both options live (suite table1_tuned).
CartPole-v1:
  n_envs: 8
  n_timesteps: !!float 8.5e5
  policy: 'MlpPolicy'
  learning_rate: lin_0.0015344944467203187
  n_steps: 32
  batch_size: 128
  n_epochs: 20
  gamma: 0.9993297235686782
  gae_lambda: 0.9992991355909357
  clip_range: 0.1
  ent_coef: 0.0012738143604370694
  max_grad_norm: 1.498797645472552
  # options
  num_options: 2
  epsilon: lin_0.005453175324970045
  termination_coef: 0.8860688272117774
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  intra_option_clip: behaviour
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU, termination_init=None, termination_lr_scale=2.775131720959949, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 0.198708264332506
        smoothing: 0.0

# The paper's learning rate; 8 x 256-step rollouts and 10 epochs (Optuna studies oc-lunarlander-v3*, suite
# candidates); the three intra-option keys and terminations starting at 0.1 let 4 options learn as fast as one
# (suites steps and table1_tuned).
LunarLander-v3:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  learning_rate: !!float 7e-4  # paper
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.01
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  intra_option_clip: behaviour
  policy_kwargs: "dict(termination_init=0.1, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0

# Tuned (benchmarks/tuning/ant_v5_shared_trunk.yml): 8 envs, lr 3e-4 decaying, one 64x64 trunk shared by all heads,
# Ant-v4's 27 joint observations; the intra-option keys with PPO's clip on each option's own ratio keep 4 options
# live in training (suite mujoco, variant flexible_intra_normalized_own).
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
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  intra_option_clip: own
  policy_kwargs: "dict(log_std_init=-1, shared_net_arch=[64, 64], net_arch=dict(pi=[], vf=[]), termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0

# The paper's learning rate and budget; the rest is PPO's MuJoCo shape (suite mujoco).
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

# Tabular: one-hot observations and no hidden layer, so every head is a table over the 104 cells; 4 options as in
# Bacon et al. (2017); the goal moves after 1000 episodes, and 5e5 steps give about 2000 episodes (suite options).
FourRooms-v0:
  n_envs: 1
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-3
  n_steps: 128
  batch_size: 32
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  env_kwargs:
    observation_type: onehot
  # options
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: false
  intra_option_values: false
  normalize_termination_advantage: false
  intra_option_clip: behaviour
  policy_kwargs: "dict(net_arch=[], ortho_init=False, termination_init=None, termination_lr_scale=1.0, deterministic_terminations='threshold', optimizer_kwargs=dict(eps=1e-05, foreach=True))"
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        schedule: inverse
        scale: 1.0
        smoothing: 0.0
