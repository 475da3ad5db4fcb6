"""
How the three kappa counting rules of DeliberationCostCallback count, on one scripted sequence of options (no
training): prints kappa and eta = 1 / (1 + kappa) under each rule, step by step.

    python examples/kappa_rules.py
"""

from sb3_options import FlexibleDeliberationCost

# One env. Per step t: (what happened at s_t, the option w_t in force at s_t)
SCRIPT = [
    ("episode starts", 0),
    ("w=0 continues", 0),
    ("w=0 continues", 0),
    ("w=0 terminates, w=0 re-chosen", 0),
    ("w=0 continues", 0),
    ("w=0 terminates, w=2 chosen", 2),
    ("w=2 continues", 2),
    ("w=2 terminates, w=2 re-chosen", 2),
    ("episode starts", 1),
    ("w=1 continues", 1),
]
RULES = ("duration", "reselect", "literal")

costs = {rule: FlexibleDeliberationCost(n_envs=1, kappa_rule=rule) for rule in RULES}
print("| t | event | " + " | ".join(f"{rule}: kappa, eta" for rule in RULES) + " |")
print("| --- | --- | " + " | ".join("---" for _ in RULES) + " |")
previous_option = 0
for t, (event, option) in enumerate(SCRIPT):
    episode_start = event == "episode starts"
    terminated = "terminates" in event
    cells = []
    for rule in RULES:
        eta = costs[rule].step([option], [previous_option], [terminated], [episode_start])[0]
        cells.append(f"{costs[rule].kappa[0]:.0f}, {eta:.2f}")
    print(f"| {t} | {event} | " + " | ".join(cells) + " |")
    previous_option = option
