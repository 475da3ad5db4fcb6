# Suite own_env: environments that option_critic.yml has no entry for (nothing tuned on them), on PPO's zoo budget:
# OptionCritic through the zoo plugin's fallback entry (PPO's entry with the option defaults) against PPO's zoo entry.
# What a variant sets, and how: benchmarks/zoo_suite.py, variants(). Its result files name it: keep a name that has results.
variants:
  fallback: {algo: option_critic, flexible: entry}
  ppo: {algo: ppo, conf: ppo_zoo}
  # the fallback without the three intra-option keys and the own-ratio clip (OptionCritic's constructor defaults for
  # them): whether the keys should become the constructor's defaults too (Pendulum-v1's runs are without gSDE, as
  # fallback_without_sde's)
  fallback_without_keys:
    algo: option_critic
    flexible: entry
    params: {intra_option_policies: false, intra_option_values: false, normalize_termination_advantage: false, intra_option_clip: behaviour}
  # the fallback without PPO's gSDE (use_sde false), as it was before OptionCritic took gSDE
  fallback_without_sde: {algo: option_critic, flexible: entry, params: {use_sde: false}, envs: [Pendulum-v1]}
  # PPO's zoo entry without gSDE (use_sde false), as the fallback was before it took gSDE: how much of PPO's lead it
  # explains
  ppo_without_sde: {algo: ppo, conf: ppo_zoo, params: {use_sde: false}, envs: [Pendulum-v1]}
  # the fallback with one option: whether what it trails PPO by is the options' or the rest of OptionCritic's (one
  # option is PPO with an option value head and the termination terms)
  fallback_one_option:
    algo: option_critic
    flexible: entry
    params: {num_options: 1}
    envs: [Pendulum-v1, Swimmer-v5, LunarLanderContinuous-v3]
  # the fallback with the termination head reading the policy latent detached (policy_kwargs detach_terminations):
  # whether the termination loss's gradient into the policy's layers is what degrades Pendulum-v1's late training,
  # and what it does on every held-out env (a candidate for the fallback, chosen on suite fallback_tuning alone)
  fallback_detached_terminations:
    algo: option_critic
    flexible: entry
    policy_kwargs: {detach_terminations: true}
