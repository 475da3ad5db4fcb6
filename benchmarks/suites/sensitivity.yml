# Suite sensitivity: the deliberation-cost sensitivity study, fixed costs against the flexible cost with each kappa
# rule (the default option_critic.yml; for CartPole-v1 and LunarLander-v3 the paper file).
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
variants:
  # fixed deliberation costs 0 (the original option-critic), 0.001, 0.01, 0.1 and 1
  fixed_0: {algo: option_critic, params: {deliberation_cost: 0.0}}
  fixed_0.001: {algo: option_critic, params: {deliberation_cost: 0.001}}
  fixed_0.01: {algo: option_critic, params: {deliberation_cost: 0.01}}
  fixed_0.1: {algo: option_critic, params: {deliberation_cost: 0.1}}
  fixed_1: {algo: option_critic, params: {deliberation_cost: 1.0}}
  # the flexible cost with each kappa rule
  flexible_duration: {algo: option_critic, flexible: duration}
  flexible_reselect: {algo: option_critic, flexible: reselect}
  flexible_literal: {algo: option_critic, flexible: literal}
