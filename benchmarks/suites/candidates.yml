# Suite candidates: the candidate entries of benchmarks/tuning/ (one hyperparameter file each, its reason in its header),
# on the budget of the env's other results: the paper's episodes on CartPole-v1 and LunarLander-v3, 1M steps on
# HalfCheetah-v5 and Ant-v5.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
# Two variants for each file of benchmarks/tuning/ with an entry for the env ({name}: the file's name), first: the file's
# entry with its flexible cost, and without a cost
each_tuning_file:
  "{name}": {algo: option_critic, flexible: entry}
  "{name}_original": {algo: option_critic}
variants:
  # the long study's trial decayed the learning rate (lin_) over the trial's 600k steps; on the protocol's step cap (2000
  # episodes x 1000 steps) the same schedule is still at 3/4 when the 2000 episodes end (seeds 0-1: 59.9 and 63.7,
  # returns falling back after episode 500 as with a constant rate). Capped at 700k steps, about where the 2000
  # episodes end, the rate decays as in the trial (a run that gets there first ends short of them)
  oc-lunarlander-v3-long-trial1_700k:
    algo: option_critic
    flexible: entry
    tuning_file: oc-lunarlander-v3-long-trial1.yml
    steps: 700000
    envs: [LunarLander-v3]
