"""Plotting helpers (need matplotlib: ``pip install sb3-options[plots]``)."""

from sb3_options.plots.option_maps import (
    bottleneck_termination_ratio,
    plot_option_trajectory,
    plot_termination_maps,
    rollout_option_trajectory,
    termination_maps_from_model,
)

__all__ = [
    "bottleneck_termination_ratio",
    "plot_option_trajectory",
    "plot_termination_maps",
    "rollout_option_trajectory",
    "termination_maps_from_model",
]
