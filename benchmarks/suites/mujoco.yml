# Suite mujoco: HalfCheetah-v5 and Ant-v5 on the shipped entries at their 1M steps; PPO with the same hyperparameters
# and network.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
variants:
  original: {algo: option_critic}
  flexible: {algo: option_critic, flexible: entry}
  one_option: {algo: option_critic, flexible: entry, params: {num_options: 1}}
  ppo_entry: {algo: ppo, conf: ppo_entry}
  # one option on ppo_entry's network (Ant: one option was ahead of PPO on every seed, and their networks were the one
  # difference left, the trunk shared by value and policy against PPO's two copies of it)
  one_option_separate_networks:
    algo: option_critic
    flexible: entry
    params: {num_options: 1}
    separate_networks: true
  # 4 options whose terminations do not learn (termination_coef 0) and start at 0.01, so that options last about 100
  # steps as the flexible entry's learnt ones do (141 on HalfCheetah): the flexible entry's options collapse onto one
  # and still train ~2000 above one option there; this tells the termination gradient into the policy latent (absent
  # here) from the switching among 4 option heads (present here)
  termination_fixed_0.01:
    algo: option_critic
    flexible: entry
    params: {termination_coef: 0.0}
    policy_kwargs: {termination_init: 0.01}
  # the entry with the termination head on the policy latent detached (policy_kwargs detach_terminations):
  # terminations that do not learn fall below one option (termination_fixed_0.01), so this tells the termination
  # loss's gradient into the policy network from what the learnt terminations do
  flexible_detached_terminations: {algo: option_critic, flexible: entry, policy_kwargs: {detach_terminations: true}}
  # the three keys (every option's policy and value learn from each transition, the termination loss at the policy
  # loss's scale): what lets LunarLander's 4 options learn as fast as one (its entry since then; suite steps). Set on
  # top of the entry: where the entry has them already (LunarLander, CartPole; Ant with intra_option_clip "own" as
  # well since cc8a1a9) this is the shipped entry, not the keys alone
  flexible_intra_normalized:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true}
  # the three keys and PPO's clip on each option's own ratio (OptionCritic(intra_option_clip="own")): with Gaussian
  # policies the other options' ratios to the option in force are far outside the clip range
  flexible_intra_normalized_own:
    algo: option_critic
    flexible: entry
    params:
      intra_option_policies: true
      intra_option_values: true
      normalize_termination_advantage: true
      intra_option_clip: own
  # the keys with the terminations starting at 0.1 (LunarLander's entry has both): the keys keep 2-3 options live in
  # evaluation but learn slower early than the collapsed entry (1570 against 2859 in the second tenth of the 1M steps
  # on HalfCheetah), whose options switch every ~2 steps at first (beta about 0.5) as the keys' do
  flexible_intra_normalized_termination_init_0.1:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true}
    policy_kwargs: {termination_init: 0.1}
  # the option-weighted multi-update (Klissarov & Precup 2021) at mixing 0.9 with the flexible cost at 0.02 of its
  # scale, on top of the shipped entry: the closest form to the specialisation criteria on Four-Rooms (3.1 live options
  # in evaluation, recovery median 111.5, suite options), here for whether it keeps options live without the return
  flexible_option_weighted_0.9_scale_0.02:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9}
    envs: [HalfCheetah-v5]
  # the same on Ant-v5, whose entry has the intra-option keys: the multi-update weighs every option's policy and value
  # update in place of the keys' weights (the two do not combine), the termination loss still normalised
  flexible_option_weighted_0.9_scale_0.02_in_place_of_keys:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params:
      option_weighted_updates: 0.9
      intra_option_policies: false
      intra_option_values: false
      intra_option_clip: behaviour  # with the multi-update every option's ratio is clipped to its own anyway
    envs: [Ant-v5]
  # the flexible cost at 0.02 of its scale alone: what the multi-update's rows owe to the cost's scale
  flexible_scale_0.02: {algo: option_critic, flexible: entry, cost: {scale: 0.02}}
  # the multi-update with the cost at 0.2 of its scale on HalfCheetah-v5: between the entry's scale, whose options
  # collapse onto one, and 0.02, whose options stay live at a lower return
  flexible_option_weighted_0.9_scale_0.2:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.2}
    params: {option_weighted_updates: 0.9}
    envs: [HalfCheetah-v5]
  # at 0.05 and 0.1 of its scale: the options at 0.2 collapse onto one as the entry's do
  flexible_option_weighted_0.9_scale_0.05:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.05}
    params: {option_weighted_updates: 0.9}
    envs: [HalfCheetah-v5]
  flexible_option_weighted_0.9_scale_0.1:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.1}
    params: {option_weighted_updates: 0.9}
    envs: [HalfCheetah-v5]
  # at 0.15: between 0.1, whose options stay live below PPO's return, and 0.2, whose options collapse onto one
  flexible_option_weighted_0.9_scale_0.15:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.15}
    params: {option_weighted_updates: 0.9}
    envs: [HalfCheetah-v5]
