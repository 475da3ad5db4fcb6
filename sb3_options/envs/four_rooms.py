"""
The Four-Rooms grid world of Sutton, Precup & Singh (1999), in the variant used by
Bacon, Harb & Precup (2017, "The Option-Critic Architecture") and by Harb et al. (2018,
"When Waiting is Not an Option: Learning Options with a Deliberation Cost").

Layout: a 13x13 grid with outer walls and four rooms joined by four one-cell doorways,
104 free cells. Cells are addressed as ``(row, col)`` with ``(0, 0)`` the top-left wall corner;
free cells are numbered ``0..103`` in row-major order (the numbering Bacon et al. use).

Dynamics: four actions (0: up, 1: down, 2: left, 3: right). With probability ``slip_prob``
(default 1/3) the move goes in one of the three *other* directions, chosen uniformly, so the
intended direction is taken w.p. 2/3 and each other direction w.p. 1/9. Moving into a wall
leaves the agent where it is.

Reward: 1.0 when the goal is reached (the episode then terminates), 0 otherwise. The env has no
discount: the 0.99 of the papers is the learning algorithm's ``gamma``.

Default goal: the east doorway ``(7, 9)``, the gap in the wall between the two right-hand rooms.
It is free cell 62 in row-major order, the goal state of Bacon et al. After
``goal_change_episodes`` completed episodes (default 1000, as in the papers) the goal moves once
to another free cell drawn from ``self.np_random``.
"""

import operator
from collections import deque
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

# 'w' = wall, ' ' = free cell
FOUR_ROOMS_LAYOUT = """\
wwwwwwwwwwwww
w     w     w
w     w     w
w           w
w     w     w
w     w     w
ww wwww     w
w     www www
w     w     w
w     w     w
w           w
w     w     w
wwwwwwwwwwwww"""

NUM_FREE_CELLS = 104
# The east doorway (row, col): free cell 62 in row-major order, the goal of Bacon et al. (2017)
DEFAULT_GOAL = (7, 9)

# Action index -> (d_row, d_col)
ACTION_DELTAS = np.array([(-1, 0), (1, 0), (0, -1), (0, 1)], dtype=np.int64)
ACTION_NAMES = ("up", "down", "left", "right")
OBSERVATION_TYPES = ("onehot", "index")


def parse_layout(layout: str) -> np.ndarray:
    """
    Turn a layout string into a wall mask.

    :param layout: Rows separated by newlines, ``'w'`` for a wall and a space for a free cell.
        All rows must have the same length.
    :return: Boolean array of shape (H, W), True on walls.
    """
    rows = layout.strip("\n").split("\n")
    if len({len(row) for row in rows}) != 1:
        raise ValueError("layout: all rows must have the same length")
    if any(char not in "w " for row in rows for char in row):
        raise ValueError("layout: only 'w' (wall) and ' ' (free) characters are allowed")
    return np.array([[char == "w" for char in row] for row in rows], dtype=bool)


def bottleneck_cells(wall_mask: np.ndarray) -> list[tuple[int, int]]:
    """
    The one-cell passages of a grid: free cells walled on both sides along one axis (in Four-Rooms, the four doorways).

    :param wall_mask: Boolean array (H, W), True on walls; the border must be walls.
    :return: The cells ``(row, col)`` in row-major order.
    """
    walls = np.asarray(wall_mask, dtype=bool)
    cells = []
    for row, col in np.argwhere(~walls):
        if (walls[row - 1, col] and walls[row + 1, col]) or (walls[row, col - 1] and walls[row, col + 1]):
            cells.append((int(row), int(col)))
    return cells


def room_labels(wall_mask: np.ndarray, doorways: list[tuple[int, int]]) -> np.ndarray:
    """
    The rooms of a grid: the connected regions of free cells once the doorways are closed.

    :param wall_mask: Boolean array (H, W), True on walls
    :param doorways: The cells that join the rooms (``bottleneck_cells``)
    :return: Int array (H, W): each free cell's room, numbered 0, 1, ... in row-major order of their first cell; -1
        on walls and doorways
    """
    closed = np.asarray(wall_mask, dtype=bool).copy()
    for row, col in doorways:
        closed[row, col] = True
    labels = np.full(closed.shape, -1, dtype=np.int64)
    room = 0
    for start in map(tuple, np.argwhere(~closed)):
        if labels[start] < 0:
            # the cells a walk from ``start`` reaches with the doorways closed: its room
            labels[np.isfinite(bfs_distances(closed, start))] = room
            room += 1
    return labels


def _move(wall_mask: np.ndarray, cell: tuple[int, int], action: int) -> tuple[int, int]:
    """Deterministic effect of one move; bumping into a wall (or the grid edge) is a no-op."""
    row, col = cell[0] + int(ACTION_DELTAS[action][0]), cell[1] + int(ACTION_DELTAS[action][1])
    height, width = wall_mask.shape
    if not (0 <= row < height and 0 <= col < width) or wall_mask[row, col]:
        return cell
    return (row, col)


def transition_matrix(wall_mask: np.ndarray, slip_prob: float = 1.0 / 3.0) -> np.ndarray:
    """
    Transition probabilities of the noisy grid-world dynamics (goal not treated specially).

    :param wall_mask: Boolean array (H, W), True on walls.
    :param slip_prob: Probability that the move goes in a uniformly random other direction.
    :return: Array ``P`` of shape (num_actions, N, N) with ``P[a, i, j]`` the probability of going from
        free cell ``i`` to free cell ``j`` under action ``a`` (free cells in row-major order).
    """
    free_cells = [tuple(int(x) for x in cell) for cell in np.argwhere(~wall_mask)]
    index = {cell: i for i, cell in enumerate(free_cells)}
    num_actions = len(ACTION_DELTAS)
    probs = np.zeros((num_actions, len(free_cells), len(free_cells)))
    for i, cell in enumerate(free_cells):
        for action in range(num_actions):
            for direction in range(num_actions):
                p = 1.0 - slip_prob if direction == action else slip_prob / (num_actions - 1)
                probs[action, i, index[_move(wall_mask, cell, direction)]] += p
    return probs


def bfs_distances(wall_mask: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """
    Shortest-path distance (number of moves) from every free cell to ``goal``.

    :param wall_mask: Boolean array (H, W), True on walls.
    :param goal: Goal cell (row, col).
    :return: Float array (H, W): the distance, NaN on walls, inf on cells that cannot reach the goal.
    """
    dist = np.full(wall_mask.shape, np.inf)
    dist[wall_mask] = np.nan
    dist[goal] = 0.0
    queue = deque([tuple(goal)])
    while queue:
        cell = queue.popleft()
        for action in range(len(ACTION_DELTAS)):
            # Moves are reversible, so neighbours of ``cell`` are cells one move away from it
            neighbour = _move(wall_mask, cell, action)
            if dist[neighbour] == np.inf:
                dist[neighbour] = dist[cell] + 1.0
                queue.append(neighbour)
    return dist


def expected_steps_to_goal(
    wall_mask: np.ndarray,
    goal: tuple[int, int],
    slip_prob: float = 1.0 / 3.0,
    gamma: float | None = None,
    max_iterations: int = 1000,
) -> np.ndarray:
    """
    Expected number of steps to reach ``goal`` from every free cell under an optimal policy,
    computed exactly by policy iteration (each evaluation is a linear solve).

    :param wall_mask: Boolean array (H, W), True on walls. Every free cell must be able to reach the goal.
    :param goal: Goal cell (row, col).
    :param slip_prob: Probability that the move goes in a uniformly random other direction.
    :param gamma: If None, the policy minimises the expected number of steps (stochastic shortest path).
        Otherwise the policy maximises the discounted return ``E[gamma^(T-1)]`` of the reward-1-at-goal task
        (what a learner with this discount aims for) and its expected number of steps is returned.
    :param max_iterations: Safety cap on policy-iteration rounds.
    :return: Float array (H, W) of expected steps: 0 at the goal, NaN on walls.
    """
    if gamma is not None and not 0.0 < gamma < 1.0:
        raise ValueError(f"gamma must be None or in (0, 1), got {gamma}")
    free_cells = [tuple(int(x) for x in cell) for cell in np.argwhere(~wall_mask)]
    index = {cell: i for i, cell in enumerate(free_cells)}
    goal_idx = index[tuple(goal)]
    dist = bfs_distances(wall_mask, goal)
    if np.isinf(dist).any():
        raise ValueError("wall_mask: some free cells cannot reach the goal")
    probs = transition_matrix(wall_mask, slip_prob)
    num_actions, num_states, _ = probs.shape
    # The goal is absorbing: drop it from the system, its value is fixed
    keep = np.array([i != goal_idx for i in range(num_states)])
    probs_kept = probs[:, keep][:, :, keep]  # (A, N-1, N-1): transitions among non-goal cells
    to_goal = probs[:, keep, goal_idx]  # (A, N-1): probability of reaching the goal in one step
    eye = np.eye(num_states - 1)
    rows = np.arange(num_states - 1)

    def evaluate_steps(policy: np.ndarray) -> np.ndarray:
        # T = 1 + P_pi T on non-goal cells
        return np.linalg.solve(eye - probs_kept[policy, rows], np.ones(num_states - 1))

    # Start from the (proper) greedy policy on BFS distances: every cell has a move that gets closer
    dist_free = np.array([dist[cell] for cell in free_cells])[keep]
    next_dist = np.stack(
        [[dist[_move(wall_mask, cell, a)] for a in range(num_actions)] for cell, k in zip(free_cells, keep, strict=True) if k]
    )
    policy = np.argmin(next_dist, axis=1)
    assert np.all(next_dist[rows, policy] < dist_free)

    for _ in range(max_iterations):
        if gamma is None:
            values = evaluate_steps(policy)
            # Q(s, a) = 1 + sum_s' P(s'|s,a) T(s'); minimise
            q_values = 1.0 + probs_kept @ values  # (A, N-1)
            improve = q_values.min(axis=0) < q_values[policy, rows] - 1e-12
            new_policy = np.where(improve, q_values.argmin(axis=0), policy)
        else:
            # V = r_pi + gamma P_pi V with reward 1 for entering the goal; maximise
            values = np.linalg.solve(eye - gamma * probs_kept[policy, rows], to_goal[policy, rows])
            q_values = to_goal + gamma * (probs_kept @ values)
            improve = q_values.max(axis=0) > q_values[policy, rows] + 1e-12
            new_policy = np.where(improve, q_values.argmax(axis=0), policy)
        if np.array_equal(new_policy, policy):
            break
        policy = new_policy
    else:
        raise RuntimeError("policy iteration did not converge")

    steps = np.full(wall_mask.shape, np.nan)
    steps[goal] = 0.0
    kept_cells = [cell for cell, k in zip(free_cells, keep, strict=True) if k]
    for cell, value in zip(kept_cells, evaluate_steps(policy), strict=True):
        steps[cell] = value
    return steps


class FourRoomsEnv(gym.Env):
    """
    Four-Rooms grid world (Sutton, Precup & Singh, 1999) with a goal that moves once.

    Registered as ``FourRooms-v0`` with a 1000-step time limit (see ``sb3_options.envs.register_envs``).

    :param goal: Goal cell ``(row, col)``; defaults to the east doorway ``(7, 9)`` (free cell 62, as in Bacon et al.).
    :param goal_change_episodes: After this many completed episodes the goal moves, once, to another free
        cell drawn from ``self.np_random``; the new goal is in place from the next ``reset()``. ``None`` keeps
        the goal fixed. An episode counts as completed when the goal is reached, or when ``reset()`` is called
        after at least one step (e.g. a time-limit truncation). Re-seeding does not reset this counter.
    :param observation_type: ``"onehot"`` (``Box(0, 1, (104,), float32)``) or ``"index"`` (``Discrete(104)``).
    :param slip_prob: Probability that a move goes in a uniformly random other direction (1/3 in the papers).
    :param render_mode: ``None`` or ``"rgb_array"``.
    :param cell_size: Side in pixels of one cell in rendered images.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        goal: tuple[int, int] | None = None,
        goal_change_episodes: int | None = 1000,
        observation_type: str = "onehot",
        slip_prob: float = 1.0 / 3.0,
        render_mode: str | None = None,
        cell_size: int = 16,
    ) -> None:
        super().__init__()
        self.wall_mask = parse_layout(FOUR_ROOMS_LAYOUT)
        self.free_cells: list[tuple[int, int]] = [tuple(int(x) for x in cell) for cell in np.argwhere(~self.wall_mask)]
        assert len(self.free_cells) == NUM_FREE_CELLS, f"expected {NUM_FREE_CELLS} free cells, got {len(self.free_cells)}"
        self._cell_index = {cell: i for i, cell in enumerate(self.free_cells)}
        #: The four doorways, the bottlenecks where options are expected to end (Figure 2 of the paper)
        self.doorways = bottleneck_cells(self.wall_mask)
        #: Each free cell's room (0-3), -1 on walls and doorways
        self.rooms = room_labels(self.wall_mask, self.doorways)

        if observation_type not in OBSERVATION_TYPES:
            raise ValueError(f"observation_type must be one of {OBSERVATION_TYPES}, got {observation_type!r}")
        if goal_change_episodes is not None and (
            isinstance(goal_change_episodes, bool)
            or not isinstance(goal_change_episodes, (int, np.integer))
            or goal_change_episodes < 1
        ):
            raise ValueError(f"goal_change_episodes must be a positive integer or None, got {goal_change_episodes!r}")
        if isinstance(slip_prob, bool) or not isinstance(slip_prob, (int, float)) or not 0.0 <= slip_prob <= 1.0:
            raise ValueError(f"slip_prob must be a number in [0, 1], got {slip_prob!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if isinstance(cell_size, bool) or not isinstance(cell_size, (int, np.integer)) or cell_size < 1:
            raise ValueError(f"cell_size must be a positive integer, got {cell_size!r}")

        self.initial_goal = self._check_goal(DEFAULT_GOAL if goal is None else goal)
        self.goal = self.initial_goal
        self.goal_change_episodes = None if goal_change_episodes is None else int(goal_change_episodes)
        self.observation_type = observation_type
        self.slip_prob = float(slip_prob)
        self.render_mode = render_mode
        self.cell_size = int(cell_size)

        self.action_space = spaces.Discrete(len(ACTION_DELTAS))
        if observation_type == "onehot":
            self.observation_space = spaces.Box(0.0, 1.0, shape=(NUM_FREE_CELLS,), dtype=np.float32)
        else:
            self.observation_space = spaces.Discrete(NUM_FREE_CELLS)

        self.agent_cell: tuple[int, int] | None = None
        self.episodes_completed = 0
        self.goal_changed = False
        # Steps taken in the current episode, None when no episode is running
        self._episode_steps: int | None = None

    def _check_goal(self, goal: Any) -> tuple[int, int]:
        try:
            # operator.index rejects floats and bools are excluded below, so (7.5, 9) is not silently truncated
            cell = (operator.index(goal[0]), operator.index(goal[1]))
            valid_shape = len(goal) == 2 and not any(isinstance(x, bool) for x in goal)
        except (TypeError, ValueError, IndexError):
            raise ValueError(f"goal must be a (row, col) pair of ints, got {goal!r}") from None
        if not valid_shape:
            raise ValueError(f"goal must be a (row, col) pair of ints, got {goal!r}")
        if cell not in self._cell_index:
            raise ValueError(f"goal must be a free cell of the {self.wall_mask.shape} grid (not a wall), got {cell}")
        return cell

    # --- helpers for analysis -------------------------------------------------------------------------

    @property
    def num_cells(self) -> int:
        """Number of free cells (104)."""
        return len(self.free_cells)

    def cell_to_index(self, cell: tuple[int, int]) -> int:
        """
        :param cell: Free cell (row, col).
        :return: Its index in the row-major numbering of free cells.
        """
        key = (int(cell[0]), int(cell[1]))
        if key not in self._cell_index:
            raise ValueError(f"cell must be a free cell, got {key}")
        return self._cell_index[key]

    def index_to_cell(self, index: int) -> tuple[int, int]:
        """
        :param index: Index in the row-major numbering of free cells.
        :return: The free cell (row, col).
        """
        if not 0 <= int(index) < self.num_cells:
            raise ValueError(f"index must be in [0, {self.num_cells}), got {index}")
        return self.free_cells[int(index)]

    def obs_for_cell(self, cell: tuple[int, int]) -> np.ndarray | int:
        """
        :param cell: Free cell (row, col).
        :return: The observation the agent gets in that cell (a one-hot float32 vector or an int index).
        """
        index = self.cell_to_index(cell)
        if self.observation_type == "index":
            return index
        obs = np.zeros(self.num_cells, dtype=np.float32)
        obs[index] = 1.0
        return obs

    def expected_steps_map(self, gamma: float | None = None, goal: tuple[int, int] | None = None) -> np.ndarray:
        """
        Expected steps to the goal from each cell under an optimal policy, with this env's slip noise.

        :param gamma: None to minimise expected steps; a discount to use the policy maximising discounted return.
        :param goal: Goal cell, defaults to the current goal.
        :return: Float array (13, 13), NaN on walls, 0 at the goal.
        """
        goal = self.goal if goal is None else self._check_goal(goal)
        return expected_steps_to_goal(self.wall_mask, goal, self.slip_prob, gamma=gamma)

    def optimal_expected_steps(self, gamma: float | None = None, goal: tuple[int, int] | None = None) -> float:
        """
        The "optimal path length" of the benchmark: expected number of steps to the goal under an optimal
        policy (with the slip noise), averaged over the start distribution (uniform over non-goal free cells).

        :param gamma: None to minimise expected steps; a discount to use the policy maximising discounted return.
        :param goal: Goal cell, defaults to the current goal.
        :return: The mean expected number of steps.
        """
        goal = self.goal if goal is None else self._check_goal(goal)
        steps = self.expected_steps_map(gamma=gamma, goal=goal)
        return float(np.mean([steps[cell] for cell in self.free_cells if cell != goal]))

    # --- gymnasium API ---------------------------------------------------------------------------------

    def _get_obs(self) -> np.ndarray | int:
        assert self.agent_cell is not None
        return self.obs_for_cell(self.agent_cell)

    def _get_info(self) -> dict[str, Any]:
        # No episode counter here: gymnasium's checker requires identical infos after re-seeding
        return {"cell": self.agent_cell, "goal": self.goal}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        # An episode abandoned after at least one step (e.g. time-limit truncation) counts as completed
        if self._episode_steps:
            self.episodes_completed += 1
        if (
            self.goal_change_episodes is not None
            and not self.goal_changed
            and self.episodes_completed >= self.goal_change_episodes
        ):
            candidates = [cell for cell in self.free_cells if cell != self.goal]
            self.goal = candidates[int(self.np_random.integers(len(candidates)))]
            self.goal_changed = True
        starts = [cell for cell in self.free_cells if cell != self.goal]
        self.agent_cell = starts[int(self.np_random.integers(len(starts)))]
        self._episode_steps = 0
        return self._get_obs(), self._get_info()

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._episode_steps is None or self.agent_cell is None:
            raise RuntimeError("Call reset() before step(), and again after the episode terminates")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be in {self.action_space}, got {action!r}")
        action = int(action)
        # Always draw both numbers so the RNG stream does not depend on the outcome
        slip, other = self.np_random.random(), int(self.np_random.integers(len(ACTION_DELTAS) - 1))
        if slip < self.slip_prob:
            # Pick uniformly among the other three directions
            action = other if other < action else other + 1
        self.agent_cell = _move(self.wall_mask, self.agent_cell, action)
        self._episode_steps += 1
        terminated = self.agent_cell == self.goal
        if terminated:
            self.episodes_completed += 1
            self._episode_steps = None
        return self._get_obs(), 1.0 if terminated else 0.0, terminated, False, self._get_info()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to the constructor")
            return None
        # Walls dark grey, free cells white, goal green, agent red
        image = np.full((*self.wall_mask.shape, 3), 255, dtype=np.uint8)
        image[self.wall_mask] = (64, 64, 64)
        image[self.goal] = (0, 170, 0)
        if self.agent_cell is not None:
            image[self.agent_cell] = (220, 30, 30)
        image = np.repeat(np.repeat(image, self.cell_size, axis=0), self.cell_size, axis=1)
        if self.cell_size >= 4:
            # Thin grid lines so cells are distinguishable
            image[:: self.cell_size, :, :] = (200, 200, 200)
            image[:, :: self.cell_size, :] = (200, 200, 200)
        return image

    def ascii_map(self) -> str:
        """
        :return: The grid as text: ``w`` walls, ``A`` agent, ``G`` goal.
        """
        lines = []
        for row in range(self.wall_mask.shape[0]):
            chars = []
            for col in range(self.wall_mask.shape[1]):
                cell = (row, col)
                chars.append(
                    "w" if self.wall_mask[cell] else "A" if cell == self.agent_cell else "G" if cell == self.goal else " "
                )
            lines.append("".join(chars))
        return "\n".join(lines)
