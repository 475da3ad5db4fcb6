# Candidate for LunarLander-v3: trial 29 of the Optuna study oc-lunarlander-v3-base
# (benchmarks/tuning/studies/oc-lunarlander-v3-base.db and .json: 37 trials, 22 COMPLETE, 13 PRUNED, 2 FAIL), the trial
# chosen with --trial 29 (the study's selected trial, 34, is in oc-lunarlander-v3-base.yml). Written by benchmarks/tune.py: the
# entry of hyperparams/option_critic.yml when the file was written, with the study's -params and the trial's
# parameters. Run on the env's benchmark budget:
#   python benchmarks/zoo_suite.py --suite candidates --env LunarLander-v3 --variants oc-lunarlander-v3-base-trial29
LunarLander-v3:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: MlpPolicy
  learning_rate: lin_0.0004623067684018695
  n_steps: 128
  batch_size: 256
  n_epochs: 20
  gamma: 0.996638280004994
  gae_lambda: 0.9966073798666834
  clip_range: 0.2
  ent_coef: 0.016081687133928917
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  callback: sb3_options.DeliberationCostCallback
  max_grad_norm: 1.4598690569445274
  policy_kwargs: 'dict(net_arch={''pi'': [256, 256], ''vf'': [256, 256]}, activation_fn=nn.ReLU, termination_lr_scale=0.7045448461066479)'
