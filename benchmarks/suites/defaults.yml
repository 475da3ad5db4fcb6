# Suite defaults: do the defaults learn? benchmarks/defaults.yml names only the policy and the budget, so the zoo
# builds OptionCritic and PPO with their constructor defaults; random evaluates uniform actions.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
variants:
  flexible: {algo: option_critic, flexible: duration, conf: benchmarks/defaults.yml}
  # the constructor's defaults before 0.3.0: the three intra-option keys off (the option-critic of the papers)
  flexible_without_keys:
    algo: option_critic
    flexible: duration
    conf: benchmarks/defaults.yml
    params: {intra_option_policies: false, intra_option_values: false, normalize_termination_advantage: false, intra_option_clip: behaviour}
  ppo: {algo: ppo, conf: benchmarks/defaults.yml}
  # the constructor's defaults with the three intra-option keys and the own-ratio clip written out (the settings the
  # constructor defaults to since 0.3.0, run before it did)
  flexible_keys:
    algo: option_critic
    flexible: duration
    conf: benchmarks/defaults.yml
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true, intra_option_clip: own}
  # uniform actions, no training
  random: {algo: random, conf: benchmarks/defaults.yml}
