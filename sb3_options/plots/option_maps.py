"""
Visualisations of learned options on grid worlds (Figure 2 of Harb et al., 2018, "When Waiting is Not
an Option"): per-option termination-probability maps and a rollout coloured by the active option.

Works with any grid env whose unwrapped version exposes ``free_cells`` (list of (row, col)),
``wall_mask`` (bool array (H, W)) and ``obs_for_cell(cell)``, e.g. ``FourRoomsEnv``.

Matplotlib is optional (``pip install sb3-options[plots]``); figures are built with the Agg canvas,
never through pyplot, so nothing needs a display and pyplot's global state is untouched.
"""

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# Bright yellow walls, as in the paper's figure
WALL_COLOR = (1.0, 0.9, 0.0, 1.0)
GOAL_MARKER = {"marker": "*", "s": 220, "c": "red", "edgecolors": "black", "linewidths": 0.8, "zorder": 5}


def _require_matplotlib() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError as e:
        raise ImportError("Plotting needs matplotlib: pip install sb3-options[plots]") from e


def _new_figure(**kwargs: Any) -> "Figure":
    """A figure with an Agg canvas, detached from pyplot (no display, no global figure registry)."""
    _require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _unwrap(env: Any) -> Any:
    return env.unwrapped if hasattr(env, "unwrapped") else env


def _to_numpy(array: Any) -> np.ndarray:
    # Tolerate torch tensors even though the contract is numpy
    if hasattr(array, "detach"):
        array = array.detach().cpu().numpy()
    return np.asarray(array)


def _draw_walls(ax: "Axes", wall_mask: np.ndarray) -> None:
    overlay = np.zeros((*wall_mask.shape, 4))
    overlay[wall_mask] = WALL_COLOR
    ax.imshow(overlay, interpolation="nearest", zorder=2)


def _style_grid_axes(ax: "Axes", shape: tuple[int, int]) -> None:
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlim(-0.5, shape[1] - 0.5)
    ax.set_ylim(shape[0] - 0.5, -0.5)
    ax.set_aspect("equal")


def termination_maps_from_model(model: Any, env: Any, head: str = "termination_probabilities") -> np.ndarray:
    """
    Termination probability of every option in every free cell of a grid env.

    :param model: An option-critic model whose ``policy.termination_probabilities(obs_batch)`` takes a numpy
        observation batch ``(B, *obs_shape)`` and returns an array ``(B, num_options)`` of termination probabilities.
    :param env: A (possibly wrapped) grid env; its unwrapped version must expose ``free_cells``, ``wall_mask``
        and ``obs_for_cell``.
    :param head: The policy method mapped: ``"termination_probabilities"``, or ``"interest"`` for the interest
        functions' ``I_w(s)``
    :return: Array (num_options, H, W) with the termination probability of each option, NaN on walls.
    """
    grid_env = _unwrap(env)
    free_cells = list(grid_env.free_cells)
    wall_mask = np.asarray(grid_env.wall_mask, dtype=bool)
    obs_batch = np.stack([np.asarray(grid_env.obs_for_cell(cell)) for cell in free_cells])
    probs = _to_numpy(getattr(model.policy, head)(obs_batch))
    if probs.ndim != 2 or probs.shape[0] != len(free_cells):
        raise ValueError(f"{head} must return an array of shape ({len(free_cells)}, num_options), got {probs.shape}")
    maps = np.full((probs.shape[1], *wall_mask.shape), np.nan)
    rows, cols = np.array(free_cells).T
    maps[:, rows, cols] = probs.T
    return maps


def room_purity(
    trajectories: Sequence[Sequence[tuple[tuple[int, int], int]]], rooms: np.ndarray, options: Sequence[int]
) -> float:
    """
    How much each option keeps to one room: for each of ``options``, the share of its steps outside the doorways that
    fall in the room it visits most, averaged over the options (1: every option stays in one room).

    :param trajectories: Episodes as :func:`rollout_option_trajectory` returns them, ``(cell, option)`` per step
    :param rooms: Each cell's room, -1 on walls and doorways (``FourRoomsEnv().rooms``)
    :param options: The options to score (e.g. the live ones); an option with no step in a room is left out
    :return: The mean share; NaN when no option of ``options`` took a step in a room
    """
    rooms = np.asarray(rooms)
    counts: dict[int, np.ndarray] = {}
    for trajectory in trajectories:
        for (row, col), option in trajectory:
            if rooms[row, col] >= 0 and option in options:
                counts.setdefault(int(option), np.zeros(int(rooms.max()) + 1))[rooms[row, col]] += 1
    shares = [visits.max() / visits.sum() for visits in counts.values()]
    return float(np.mean(shares)) if shares else float("nan")


def bottleneck_termination_ratio(
    termination_maps: np.ndarray,
    bottlenecks: Sequence[tuple[int, int]],
    options: Sequence[int] | None = None,
    exclude: Sequence[tuple[int, int]] = (),
) -> float:
    """
    How much more the options terminate at the bottleneck cells than elsewhere: the mean termination probability of
    ``options`` over the bottlenecks divided by their mean over the other free cells (the paper's Figure 2 claim is
    that options end at the doorways of Four-Rooms).

    :param termination_maps: Array (num_options, H, W), NaN on walls (see ``termination_maps_from_model``)
    :param bottlenecks: The bottleneck cells (row, col), e.g. ``FourRoomsEnv().doorways``
    :param options: The options to pool (e.g. the live ones); all when None
    :param exclude: Cells left out of both means (the goal, where the episode ends and no termination is learned)
    :return: The ratio; ``inf`` when the options never terminate elsewhere but do at the bottlenecks, NaN when
        they terminate nowhere
    """
    maps = np.asarray(termination_maps, dtype=float)
    if maps.ndim != 3:
        raise ValueError(f"termination_maps must have shape (num_options, H, W), got {maps.shape}")
    options = list(range(maps.shape[0])) if options is None else [int(k) for k in options]
    if not options or not all(0 <= k < maps.shape[0] for k in options):
        raise ValueError(f"options must be a non-empty list of indices in [0, {maps.shape[0]}), got {options}")
    at_bottleneck = np.zeros(maps.shape[1:], dtype=bool)
    for row, col in bottlenecks:
        at_bottleneck[row, col] = True
    kept = ~np.isnan(maps[0])
    for row, col in exclude:
        kept[row, col] = False
    if not (at_bottleneck & kept).any() or not (~at_bottleneck & kept).any():
        raise ValueError("bottlenecks must hold at least one free cell that is not excluded, and not every free cell")
    selected = maps[options]
    inside = float(selected[:, at_bottleneck & kept].mean())
    outside = float(selected[:, ~at_bottleneck & kept].mean())
    if outside == 0.0:
        return float("inf") if inside > 0.0 else float("nan")
    return inside / outside


def plot_termination_maps(
    termination_probs: np.ndarray,
    wall_mask: np.ndarray,
    goal: tuple[int, int] | None = None,
    axes: "Sequence[Axes] | None" = None,
    fig: "Figure | None" = None,
    titles: Sequence[str] | None = None,
    ncols: int | None = None,
    cmap: str = "Blues",
    colorbar: bool = True,
) -> "Figure":
    """
    One heat-map panel per option showing its termination probability in each cell.

    :param termination_probs: Array (num_options, H, W), NaN on walls (see ``termination_maps_from_model``).
    :param wall_mask: Boolean array (H, W), True on walls; walls are drawn in bright yellow.
    :param goal: Goal cell (row, col) to mark with a star, or None.
    :param axes: Axes to draw into, one per option; if None, new axes are created in ``fig``.
    :param fig: Figure to create the axes in when ``axes`` is None; a new figure if None too.
    :param titles: Panel titles, one per option; defaults to ``"option k"``.
    :param ncols: Panels per row when creating axes; defaults to all options in one row.
    :param cmap: Matplotlib colormap name for probabilities (colour scale fixed to [0, 1]); pick one without
        yellow so walls stay distinct.
    :param colorbar: Whether to add a shared colorbar.
    :return: The figure holding the panels.
    """
    _require_matplotlib()
    termination_probs = np.asarray(termination_probs, dtype=float)
    wall_mask = np.asarray(wall_mask, dtype=bool)
    if termination_probs.ndim != 3 or termination_probs.shape[1:] != wall_mask.shape:
        raise ValueError(
            f"termination_probs must have shape (num_options, {wall_mask.shape[0]}, {wall_mask.shape[1]}), "
            f"got {termination_probs.shape}"
        )
    num_options = termination_probs.shape[0]
    if titles is not None and len(titles) != num_options:
        raise ValueError(f"titles must have {num_options} entries (one per option), got {len(titles)}")

    if axes is None:
        ncols = num_options if ncols is None else max(1, min(int(ncols), num_options))
        nrows = int(np.ceil(num_options / ncols))
        if fig is None:
            fig = _new_figure(figsize=(3.0 * ncols + (1.0 if colorbar else 0.0), 3.0 * nrows), layout="constrained")
        grid_axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
        for extra in grid_axes[num_options:]:
            extra.set_visible(False)
        axes = list(grid_axes[:num_options])
    else:
        axes = list(np.atleast_1d(np.asarray(axes, dtype=object)).ravel())
        if len(axes) != num_options:
            raise ValueError(f"axes must have {num_options} entries (one per option), got {len(axes)}")
        fig = axes[0].figure

    image = None
    for k, ax in enumerate(axes):
        values = np.ma.masked_invalid(termination_probs[k])
        image = ax.imshow(values, cmap=cmap, vmin=0.0, vmax=1.0, interpolation="nearest", zorder=1)
        _draw_walls(ax, wall_mask)
        if goal is not None:
            ax.scatter([goal[1]], [goal[0]], **GOAL_MARKER)
        ax.set_title(titles[k] if titles is not None else f"option {k}")
        _style_grid_axes(ax, wall_mask.shape)
    if colorbar and image is not None:
        fig.colorbar(image, ax=axes, label="termination probability", shrink=0.8)
    return fig


def rollout_option_trajectory(
    model: Any,
    env: Any,
    deterministic: bool = True,
    max_steps: int = 1000,
    seed: int | None = None,
) -> list[tuple[tuple[int, int], int]]:
    """
    Run one episode and record which option was active in each visited cell.

    :param model: An option-critic model whose ``predict(obs_batch, state, episode_start, deterministic)`` returns
        ``(action_batch, state)`` with ``state`` an int array (n_envs,) holding each env's active option (or a tuple
        whose first item it is).
    :param env: A single (not vectorised) gymnasium grid env whose ``info["cell"]`` gives the agent cell
        (falls back to ``env.unwrapped.agent_cell``).
    :param deterministic: Whether the model acts deterministically.
    :param max_steps: Stop after this many actions if the episode has not ended.
    :param seed: Seed for ``env.reset``.
    :return: List of ``(cell, option)``: the option chosen in each visited cell. The last entry is the final
        cell, paired with the option that was active when it was reached.
    """
    if max_steps < 1:
        raise ValueError(f"max_steps must be a positive integer, got {max_steps}")

    def cell_of(info: dict[str, Any]) -> tuple[int, int]:
        cell = info.get("cell", getattr(_unwrap(env), "agent_cell", None))
        if cell is None:
            raise ValueError("env must put the agent cell in info['cell'] or expose unwrapped.agent_cell")
        return (int(cell[0]), int(cell[1]))

    obs, info = env.reset(seed=seed)
    cell = cell_of(info)
    state = None
    episode_start = True
    option = -1
    trajectory: list[tuple[tuple[int, int], int]] = []
    for _ in range(max_steps):
        actions, state = model.predict(
            np.asarray(obs)[None],
            state=state,
            episode_start=np.array([episode_start]),
            deterministic=deterministic,
        )
        # the pair (options, survival) with deterministic_terminations="median"
        option = int(_to_numpy(state[0] if isinstance(state, tuple) else state).reshape(-1)[0])
        trajectory.append((cell, option))
        obs, _, terminated, truncated, info = env.step(_to_numpy(actions).reshape(-1)[0].item())
        cell = cell_of(info)
        episode_start = False
        if terminated or truncated:
            break
    trajectory.append((cell, option))
    return trajectory


def plot_option_trajectory(
    trajectory: Sequence[tuple[tuple[int, int], int]],
    wall_mask: np.ndarray,
    goal: tuple[int, int] | None = None,
    num_options: int | None = None,
    ax: "Axes | None" = None,
    title: str | None = None,
) -> "Figure":
    """
    Draw a rollout over the grid, each move coloured by the option that made it.

    :param trajectory: ``(cell, option)`` pairs as returned by ``rollout_option_trajectory``; the segment from
        entry i to entry i+1 gets the colour of entry i's option.
    :param wall_mask: Boolean array (H, W), True on walls; walls are drawn in bright yellow.
    :param goal: Goal cell (row, col) to mark with a star, or None.
    :param num_options: Number of options, to fix the colours and legend; defaults to the largest option seen + 1.
    :param ax: Axes to draw into; a new figure is created if None.
    :param title: Axes title.
    :return: The figure holding the plot.
    """
    _require_matplotlib()
    from matplotlib import colormaps
    from matplotlib.lines import Line2D

    wall_mask = np.asarray(wall_mask, dtype=bool)
    if len(trajectory) == 0:
        raise ValueError("trajectory must not be empty")
    cells = np.array([cell for cell, _ in trajectory], dtype=float)  # (T, 2) as (row, col)
    options = [int(option) for _, option in trajectory]
    if num_options is None:
        num_options = max(max(options) + 1, 1)
    if min(options[:-1], default=0) < 0 or max(options[:-1], default=0) >= num_options:
        raise ValueError(f"options in trajectory must be in [0, {num_options}), got {sorted(set(options[:-1]))}")

    if ax is None:
        fig = _new_figure(figsize=(5.5, 4.5), layout="constrained")
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    palette = colormaps["tab10" if num_options <= 10 else "tab20"]
    colors = [palette(k % palette.N) for k in range(num_options)]

    ax.imshow(np.ones((*wall_mask.shape, 3)), interpolation="nearest", zorder=0)
    _draw_walls(ax, wall_mask)
    # Faint cell grid
    for i in range(wall_mask.shape[0] + 1):
        ax.axhline(i - 0.5, color="0.85", linewidth=0.5, zorder=1)
    for j in range(wall_mask.shape[1] + 1):
        ax.axvline(j - 0.5, color="0.85", linewidth=0.5, zorder=1)

    for i in range(len(cells) - 1):
        (r0, c0), (r1, c1) = cells[i], cells[i + 1]
        ax.plot([c0, c1], [r0, r1], color=colors[options[i]], linewidth=2.5, solid_capstyle="round", zorder=3)
        if i == 0 or options[i] != options[i - 1]:
            # Mark where each option takes over
            ax.scatter([c0], [r0], color=colors[options[i]], s=30, zorder=4)
    ax.scatter([cells[0, 1]], [cells[0, 0]], marker="o", s=90, facecolors="none", edgecolors="black", zorder=4)
    if goal is not None:
        ax.scatter([goal[1]], [goal[0]], **GOAL_MARKER)

    used = sorted(set(options[:-1])) if len(options) > 1 else []
    handles = [Line2D([0], [0], color=colors[k], linewidth=2.5, label=f"option {k}") for k in used]
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    if title is not None:
        ax.set_title(title)
    _style_grid_axes(ax, wall_mask.shape)
    return fig
