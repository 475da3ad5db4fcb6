# Suite "defaults" of benchmarks/zoo_suite.py: do the defaults learn? Each entry names only the policy and the budget,
# so the zoo builds OptionCritic (and PPO, from this same file) with their constructor defaults: no normalisation,
# one env. Pendulum-v1 is the exception: both get the zoo's PPO Pendulum hyperparameters (without gSDE, as when the
# suite was run), since neither learns Pendulum with the defaults in 100k steps.
CartPole-v1:
  policy: 'MlpPolicy'
  n_timesteps: 100000
HalfCheetah-v5:
  policy: 'MlpPolicy'
  n_timesteps: 200704  # 98 rollouts of 2048 steps
Pendulum-v1:
  policy: 'MlpPolicy'
  n_timesteps: 102400  # 25 rollouts of 4 x 1024 steps
  n_envs: 4
  n_steps: 1024
  gae_lambda: 0.95
  gamma: 0.9
  n_epochs: 10
  learning_rate: !!float 1e-3
Acrobot-v1:
  policy: 'MlpPolicy'
  n_timesteps: 100352  # 49 rollouts of 2048 steps
