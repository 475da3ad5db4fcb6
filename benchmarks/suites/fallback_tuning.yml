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
