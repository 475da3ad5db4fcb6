# Suite fallback_tuning: the fallback entry (PPO's zoo entry with the option defaults) on the paper's envs, where the
# option settings are chosen, against PPO's zoo entry, on PPO's budget: a change to the fallback is chosen here, so
# that suite own_env stays held out. What a variant sets, and how: benchmarks/zoo_suite.py, variants().
variants:
  fallback: {algo: option_critic, flexible: entry, conf: fallback}
  ppo: {algo: ppo, conf: ppo_zoo}
  # the termination head reading the policy latent detached (policy_kwargs detach_terminations): on own_env it removed
  # Pendulum-v1's failed seed; the fallback takes it only if it wins here
  fallback_detached_terminations:
    algo: option_critic
    flexible: entry
    conf: fallback
    policy_kwargs: {detach_terminations: true}
  # two options instead of four: on the held-out envs the fallback trails PPO where one option does not (the price of
  # the options); whether fewer of them keep most of the speed and the options
  fallback_two_options: {algo: option_critic, flexible: entry, conf: fallback, params: {num_options: 2}}
  # the terminations learning at a quarter of the other heads' rate (policy_kwargs termination_lr_scale): whether
  # terminations that move slower disturb the early learning less
  fallback_slow_terminations:
    algo: option_critic
    flexible: entry
    conf: fallback
    policy_kwargs: {termination_lr_scale: 0.25}
  # one option (PPO with an option value head): what the fallback trails PPO by where the options are not the cause
  fallback_one_option: {algo: option_critic, flexible: entry, conf: fallback, params: {num_options: 1}}
  # no deliberation cost (the original option-critic): whether the cost's margin on the terminations slows learning
  fallback_without_cost: {algo: option_critic, conf: fallback}
  # the greedy choice over options (epsilon 0): whether the random option choices slow learning
  fallback_greedy_choice: {algo: option_critic, flexible: entry, conf: fallback, params: {epsilon: 0.0}}
  # the terminations starting at 0.1 instead of 0.5 (policy_kwargs termination_init): fewer switches while the
  # options are still alike, so that the early learning runs as with one option
  fallback_termination_init_0.1:
    algo: option_critic
    flexible: entry
    conf: fallback
    policy_kwargs: {termination_init: 0.1}
