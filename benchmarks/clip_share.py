"""
How much of each update the gradient clipping leaves the policy: a zoo run (``python -m rl_zoo3.train``, the entry the
env gets) in this process, with the clipping of every update recorded: the norm of the gradient on the value
parameters, on the policy parameters and on the termination head before clipping, and the clipping's coefficient
``min(1, max_grad_norm / total norm)``, which scales every parameter's step alike. SB3's PPO and OptionCritic clip the
norm over all parameters at once, so a value gradient that grows scales the policy's steps down.

    python benchmarks/clip_share.py --env Pendulum-v1 --seed 0   # writes benchmarks/results/clip_share/Pendulum-v1.json

Forms: ``fallback`` (OptionCritic as the env's entry gives it), ``one_option`` (``-params num_options:1``) and ``ppo``
(PPO's zoo entry); the result file's ``mean_option_values`` row is the candidate ``intra_option_values="mean"``, which
lost on LunarLander-v3 and left the code (``git show ae290de``). Means over the updates of the whole run, and the
coefficient's mean over each third of them.
"""

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

import torch as th

OUT = Path(__file__).parent / "results" / "clip_share"
FORMS = {
    "fallback": ("option_critic", []),
    "one_option": ("option_critic", ["-params", "num_options:1"]),
    "ppo": ("ppo", []),
}


def part(name: str) -> str:
    """The part of the policy a parameter belongs to (SB3's and OptionCritic's parameter names)."""
    if "termination" in name or "interest" in name:
        return "termination"
    if "value" in name or "vf" in name:
        return "value"
    return "policy"


class ClipRecorder:
    """Wraps a clipping function ``f(parameters, max_norm, ...)``: records each call's norms by part, then clips."""

    def __init__(self) -> None:
        self.parts: dict[int, str] = {}
        self.updates: list[dict[str, float]] = []

    def watch(self, policy: th.nn.Module) -> None:
        if not self.parts:
            self.parts = {id(p): part(name) for name, p in policy.named_parameters()}

    def wrap(self, clip):
        def recorded(parameters, max_norm, *args, **kwargs):
            parameters = list(parameters)
            squares: dict[str, float] = {}
            for p in parameters:
                if p.grad is not None:
                    key = self.parts.get(id(p), "policy")
                    squares[key] = squares.get(key, 0.0) + float(p.grad.detach().pow(2).sum())
            total = sum(squares.values()) ** 0.5
            self.updates.append(
                {**{k: v**0.5 for k, v in squares.items()}, "coefficient": min(1.0, max_norm / (total + 1e-6))}
            )
            return clip(parameters, max_norm, *args, **kwargs)

        return recorded


def record(env_id: str, form: str, seed: int) -> dict:
    """One zoo run of ``form`` on ``env_id`` with every clipping recorded."""
    # (the zoo plugin is loaded at start-up by the installed sb3_options_zoo.pth)
    from rl_zoo3.train import train
    from stable_baselines3.ppo import ppo

    import sb3_options.option_critic.option_critic as option_critic

    recorder = ClipRecorder()
    patched = [
        (option_critic, "clip_grad_norm", option_critic.clip_grad_norm),
        (th.nn.utils, "clip_grad_norm_", th.nn.utils.clip_grad_norm_),
    ]
    trains = [(option_critic.OptionCritic, option_critic.OptionCritic.train), (ppo.PPO, ppo.PPO.train)]
    for module, name, clip in patched:
        setattr(module, name, recorder.wrap(clip))
    for cls, original in trains:

        def watched(self, original=original):
            recorder.watch(self.policy)
            return original(self)

        cls.train = watched
    algo, extra = FORMS[form]
    argv = sys.argv
    try:
        with tempfile.TemporaryDirectory() as logs:
            sys.argv = ["rl_zoo3.train", "--algo", algo, "--env", env_id, "--seed", str(seed), "-f", logs, "--eval-freq", "-1"]
            sys.argv += extra
            train()
    finally:
        sys.argv = argv
        for module, name, clip in patched:
            setattr(module, name, clip)
        for cls, original in trains:
            cls.train = original
    updates = recorder.updates
    row = {"env": env_id, "form": form, "seed": seed, "updates": len(updates)}
    for key in ("value", "policy", "termination"):
        if any(key in update for update in updates):  # PPO has no termination head
            row[f"mean_{key}_norm"] = statistics.fmean(update.get(key, 0.0) for update in updates)
    coefficients = [update["coefficient"] for update in updates]
    third = len(coefficients) // 3
    row["mean_coefficient"] = statistics.fmean(coefficients)
    row["coefficient_by_third"] = [statistics.fmean(coefficients[i * third : (i + 1) * third]) for i in range(3)]
    row["clipped_share"] = sum(coefficient < 1.0 for coefficient in coefficients) / len(coefficients)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--forms", nargs="+", choices=sorted(FORMS), default=list(FORMS))
    parser.add_argument("--output", type=Path, help="result file (default: benchmarks/results/clip_share/ENV.json)")
    args = parser.parse_args()
    output = args.output or OUT / f"{args.env}.json"
    # a form already recorded for this seed is kept (one run per process would otherwise repeat it)
    rows = json.loads(output.read_text())["rows"] if output.exists() else []
    done = {(row["form"], row["seed"]) for row in rows}
    th.set_num_threads(1)
    for form in args.forms:
        if (form, args.seed) in done:
            continue
        rows.append(record(args.env, form, args.seed))
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(json.dumps({"torch_threads": 1, "rows": rows}, indent=1) + "\n")
        print(json.dumps(rows[-1]))


if __name__ == "__main__":
    main()
