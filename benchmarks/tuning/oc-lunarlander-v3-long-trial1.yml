# Candidate for LunarLander-v3: trial 1 of the Optuna study oc-lunarlander-v3-long
# (benchmarks/tuning/studies/oc-lunarlander-v3-long.db and .json: 15 trials, 9 COMPLETE, 6 FAIL), the trial
# chosen with --trial 1 (the study's selected trial, 9, is in oc-lunarlander-v3-long.yml). Written by benchmarks/tune.py: the
# entry of hyperparams/option_critic.yml when the file was written, with the study's -params and the trial's
# parameters. Run on the env's benchmark budget:
#   python benchmarks/zoo_suite.py --suite candidates --env LunarLander-v3 --variants oc-lunarlander-v3-long-trial1
LunarLander-v3:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: MlpPolicy
  learning_rate: lin_0.002020964556958019
  n_steps: 8
  batch_size: 128
  n_epochs: 20
  gamma: 0.9976229042836455
  gae_lambda: 0.9975190970660449
  clip_range: 0.2
  ent_coef: 1.3419936015324527e-05
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  callback: sb3_options.DeliberationCostCallback
  max_grad_norm: 0.9336664859572932
  policy_kwargs: 'dict(net_arch={''pi'': [64, 64], ''vf'': [64, 64]}, activation_fn=nn.ReLU, termination_lr_scale=0.1805527030346763)'
