# RL Zoo hyperparameters of sb3-options' OptionCritic, one entry per environment of the paper
# ("A Flexible Approach to Deliberation Cost in the Option-Critic Architecture", Section 5.1).
#
#   python -m rl_zoo3.train --algo option_critic --env CartPole-v1
#
# Every entry is the flexible deliberation cost of the paper (callback: sb3_options.DeliberationCostCallback).
# The other variants, from the command line (see docs/zoo.md):
#   original option-critic (Bacon et al. 2017):  -params callback:None
#   fixed cost (Harb et al. 2018):               -params callback:None deliberation_cost:0.02
#   flexible, another counting rule:             -params "callback:{'sb3_options.DeliberationCostCallback': dict(kappa_rule='reselect')}"
#
# From the paper: the budgets, and the learning rates of LunarLander and HalfCheetah. The paper counts
# episodes; n_timesteps is its episode budget times the maximum episode length (CartPole 1700 x 500, LunarLander
# 2000 x 1000, HalfCheetah 1000 x 1000), an upper bound on its protocol. CartPole-v1 and Ant-v5 are tuned, and
# CartPole-v1 and LunarLander-v3 have three keys that keep their options live (below); the
# paper's entries, and all of the paper's protocol, are in option_critic_paper.yml (-conf option_critic_paper.yml).
# Everything else is not given by the paper and is ours: PPO-style (PPOC) updates, as in the zoo's PPO files.

# Environments without an entry of their own (the zoo falls back to this, as for its PPO file): OptionCritic's
# defaults (PPO's, 4 options) with the flexible deliberation cost. Nothing here is tuned.
default:
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  callback: sb3_options.DeliberationCostCallback

# Tuned: trial 19 of the Optuna study oc-cartpole-v1 (benchmarks/tuning/studies/oc-cartpole-v1.db, .json), 72 trials
# run by two `rl_zoo3.train -optimize` workers at once on one PostgreSQL study (`python benchmarks/tune.py --env
# CartPole-v1 --study oc-cartpole-v1 --trials 120 -n 30000 -params n_envs:8`, stopped after 72), 30k steps a trial,
# objective the deterministic evaluation (10 episodes) at its end; trial 19 evaluated 500 at 10k, 20k and 30k steps (the
# first of the 12 trials that did: ties go to the lower trial number, benchmarks/tune.py). The paper's entry (lr 1e-4,
# 1 env, 2048-step rollouts) is in option_critic_paper.yml. One change from the trial: the learning rate decays linearly
# to 0 (lin_), as the zoo's PPO entry does. With the trial's constant rate, the paper's protocol (1700 episodes, seeds
# 0 and 1) collapsed after ~700 episodes: average training return 355.4 / 440.5, final evaluation 9.4 / 500; decayed,
# 459.1 / 467.6 and 500 / 500 (benchmarks/zoo_suite.py --suite table1_tuned, variants flexible_constant_lr, flexible).
# The last three keys are LunarLander's (below): with them both options stay live (43-57% of the training steps each,
# on every seed) and the paper's protocol gives 462.1 +/- 6.8 over seeds 0-9, every final evaluation 500, against
# 454.4 +/- 18.0 without them (their one option took 99.9-100% of the steps; +7.7 [-2.4, +21.0], higher on 7 of 10) and
# 456.3 for PPO's zoo entry (+5.8 [-1.1, +12.9]; suite table1_tuned, variant flexible_intra_normalized). The suite's
# `flexible` CartPole rows were run before they were added (each result file records its entry).
# batch_size 128 instead of the trial's 64 (half the gradient steps: the entry learnt fast, then dipped for a few
# hundred episodes on most seeds): chosen among four one-key changes on seeds 0-9 (463.2 there, +1.1 [-2.6, +4.7]
# against batch 64), then measured on fresh seeds 10-19: 466.6 against PPO's zoo entry's 457.7, +8.9 [+3.7, +14.6],
# higher on 8 of 10, every final evaluation 500 on all 20 seeds (suite table1_tuned, variant flexible_batch_128); at
# 150k steps 360.9 against PPO's 326.2, +34.7 [+15.8, +51.8], higher on 9 of 10 (suite steps, seeds 0-9), where
# batch 64 learns faster (381.3 against 357.7 on seeds 0-4).
CartPole-v1:
  n_envs: 8
  n_timesteps: !!float 8.5e5
  policy: 'MlpPolicy'
  learning_rate: lin_0.0015344944467203187
  n_steps: 32
  batch_size: 128
  n_epochs: 20
  gamma: 0.9993297235686782
  gae_lambda: 0.9992991355909357
  clip_range: 0.1
  ent_coef: 0.0012738143604370694
  max_grad_norm: 1.498797645472552
  num_options: 2
  epsilon: lin_0.005453175324970045
  termination_coef: 0.8860688272117774
  deliberation_cost: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU, termination_lr_scale=2.775131720959949)"
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  callback:
    - sb3_options.DeliberationCostCallback:
        kappa_rule: duration
        scale: 0.198708264332506

# 8 x 256 steps a rollout: the paper's budget is 2000 episodes (~170k steps while the lander still crashes), and
# 16 x 1024 steps a rollout gave only 10 updates in it (average training return -171.9, seed 0).
# The last three keys let the 4 options learn as fast as one (benchmarks/zoo_suite.py --suite steps, 300k steps, seeds
# 0-4, average training return): without them -141.3, with num_options=1 2.7, with them -2.9 (-5.6 [-55.3, +37.7]
# against one option: level; 4 options with at least 10% of the training steps on every seed); added one at a time:
# intra_option_policies -96.7, + intra_option_values -60.8, + normalize_termination_advantage -2.9
# (normalize_termination_advantage alone: -62.1). The suite's `flexible` LunarLander rows were run before they were
# added (each result file records its entry); its `flexible_intra_normalized` rows are this entry with n_epochs 4.
# n_epochs 5 (was 4): the study oc-lunarlander-v3-keys (benchmarks/tuning/studies/, 19 trials of 300k steps by two
# -optimize workers at once on one PostgreSQL study, and the entry enqueued as a reference trial with n_epochs 5, the
# sampler's nearest value) found nothing better than the reference (254.2 at 300k steps; best sampled trial 178.7).
# On the paper's protocol, seeds 0-9 (suite candidates, benchmarks/tuning/oc-lunarlander-v3-keys.yml): average
# training return 147.2 +/- 12.0 against 132.8 with n_epochs 4 (+14.4 [-2.2, +29.9], higher on 7 of 10: level), final
# evaluation 267.1 pooled against 257.5; PPO's zoo entry 93.5 (+53.7 [+35.7, +74.1]).
# The study oc-lunarlander-v3-base (37 trials of 200k steps, the PPO keys and network searched, the options held)
# found trials that evaluate higher at 200k steps (275.4, 231.2; the n_epochs-5 entry 133.6), but on the paper's protocol they
# average 58.8 (seed 0) and 113.1 / 44.1 (seeds 0, 1) over training against the n_epochs-5 entry's 154.2 / 163.1 (suite
# candidates, benchmarks/tuning/oc-lunarlander-v3-base*.yml; docs/benchmark.md). The study oc-lunarlander-v3-train-return
# (the same search, each trial's value its training episodes' average return over 200k steps; the n_epochs-5 entry -52.0, best
# trial 82.7) gave an entry that starts faster but averages 80.8 / 53.4 on the protocol (seeds 0, 1); the study
# oc-lunarlander-v3-long (600k-step trials; the n_epochs-5 entry 115.8) found that entry with a decaying rate at 134.6, which
# averages 111.8 / 97.2 on the protocol (seeds 0, 1, suite candidates oc-lunarlander-v3-long-trial1_700k), and that
# entry with n_epochs 10 at 187.3 (trial 9), now the entry: n_epochs 10 (was 5). On the paper's protocol, seeds 0-9
# (suite table1_tuned, flexible_n_epochs10): 160.8 +/- 13.5 against 147.2 with n_epochs 5 (+13.6 [+1.8, +26.6], higher
# on 7 of 10), final evaluation 271.3 pooled against 267.1; about 1.6x the wall time here. The study's best trial since
# (trial 19: this entry with lin_7e-4, 194.4) is level with it on the protocol (lin_ over 850k steps, variant
# flexible_lr_lin_850k: 161.6, +0.8 [-15.4, +16.5], 10 seeds), so the rate stays constant.
# termination_init 0.1 (the termination head's bias; was about 0.5, where early on an option is ended and re-chosen by a
# max over noisy option values every other step, and the lander hovers): at 300k steps (suite steps, seeds 0-19) the 4
# options average 46.3 against 29.8 without it and one option's 45.4 (+0.8 [-24.8, +26.9]: level, where without it
# they trail one option by 15.6); on the paper's protocol, seeds 0-9 (suite table1_tuned,
# flexible_n_epochs10_termination_init_0.1): 165.2 against 160.8 (+4.4 [-12.0, +19.1], higher on 6 of 10) and one
# option's 142.4, final evaluation 272.3 against 271.3, 4 live options in training on every seed, 2.6 in evaluation
# against 2.2. The suite's earlier LunarLander rows keep the old start (zoo_suite.LUNARLANDER_TERMINATION_INIT_HALF).
LunarLander-v3:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  learning_rate: !!float 7e-4  # paper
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
  policy_kwargs: "dict(termination_init=0.1)"
  callback: sb3_options.DeliberationCostCallback

# Tuned (benchmarks/tuning/ant_v5_shared_trunk.yml: evaluation 4055 / 2744 / 4674 on seeds 0-2 at 1M steps, against
# 3127 / 1950 / 3739 with separate 64x64 value and policy networks, ant_v5_no_contact_obs.yml; the candidates before
# it are in benchmarks/tuning/ and docs/benchmark.md): 8 envs, lr 3e-4 decayed linearly, one 64x64 trunk shared by
# the option values, terminations and intra-option policies (linear heads on it), initial std exp(-1), and the 27
# joint observations of Ant-v4 (include_cfrc_ext_in_observation: false drops the 78 contact forces Ant-v5 adds by
# default). The paper's Ant entry (lr 1e-4, 4000 episodes) is in option_critic_paper.yml.
# The last four keys keep the options alive (benchmarks/zoo_suite.py --suite mujoco, variant
# flexible_intra_normalized_own, seeds 0-2): 4 live options in training on every seed (the entry without them: one
# option takes 94% of the steps), evaluation 4512 / 4249 / 4730 against 4055 / 2744 / 4674 without them and 3405 /
# 3703 / 3567 for PPO on the same hyperparameters (ppo_entry), average training return 2679 / 2247 / 2618 against
# 2612 / 1579 / 2028 and 2001 / 2057 / 1821. Live options in the deterministic evaluation (beta > 0.5 ends an option):
# 3 / 2 / 1; ended at the median of their duration (deterministic_terminations="median", seeds 1-2): 3 / 2. The
# suite's `flexible` Ant rows were run before they were added (docs/benchmark.md).
Ant-v5:
  normalize: true
  env_kwargs:
    include_cfrc_ext_in_observation: false
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_rate: lin_3e-4
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  policy_kwargs: "dict(log_std_init=-1, shared_net_arch=[64, 64], net_arch=dict(pi=[], vf=[]))"
  intra_option_policies: true
  intra_option_values: true
  normalize_termination_advantage: true
  intra_option_clip: own
  callback: sb3_options.DeliberationCostCallback

HalfCheetah-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-4  # paper
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  policy_kwargs: "dict(log_std_init=-1, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  callback: sb3_options.DeliberationCostCallback

# Tabular: one-hot observations (the env's default) and no hidden layer, so every head is a table over the
# 104 cells; 4 options as in Bacon et al. (2017). The goal moves after 1000 episodes (the env's default).
# n_timesteps is ours: enough for about 2000 episodes once the options lead to the goal.
FourRooms-v0:
  n_envs: 1
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-3
  n_steps: 128
  batch_size: 32
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  num_options: 4
  epsilon: 0.05
  termination_coef: 1.0
  deliberation_cost: 0.0
  env_kwargs:
    observation_type: onehot
  policy_kwargs: "dict(net_arch=[], ortho_init=False)"
  callback: sb3_options.DeliberationCostCallback
