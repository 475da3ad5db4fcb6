# Suite table1_tuned: table1's protocol (the paper's episode budgets) on the default option_critic.yml, whose CartPole
# and LunarLander entries come from the Optuna studies of benchmarks/tune.py.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
# Settings of the shipped entry from before it changed, kept by the variants measured on it (set under their own).
pins:
  # CartPole-v1's entry had batch_size 64 until the fresh seeds 10-19 chose 128 (table1_tuned, flexible_batch_128): the
  # variants measured on it keep 64, so that they rerun to their committed numbers
  - env: CartPole-v1
    params: {batch_size: 64}
    variants: [flexible_intra_normalized, flexible_clip_lin, flexible_gamma_0.98_gae_0.8]
  # LunarLander-v3's entry started its terminations at about 0.5 until the paper's protocol chose 0.1 (table1_tuned,
  # flexible_n_epochs10_termination_init_0.1): the 4-option variants measured on it keep that start (the one-option
  # rows need no pin: with one option the start changes nothing but the head's own bias, tests/test_option_critic.py)
  - env: LunarLander-v3
    policy_kwargs: {termination_init: null}
    variants: [
      original, flexible, flexible_constant_lr, flexible_intra_normalized, flexible_n_epochs10, original_n_epochs10,
      flexible_lr_lin_850k
    ]
variants:
  original: {algo: option_critic}
  flexible: {algo: option_critic, flexible: entry}
  one_option: {algo: option_critic, flexible: entry, params: {num_options: 1}}
  ppo_entry: {algo: ppo, conf: ppo_entry}
  # the entry with its learning rate held constant at its initial value (CartPole: the study's trial as is)
  flexible_constant_lr: {algo: option_critic, flexible: entry, lr_schedule: constant}
  # the keys that keep the options alive (suite steps): both entries have them now; CartPole's rows before that
  flexible_intra_normalized:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true}
  # the entry's clip range decaying linearly to 0 as its learning rate does (PPO's zoo entry: lin_0.2): the entry's
  # return dips by up to 150 for a few hundred episodes mid-run on most seeds, after reaching 500
  flexible_clip_lin: {algo: option_critic, flexible: entry, params: {clip_range: lin_0.1}, envs: [CartPole-v1]}
  # PPO's zoo entry's discount and GAE (the tuned entry's 0.9993 / 0.9993 give advantages over hundreds of steps,
  # mostly noise once every episode reaches 500, and normalised to unit scale): the dips stayed with the clip range
  # decaying (seeds 0-1 456.4 / 470.4 against the entry's 462.6 / 470.4)
  flexible_gamma_0.98_gae_0.8:
    algo: option_critic
    flexible: entry
    params: {gamma: 0.98, gae_lambda: 0.8}
    envs: [CartPole-v1]
  # a quarter of the gradient steps per rollout (PPO's zoo entry: batch 256, 20 epochs): the dips were worse with
  # PPO's discount (seeds 0-1 405.5 / 384.2)
  flexible_batch_256: {algo: option_critic, flexible: entry, params: {batch_size: 256}, envs: [CartPole-v1]}
  # half the gradient steps: batch 256 removed the dips but learnt slower at first (seeds 0-1 450.5 / 458.4)
  flexible_batch_128: {algo: option_critic, flexible: entry, params: {batch_size: 128}, envs: [CartPole-v1]}
  # the price of options on that shipped entry: one option, and PPO on its hyperparameters (batch_size pinned, as the
  # rows above; the one_option and ppo_entry rows ran on the entry before its keys)
  one_option_batch_128:
    algo: option_critic
    flexible: entry
    params: {num_options: 1, batch_size: 128}
    envs: [CartPole-v1]
  ppo_entry_batch_128: {algo: ppo, params: {batch_size: 128}, conf: ppo_entry, envs: [CartPole-v1]}
  # ... and the original option-critic (no deliberation cost) on it, for Table 1's flexible-minus-original pair
  original_batch_128: {algo: option_critic, params: {batch_size: 128}, envs: [CartPole-v1]}
  # the price of options on LunarLander's shipped entry (n_epochs 5 since the study oc-lunarlander-v3-keys, whose
  # candidate rows are that entry with the flexible cost; the one_option and ppo_entry rows ran with 4)
  one_option_n_epochs5:
    algo: option_critic
    flexible: entry
    params: {num_options: 1, n_epochs: 5}
    envs: [LunarLander-v3]
  ppo_entry_n_epochs5: {algo: ppo, params: {n_epochs: 5}, conf: ppo_entry, envs: [LunarLander-v3]}
  # the entry with 10 epochs instead of 5 (the study oc-lunarlander-v3-long's trial 9, one change enqueued: 187.3 over
  # its 600k steps against the entry's 115.8 as trial 0, on each trial's own seed)
  flexible_n_epochs10: {algo: option_critic, flexible: entry, params: {n_epochs: 10}, envs: [LunarLander-v3]}
  # ... the shipped entry since, with one option, and PPO on its hyperparameters (n_epochs pinned likewise)
  one_option_n_epochs10:
    algo: option_critic
    flexible: entry
    params: {num_options: 1, n_epochs: 10}
    envs: [LunarLander-v3]
  ppo_entry_n_epochs10: {algo: ppo, params: {n_epochs: 10}, conf: ppo_entry, envs: [LunarLander-v3]}
  original_n_epochs10: {algo: option_critic, params: {n_epochs: 10}, envs: [LunarLander-v3]}
  # the n_epochs-10 entry with its learning rate decaying linearly to 0 (study oc-lunarlander-v3-long, trial 19, one
  # change enqueued: 194.4 over its 600k steps against 187.3 for trial 9, the entry). Over the protocol's step cap
  # (2000 episodes x 1000 steps) it would still be at 2/3 when the episodes end; the entry's 2000 episodes took
  # 598k-807k steps (10 seeds), so the rate decays over 850k steps instead
  flexible_lr_lin_850k:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10, learning_rate: lin_7e-4}
    steps: 850000
    envs: [LunarLander-v3]
  # ... with one option, and PPO on its hyperparameters (the same schedule, the same cap)
  one_option_lr_lin_850k:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10, learning_rate: lin_7e-4, num_options: 1}
    steps: 850000
    envs: [LunarLander-v3]
  ppo_entry_lr_lin_850k:
    algo: ppo
    params: {n_epochs: 10, learning_rate: lin_7e-4}
    conf: ppo_entry
    steps: 850000
    envs: [LunarLander-v3]
  # the n_epochs-10 entry with its terminations starting at 0.1 (suite steps' best candidate against the hovering at
  # 300k steps) on the paper's protocol
  flexible_n_epochs10_termination_init_0.1:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10}
    policy_kwargs: {termination_init: 0.1}
    envs: [LunarLander-v3]
  # ... and the original option-critic on it, for Table 1's flexible-minus-original pair on that entry
  original_n_epochs10_termination_init_0.1:
    algo: option_critic
    params: {n_epochs: 10}
    policy_kwargs: {termination_init: 0.1}
    envs: [LunarLander-v3]
