# Suite options: the option structure of the default Four-Rooms entry, variant by variant; the candidates against the
# option collapse join here, one change each.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
variants:
  original: {algo: option_critic}
  flexible: {algo: option_critic, flexible: entry}
  # the entry with one option (no choice, no termination): the steps to the goal and the recovery after the goal moves
  # of a flat agent with the same updates, the bar the options are to beat
  one_option: {algo: option_critic, flexible: entry, params: {num_options: 1}}
  # every option's value learns from each transition, weighted by its policy's agreement (OptionCritic docs)
  flexible_intra_values: {algo: option_critic, flexible: entry, params: {intra_option_values: true}}
  # more exploration over options: an option that runs more often gets its value corrected
  flexible_epsilon_0.2: {algo: option_critic, flexible: entry, params: {epsilon: 0.2}}
  # the flexible cost in reward units at a tenth and a fiftieth of the scale (eta = scale / (1 + kappa)): at 1 the
  # cost forbids terminating anywhere (the goal's reward is 1, the gaps between options a few hundredths); near the
  # gaps, an option would end only where another is clearly better (the fixed cost of 0.02 is one such point, without
  # the flexible kappa)
  flexible_scale_0.1: {algo: option_critic, flexible: entry, cost: {scale: 0.1}}
  flexible_scale_0.02: {algo: option_critic, flexible: entry, cost: {scale: 0.02}}
  # every option's policy learns from each transition (OptionCritic(intra_option_policies=True))
  flexible_intra_policies: {algo: option_critic, flexible: entry, params: {intra_option_policies: true}}
  # the three keys (every option's policy and value learn from each transition, the termination loss at the policy
  # loss's scale): what lets LunarLander's 4 options learn as fast as one (its entry since then; suite steps). Set on
  # top of the entry: where the entry has them already (LunarLander, CartPole; Ant with intra_option_clip "own" as
  # well since cc8a1a9) this is the shipped entry, not the keys alone
  flexible_intra_normalized:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true}
  # terminations starting at 0.1 instead of about 0.5 (policy_kwargs termination_init)
  flexible_termination_init_0.1: {algo: option_critic, flexible: entry, policy_kwargs: {termination_init: 0.1}}
  # terminations starting lower still: at 0.1 they were higher at the doorways than elsewhere but too low to end the
  # option there
  flexible_termination_init_0.05: {algo: option_critic, flexible: entry, policy_kwargs: {termination_init: 0.05}}
  # terminations starting at 0.1 and learning at 4x the rate: at 1x they end higher at the doorways than elsewhere
  # (ratio median 2.94) but below what ends an option there, so the same signal, followed faster
  flexible_termination_init_0.1_tls4:
    algo: option_critic
    flexible: entry
    policy_kwargs: {termination_init: 0.1, termination_lr_scale: 4.0}
  # both: the keys (the best steps to the goal and live options) with the low initial terminations (the best doorway
  # ratio)
  flexible_intra_normalized_termination_init_0.1:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true}
    policy_kwargs: {termination_init: 0.1}
  # the keys without the entropy bonus: ent_coef 0.01 keeps the tabular intra-option policies soft, and the steps to
  # the goal above the optimum (the keys' 24.1 against 15.0)
  flexible_intra_normalized_ent_0:
    algo: option_critic
    flexible: entry
    params:
      intra_option_policies: true
      intra_option_values: true
      normalize_termination_advantage: true
      ent_coef: 0.0
  # the learning rate at 1e-2 instead of 3e-3, on one option and on the keys without the entropy bonus: one option
  # reaches the goal in no fewer steps than the options (23.7 against 23.2), its curve still falling at the goal
  # change, so the entry's updates, not the options, may be what holds the steps above 20
  one_option_lr_0.01: {algo: option_critic, flexible: entry, params: {num_options: 1, learning_rate: 0.01}}
  flexible_intra_normalized_ent_0_lr_0.01:
    algo: option_critic
    flexible: entry
    params:
      intra_option_policies: true
      intra_option_values: true
      normalize_termination_advantage: true
      ent_coef: 0.0
      learning_rate: 0.01
  # the keys at 1e-2 with the entropy bonus kept: without it they reach 18.8 steps but recover in 470 episodes
  # (deterministic tabular policies adapt slowly), with it at 3e-3 they recover in 227 and the flexible entry at 1e-2
  # in 124: one change from the keys without the bonus, towards both targets
  flexible_intra_normalized_lr_0.01:
    algo: option_critic
    flexible: entry
    params:
      intra_option_policies: true
      intra_option_values: true
      normalize_termination_advantage: true
      learning_rate: 0.01
  # the original option-critic and the default entry at that learning rate: the recovery target is relative to the
  # original's, so a learning rate is weighed as a default only with both rows on it
  original_lr_0.01: {algo: option_critic, params: {learning_rate: 0.01}}
  flexible_lr_0.01: {algo: option_critic, flexible: entry, params: {learning_rate: 0.01}}
  # at 1e-2 the flexible entry recovers in half the original's episodes (median 124 against 290) but its terminations
  # do not mark the doorways (ratio 0.85); terminations starting at 0.1 gave the best doorway ratio at 3e-3 (median
  # 2.94): both on the flexible entry
  flexible_lr_0.01_termination_init_0.1:
    algo: option_critic
    flexible: entry
    params: {learning_rate: 0.01}
    policy_kwargs: {termination_init: 0.1}
  # a Boltzmann policy over options instead of the epsilon-greedy one: options whose values are close run about as
  # often, so each gets its value corrected (T in value units, at the gaps here: a few hundredths)
  flexible_boltzmann_0.05:
    algo: option_critic
    flexible: entry
    params: {epsilon: 0.0}
    policy_kwargs: {option_temperature: 0.05}
  # a hidden layer of 16 units between the one-hot cells and the heads (policy_kwargs net_arch=[16] instead of []):
  # every option's policy and termination then read the same 16 features of the 104 cells, so no option can represent
  # a whole route on its own, as with the tabular heads. The original with it too (the recovery target is relative to
  # the original's), the bar (one option), and the keys (3 live options on the tabular heads, where the flexible entry
  # with the hidden layer keeps 1.4 in evaluation)
  flexible_hidden_16: {algo: option_critic, flexible: entry, policy_kwargs: {net_arch: [16]}}
  original_hidden_16: {algo: option_critic, policy_kwargs: {net_arch: [16]}}
  one_option_hidden_16:
    algo: option_critic
    flexible: entry
    params: {num_options: 1}
    policy_kwargs: {net_arch: [16]}
  flexible_intra_normalized_hidden_16:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true, normalize_termination_advantage: true}
    policy_kwargs: {net_arch: [16]}
  # the rest of the paper's Figure 1 protocol on Four-Rooms: a fixed deliberation cost, and the three costs with the
  # terminations learning at a quarter of the rate
  fixed_0.02: {algo: option_critic, params: {deliberation_cost: 0.02}}
  original_tls0.25: {algo: option_critic, policy_kwargs: {termination_lr_scale: 0.25}}
  flexible_tls0.25: {algo: option_critic, flexible: entry, policy_kwargs: {termination_lr_scale: 0.25}}
  fixed_0.02_tls0.25:
    algo: option_critic
    params: {deliberation_cost: 0.02}
    policy_kwargs: {termination_lr_scale: 0.25}
  # interest functions (Khetarpal et al. 2020, policy_kwargs interest_functions) from a uniform start, with a soft
  # policy over options for the interest to reweight (Boltzmann at the temperature of flexible_boltzmann_0.05)
  flexible_interest_boltzmann_0.05:
    algo: option_critic
    flexible: entry
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
  # interest functions on the entry's epsilon-greedy choice: the interest can only share out epsilon there
  flexible_interest: {algo: option_critic, flexible: entry, policy_kwargs: {interest_functions: true}}
  # the option-weighted multi-update (Klissarov & Precup 2021; OptionCritic(option_weighted_updates=eta)): every option
  # learns from each transition weighted by the probability that it is the option in force, mixing probability 0.5
  flexible_option_weighted_0.5: {algo: option_critic, flexible: entry, params: {option_weighted_updates: 0.5}}
  # the same at mixing 0.9: the option-weighted update on nine transitions in ten, the in-force update on the rest
  flexible_option_weighted_0.9: {algo: option_critic, flexible: entry, params: {option_weighted_updates: 0.9}}
  # mixing 0.9 with the flexible cost at 0.02 of its scale: options that end often, so that the update's weight on
  # the option that would take over has hand-overs to learn from
  flexible_option_weighted_0.9_scale_0.02:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9}
  # the closest form to the criteria (mixing 0.9, the cost at 0.02) with what learns the goal within 20 steps on the
  # other forms, one at a time: a hidden layer of 16 under the tabular heads, and the learning rate at 1e-2; across the
  # variants these learn fast and recover slowly (figures/specialisation.png), the multi-update recovers fastest
  flexible_option_weighted_0.9_scale_0.02_hidden_16:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9}
    policy_kwargs: {net_arch: [16]}
  flexible_option_weighted_0.9_scale_0.02_lr_0.01:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9, learning_rate: 0.01}
  # the hidden layer of 16 (steps to the goal within 20) with the learning rate at 1e-2 (3.65 live options): whether
  # the two criteria each met on one of them hold together
  flexible_option_weighted_0.9_scale_0.02_hidden_16_lr_0.01:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9, learning_rate: 0.01}
    policy_kwargs: {net_arch: [16]}
  # 8 options instead of 4 under the closest form (mixing 0.9, the cost at 0.02): whether options that each cover
  # less of the grid keep to a room
  flexible_option_weighted_0.9_scale_0.02_options_8:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9, num_options: 8}
  # the 8 options (live, recovery) with the hidden layer of 16 (steps to the goal): whether the three hold together
  flexible_option_weighted_0.9_scale_0.02_options_8_hidden_16:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9, num_options: 8}
    policy_kwargs: {net_arch: [16]}
  # the two mechanisms together: the interest functions (uniform start, Boltzmann choice) under the multi-update at
  # mixing 0.9 with the cost at 0.02, the form with the most live options and the fastest recovery
  flexible_option_weighted_0.9_scale_0.02_interest_boltzmann_0.05:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 0.9}
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
  # the same at mixing 1: the option-weighted update on every transition
  flexible_option_weighted_1.0_scale_0.02:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    params: {option_weighted_updates: 1.0}
  # the interest functions of flexible_interest_boltzmann_0.05 from a seeded start instead of the uniform one: each
  # option's interest 0.9 in one room and 0.1 in the others (benchmarks/seeded_interest.py), then learned
  flexible_interest_boltzmann_0.05_seeded:
    algo: option_critic
    flexible: entry
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
    callbacks: [{seeded_interest.SeededRoomInterest: {high: 0.9, low: 0.1}}]
  # the flexible cost at a fiftieth of its scale under the interest functions: at scale 1 no option ends anywhere (one
  # option runs each greedy episode whatever its interest), at 0.02 options end often (flexible_scale_0.02) and the
  # choice that follows, weighted by the interest, can hand over to the option interested in the next room
  flexible_interest_boltzmann_0.05_seeded_scale_0.02:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
    callbacks: [{seeded_interest.SeededRoomInterest: {high: 0.9, low: 0.1}}]
  # the seeded interest held at its start (no interest learning) with the cost at 0.02: whether the options hand over
  # at the doorways when the interest cannot spread, so that the interest loss and the terminations are told apart
  flexible_interest_boltzmann_0.05_seeded_frozen_scale_0.02:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
    callbacks: [{seeded_interest.SeededRoomInterest: {high: 0.9, low: 0.1, frozen: true}}]
  # the held room interest with the cost at 0.2: options that last longer than at 0.02 and still end, to see whether
  # the terminations move to the doorways once each option keeps to its room
  flexible_interest_boltzmann_0.05_seeded_frozen_scale_0.2:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.2}
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
    callbacks: [{seeded_interest.SeededRoomInterest: {high: 0.9, low: 0.1, frozen: true}}]
  # the same from the uniform start, where the interest has to find the rooms itself
  flexible_interest_boltzmann_0.05_scale_0.02:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
  # the same with the interest learning at a quarter of the other heads' pace (benchmarks/interest_rate.py): whether
  # interest that follows the values more slowly lets the values divide the rooms first
  flexible_interest_boltzmann_0.05_scale_0.02_slow_interest_0.25:
    algo: option_critic
    flexible: entry
    cost: {scale: 0.02}
    policy_kwargs: {interest_functions: true, option_temperature: 0.05}
    callbacks: [{interest_rate.SlowInterest: {scale: 0.25}}]
