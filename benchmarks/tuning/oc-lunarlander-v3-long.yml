# Candidate for LunarLander-v3: trial 19 of the Optuna study oc-lunarlander-v3-long
# (benchmarks/tuning/studies/oc-lunarlander-v3-long.db and .json: 23 trials, 15 COMPLETE, 6 FAIL, 2 PRUNED), the trial
# with the best average return of its training episodes (the study's objective). Written by benchmarks/tune.py: the
# entry of hyperparams/option_critic.yml when the file was written, with the study's -params and the trial's
# parameters. Run on the env's benchmark budget:
#   python benchmarks/zoo_suite.py --suite candidates --env LunarLander-v3 --variants oc-lunarlander-v3-long
LunarLander-v3:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: MlpPolicy
  learning_rate: lin_0.0007
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.01
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  callback: sb3_options.DeliberationCostCallback
  max_grad_norm: 0.5
  policy_kwargs: 'dict(net_arch={''pi'': [64, 64], ''vf'': [64, 64]}, activation_fn=nn.Tanh, termination_lr_scale=1.0)'
