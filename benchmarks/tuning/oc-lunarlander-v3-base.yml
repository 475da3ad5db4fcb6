# Candidate for LunarLander-v3: trial 34 of the Optuna study oc-lunarlander-v3-base
# (benchmarks/tuning/studies/oc-lunarlander-v3-base.db and .json: 37 trials, 22 COMPLETE, 13 PRUNED, 2 FAIL), the trial
# with the best final evaluation (ties: the best mean of its evaluations). Written by benchmarks/tune.py: the
# entry of hyperparams/option_critic.yml when the file was written, with the study's -params and the trial's
# parameters. Run on the env's benchmark budget:
#   python benchmarks/zoo_suite.py --suite candidates --env LunarLander-v3 --variants oc-lunarlander-v3-base
LunarLander-v3:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: MlpPolicy
  learning_rate: lin_0.00030558357537359827
  n_steps: 1024
  batch_size: 64
  n_epochs: 20
  gamma: 0.9987434336261527
  gae_lambda: 0.9844680536585645
  clip_range: 0.4
  ent_coef: 0.021292195989585035
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  callback: sb3_options.DeliberationCostCallback
  max_grad_norm: 1.7574025915822564
  policy_kwargs: 'dict(net_arch={''pi'': [256, 256], ''vf'': [256, 256]}, activation_fn=nn.ReLU, termination_lr_scale=0.9178503167179387)'
