# Suite steps: the tuned entry against PPO's zoo entry at a fixed step budget (CartPole-v1 150k, LunarLander-v3 300k).
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
# Settings of the shipped entry from before it changed, kept by the variants measured on it (set under their own).
pins:
  # CartPole-v1's entry had batch_size 64 until the fresh seeds 10-19 chose 128 (table1_tuned, flexible_batch_128): the
  # variants measured on it keep 64, so that they rerun to their committed numbers
  - env: CartPole-v1
    params: {batch_size: 64}
    variants: [flexible_intra_normalized]
  # LunarLander-v3's entry started its terminations at about 0.5 until the paper's protocol chose 0.1 (table1_tuned,
  # flexible_n_epochs10_termination_init_0.1): the 4-option variants measured on it keep that start (the one-option
  # rows need no pin: with one option the start changes nothing but the head's own bias, tests/test_option_critic.py)
  - env: LunarLander-v3
    policy_kwargs: {termination_init: null}
    variants: [
      flexible, flexible_n_epochs5, flexible_n_epochs10, flexible_intra_policies, flexible_intra,
      flexible_normalized, flexible_intra_normalized, flexible_intra_normalized_own, flexible_n_epochs10_detached,
      flexible_n_epochs10_epsilon_lin, flexible_n_epochs10_own
    ]
variants:
  flexible: {algo: option_critic, flexible: entry}
  ppo: {algo: ppo}
  one_option: {algo: option_critic, flexible: entry, params: {num_options: 1}}
  ppo_entry: {algo: ppo, conf: ppo_entry}
  # n_epochs pinned at 5, LunarLander's shipped value since the study oc-lunarlander-v3-keys (the rows above ran with
  # 4): the shipped LunarLander entry, it with one option, and PPO on its hyperparameters
  flexible_n_epochs5: {algo: option_critic, flexible: entry, params: {n_epochs: 5}}
  one_option_n_epochs5: {algo: option_critic, flexible: entry, params: {num_options: 1, n_epochs: 5}}
  ppo_entry_n_epochs5: {algo: ppo, params: {n_epochs: 5}, conf: ppo_entry}
  # ... and with n_epochs 10, the shipped value since the study oc-lunarlander-v3-long
  flexible_n_epochs10: {algo: option_critic, flexible: entry, params: {n_epochs: 10}}
  one_option_n_epochs10: {algo: option_critic, flexible: entry, params: {num_options: 1, n_epochs: 10}}
  ppo_entry_n_epochs10: {algo: ppo, params: {n_epochs: 10}, conf: ppo_entry}
  # every option's policy learns from each transition (OptionCritic(intra_option_policies=True))
  flexible_intra_policies: {algo: option_critic, flexible: entry, params: {intra_option_policies: true}}
  # every option's policy and value learn from each transition (intra_option_policies and intra_option_values)
  flexible_intra:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: true, intra_option_values: true}
  # the termination loss at the policy loss's scale (OptionCritic(normalize_termination_advantage=True))
  flexible_normalized: {algo: option_critic, flexible: entry, params: {normalize_termination_advantage: true}}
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
  # CartPole's entry with half its gradient steps (table1_tuned's flexible_batch_128) at the fixed budget
  flexible_batch_128: {algo: option_critic, flexible: entry, params: {batch_size: 128}, envs: [CartPole-v1]}
  # LunarLander's n_epochs-10 entry with the termination head on the policy latent detached: at 300k steps the 4
  # options train below one (seeds 0-4), and the termination loss's gradient into the layers the intra-option policies
  # share is the one part of their update that one option does not have
  flexible_n_epochs10_detached:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10}
    policy_kwargs: {detach_terminations: true}
    envs: [LunarLander-v3]
  # three candidates against the hovering that makes the options' episodes 251-750 longer than one option's, one
  # change each on the n_epochs-10 entry. The exploration over options decaying linearly to 0 over the 300k steps (the
  # entry's 0.05 at the start), so that late in the budget a landing is not broken by a uniform option choice
  flexible_n_epochs10_epsilon_lin:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10, epsilon: lin_0.05}
    envs: [LunarLander-v3]
  # PPO's clip on each option's own ratio (intra_option_clip "own"): level with the behaviour ratio at n_epochs 4
  # (flexible_intra_normalized_own), but with 10 epochs the other options' heads go further from where the behaviour
  # ratio's clip holds them, and the gap to one option grew with the epochs (4: -5.6, 5: -3.8, 10: -29.0 on seeds 0-4)
  flexible_n_epochs10_own:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10, intra_option_clip: own}
    envs: [LunarLander-v3]
  # the terminations starting at 0.1 instead of about 0.5, so that early on an option is not ended and re-chosen (a
  # max over noisy option values) every other step (also in table1_tuned, on the protocol)
  flexible_n_epochs10_termination_init_0.1:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10}
    policy_kwargs: {termination_init: 0.1}
    envs: [LunarLander-v3]
  # ... with the exploration over options decaying as in flexible_n_epochs10_epsilon_lin (the second best candidate on
  # its own): does it add to the terminations' start?
  flexible_n_epochs10_termination_init_0.1_epsilon_lin:
    algo: option_critic
    flexible: entry
    params: {n_epochs: 10, epsilon: lin_0.05}
    policy_kwargs: {termination_init: 0.1}
    envs: [LunarLander-v3]
