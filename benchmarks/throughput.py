"""
Env-steps per second of OptionCritic against SB3's A2C and PPO with matched configurations, measured side by side
in one process (runs interleaved, median of the repeats), one torch thread each.

- vs A2C: n_envs=8, n_steps=5, net_arch pi/vf [64, 64], RMSprop(alpha=0.99, eps=1e-5), lr 7e-4, one update per
  rollout on the whole rollout (OptionCritic: n_epochs=1, batch_size=None, gae_lambda=1: the A2OC form).
- vs PPO: n_envs=1, n_steps=2048, batch_size=64, n_epochs=10 (PPO's defaults, OptionCritic's defaults).

    python benchmarks/throughput.py                 # writes benchmarks/results/throughput.json
    python benchmarks/throughput.py --quick --output /tmp/throughput.json  # shorter budgets, a probe
"""

import argparse
import json
import platform
import statistics
import time
import warnings
from pathlib import Path

import torch as th
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_options import OptionCritic

RESULT = Path(__file__).parent / "results" / "throughput.json"

A2C_MATCH = dict(n_steps=5, learning_rate=7e-4, gamma=0.99, ent_coef=0.0, vf_coef=0.5, max_grad_norm=0.5)
RMSPROP = dict(optimizer_class=th.optim.RMSprop, optimizer_kwargs=dict(alpha=0.99, eps=1e-5, weight_decay=0))
NET = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))


def configs() -> dict[str, dict]:
    return {
        "a2c": {
            "n_envs": 8,
            "baseline": (A2C, dict(**A2C_MATCH, gae_lambda=1.0, policy_kwargs=dict(**NET, **RMSPROP))),
            "option_critic": (
                OptionCritic,
                dict(
                    **A2C_MATCH,
                    gae_lambda=1.0,
                    n_epochs=1,
                    batch_size=None,
                    clip_range=None,
                    policy_kwargs=dict(**NET, **RMSPROP),
                ),
            ),
        },
        "ppo": {
            "n_envs": 1,
            "baseline": (PPO, dict(n_steps=2048, batch_size=64, n_epochs=10, policy_kwargs=NET)),
            "option_critic": (OptionCritic, dict(n_steps=2048, batch_size=64, n_epochs=10, policy_kwargs=NET)),
        },
    }


def steps_per_second(algo: type, kwargs: dict, env_id: str, n_envs: int, timesteps: int) -> float:
    env = make_vec_env(env_id, n_envs=n_envs, seed=0)
    model = algo("MlpPolicy", env, seed=0, device="cpu", **kwargs)
    start = time.perf_counter()
    model.learn(timesteps, log_interval=100)
    return model.num_timesteps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=["CartPole-v1", "HalfCheetah-v5"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--output", type=Path, default=RESULT, help="result file (default: the committed one)")
    args = parser.parse_args()
    th.set_num_threads(1)
    warnings.filterwarnings("ignore", message=".*settotalmass.*")
    budgets = {"a2c": 8_000 if args.quick else 40_000, "ppo": 4_096 if args.quick else 8_192}
    rows = []
    for env_id in args.envs:
        for name, config in configs().items():
            samples: dict[str, list[float]] = {"baseline": [], "option_critic": []}
            for _ in range(args.repeats):
                for key in ("option_critic", "baseline"):
                    algo, kwargs = config[key]
                    samples[key].append(steps_per_second(algo, kwargs, env_id, config["n_envs"], budgets[name]))
            oc, base = statistics.median(samples["option_critic"]), statistics.median(samples["baseline"])
            rows.append(
                {
                    "env": env_id,
                    "baseline": name.upper(),
                    "n_envs": config["n_envs"],
                    "timesteps": budgets[name],
                    "option_critic_fps": round(oc, 1),
                    "baseline_fps": round(base, 1),
                    "ratio": round(oc / base, 3),
                    "samples": samples,
                }
            )
            print(
                f"{env_id:16s} vs {name.upper():3s}: OptionCritic {oc:8.0f} steps/s, "
                f"{name.upper()} {base:8.0f}, ratio {oc / base:.2f}"
            )
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(
        json.dumps({"machine": platform.processor() or platform.machine(), "torch_threads": 1, "rows": rows}, indent=2) + "\n"
    )


if __name__ == "__main__":
    main()
