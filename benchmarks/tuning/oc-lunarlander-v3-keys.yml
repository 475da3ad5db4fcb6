# Candidate for LunarLander-v3: trial 8 of the Optuna study oc-lunarlander-v3-keys
# (benchmarks/tuning/studies/oc-lunarlander-v3-keys.db and .json: 19 trials, 14 COMPLETE, 3 PRUNED, 2 FAIL), the trial
# with the best final evaluation (ties: the best mean of its evaluations). Written by benchmarks/tune.py: the
# entry of hyperparams/option_critic.yml when the file was written, with the study's -params and the trial's
# parameters. Run on the env's benchmark budget:
#   python benchmarks/zoo_suite.py --suite candidates --env LunarLander-v3 --variants oc-lunarlander-v3-keys
# Trial 8 is the reference enqueued into the study (optuna's enqueue_trial; its user attribute says so): the shipped
# entry in the sampler's parameters, except n_epochs 5 (the sampler offers 1, 5, 10 and 20; the entry has 4). Every
# other key below equals the shipped entry's (max_grad_norm, net_arch, activation and termination_lr_scale are the
# defaults written out, the callback's kappa_rule and scale too). It evaluated 157 / 224 / 176 / 254 at 75k / 150k /
# 225k / 300k steps; the best sampled trial, 11, 179.
LunarLander-v3:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: MlpPolicy
  learning_rate: 0.0007
  n_steps: 256
  batch_size: 64
  n_epochs: 5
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
  callback:
  - sb3_options.DeliberationCostCallback:
      kappa_rule: duration
      scale: 1.0
  max_grad_norm: 0.5
  policy_kwargs: 'dict(net_arch={''pi'': [64, 64], ''vf'': [64, 64]}, activation_fn=nn.Tanh, termination_lr_scale=1.0)'
