"""
How much a finished run's options learn from each other's steps: its final model acts as training does (stochastic
options and actions) on the harness's evaluation env, and at each step every option's probability of the action taken
is read, giving the weight ``min(1, pi_w(a | s) / pi_{w_t}(a | s))`` that ``intra_option_policies`` and
``intra_option_values`` give an option ``w`` not in force (``sb3_options.common.statistics.option_agreement``, logged
in training as ``train/option_agreement``). Near 1 the options act alike and share every step; near 0 each option
learns from its own steps only, as a separate policy.

    python benchmarks/option_agreement.py --suite own_env --env Swimmer-v5 --seeds 0 1 2 3 4

Writes benchmarks/results/option_agreement/{suite}/{env}/{variant}_seed{seed}.json: the mean weight over the steps,
and the options' shares of those steps.
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from eval_modes import ModePolicy, final_model, final_models_main, within_space  # noqa: E402
from zoo_suite import Run  # noqa: E402

OUT = Path(__file__).parent / "results" / "option_agreement"


def measure_agreement(run: Run, n_steps: int) -> dict:
    """The options' agreement over ``n_steps`` steps of ``run``'s final model acting stochastically, seeded as the harness."""
    import torch as th

    from sb3_options.common.statistics import option_agreement

    model, episodes, checkpoint = final_model(run)
    np.random.seed(10_000 + run.seed)
    th.manual_seed(10_000 + run.seed)
    env = run.eval_env(checkpoint, episodes)
    acting = ModePolicy(model, "stochastic")
    observation, starts = env.reset(), np.ones(env.num_envs, dtype=bool)
    log_probs, options = [], []
    for _ in range(n_steps):
        actions, in_force, heads = acting.act(observation, starts)
        with th.no_grad():
            every = model._every_option_log_prob(heads, th.as_tensor(actions, device=model.device))
        log_probs.append(every.numpy(force=True))
        options.append(in_force)
        observation, _, starts, _ = env.step(within_space(actions, model.policy.action_space))
    env.close()
    option_log_probs, steps = np.concatenate(log_probs), np.concatenate(options)
    shares = np.bincount(steps, minlength=model.num_options) / len(steps)
    return {"agreement": option_agreement(option_log_probs, steps), "option_shares": [round(float(s), 4) for s in shares]}


def main() -> None:
    final_models_main(
        __doc__,
        OUT,
        ("steps", 2000, "steps of the final model acting, a seed"),
        measure_agreement,
        lambda measured: f"agreement {measured['agreement']:.3f}",
    )


if __name__ == "__main__":
    main()
