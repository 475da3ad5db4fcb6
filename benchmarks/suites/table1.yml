# Suite table1: the paper's protocol (Section 5.1): -conf option_critic_paper.yml (its learning rates) and its episode
# budgets, the original option-critic and the flexible deliberation cost; PPO and A2C (the zoo's hyperparameters) on
# the same episode budget.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
variants:
  original: {algo: option_critic, conf: option_critic_paper.yml}
  flexible: {algo: option_critic, flexible: duration, conf: option_critic_paper.yml}
  ppo: {algo: ppo}
  a2c: {algo: a2c}
