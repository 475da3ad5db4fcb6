"""
Where the gradient on the policy layers comes from (why four live options learned slower than one): the norm of
the gradient of each loss term of OptionCritic's update (policy surrogate, value loss, termination loss) on the
parameters of the policy network that the termination head shares (``mlp_extractor.policy_net``) and on all
parameters, measured on one 512-sample mini-batch after a few rollouts on LunarLander-v3, with the default 4-option
entry's rollout and optimiser and the flexible cost; with and without ``normalize_termination_advantage``. A probe
that builds the models itself (like throughput.py), not a benchmark of returns.

    python benchmarks/gradient_scale.py      # writes benchmarks/results/gradient_scale.json
"""

import json
from pathlib import Path

import torch as th
import torch.nn.functional as F
from stable_baselines3.common.env_util import make_vec_env

from sb3_options import DeliberationCostCallback, OptionCritic

OUT = Path(__file__).parent / "results" / "gradient_scale.json"
# the LunarLander-v3 entry of hyperparams/option_critic.yml (rollout and optimisation)
ENTRY = dict(learning_rate=7e-4, n_steps=256, batch_size=64, n_epochs=4, gamma=0.999, gae_lambda=0.98, ent_coef=0.01)
CHECKPOINTS = (8192, 24576, 40960)


def norm(model: OptionCritic, loss: th.Tensor, policy_layers_only: bool) -> float:
    model.policy.optimizer.zero_grad()
    loss.backward(retain_graph=True)
    params = [
        p
        for name, p in model.policy.named_parameters()
        if not policy_layers_only or name.startswith("mlp_extractor.policy_net")
    ]
    return float(sum(float((p.grad**2).sum()) for p in params if p.grad is not None) ** 0.5)


def probe(num_options: int, normalize: bool, seed: int = 0) -> list[dict]:
    env = make_vec_env("LunarLander-v3", n_envs=8, seed=seed)
    model = OptionCritic(
        "MlpPolicy", env, num_options=num_options, normalize_termination_advantage=normalize, seed=seed, **ENTRY
    )
    rows = []
    for checkpoint in CHECKPOINTS:
        model.learn(checkpoint - model.num_timesteps, callback=DeliberationCostCallback(), reset_num_timesteps=False)
        batch = next(model.rollout_buffer.get(512))
        options = batch.options.long()
        values, log_prob, _, heads = model.policy.evaluate_actions(batch.observations, batch.actions, options)
        advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
        ratio = th.exp(log_prob - batch.old_log_prob)
        losses = {
            "policy": -th.min(advantages * ratio, advantages * th.clamp(ratio, 0.8, 1.2)).mean(),
            "value": model.vf_coef * F.mse_loss(batch.returns, values),
        }
        termination, margin = model._termination_loss(heads, batch, float(model.policy.epsilon))
        losses["termination"] = termination / (batch.advantages.std() + 1e-8) if normalize else termination
        row = {"num_options": num_options, "normalize_termination_advantage": normalize, "timesteps": model.num_timesteps}
        row["termination_margin"] = round(margin, 3)
        for key, loss in losses.items():
            row[f"{key}_grad_policy_layers"] = round(norm(model, loss, True), 4)
            row[f"{key}_grad_all"] = round(norm(model, loss, False), 4)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main() -> None:
    th.set_num_threads(1)
    rows = probe(4, False) + probe(4, True) + probe(1, False)
    OUT.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
