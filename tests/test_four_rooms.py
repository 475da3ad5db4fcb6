import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from sb3_options.envs import DEFAULT_GOAL, FourRoomsEnv, expected_steps_to_goal, register_envs
from sb3_options.envs.four_rooms import bfs_distances, transition_matrix

UP, DOWN, LEFT, RIGHT = range(4)


def make_env(**kwargs) -> FourRoomsEnv:
    return FourRoomsEnv(**kwargs)


def place(env: FourRoomsEnv, cell: tuple[int, int], seed: int = 0) -> None:
    env.reset(seed=seed)
    env.agent_cell = cell


def test_layout():
    env = make_env()
    assert env.wall_mask.shape == (13, 13)
    assert len(env.free_cells) == 104 == int((~env.wall_mask).sum())
    # Outer walls all round
    assert env.wall_mask[0].all() and env.wall_mask[-1].all() and env.wall_mask[:, 0].all() and env.wall_mask[:, -1].all()
    # Row-major numbering, round trip
    assert env.free_cells == sorted(env.free_cells)
    for i, cell in enumerate(env.free_cells):
        assert env.cell_to_index(cell) == i and env.index_to_cell(i) == cell
    # Default goal = east doorway = free cell 62 (Bacon et al.); doorway: walls left and right
    assert DEFAULT_GOAL == (7, 9) and env.goal == DEFAULT_GOAL
    assert env.cell_to_index(DEFAULT_GOAL) == 62
    assert env.wall_mask[7, 8] and env.wall_mask[7, 10]
    assert not env.wall_mask[6, 9] and not env.wall_mask[8, 9]


@pytest.mark.parametrize("observation_type", ["onehot", "index"])
def test_env_checkers(observation_type):
    register_envs()
    env = gym.make("FourRooms-v0", observation_type=observation_type, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env)
    sb3_check_env(make_env(observation_type=observation_type), warn=True)


def test_register_envs_idempotent():
    register_envs()
    register_envs()
    spec = gym.spec("FourRooms-v0")
    assert spec.max_episode_steps == 1000
    assert spec.entry_point == "sb3_options.envs.four_rooms:FourRoomsEnv"
    env = gym.make("FourRooms-v0", goal_change_episodes=None)
    env.reset(seed=0)
    truncated = terminated = False
    steps = 0
    while not (terminated or truncated):
        # Push against the top-left corner forever: only the time limit ends it
        env.unwrapped.agent_cell = (1, 1)
        _, _, terminated, truncated, _ = env.step(UP)
        steps += 1
    assert truncated and not terminated and steps == 1000


def test_observation_types():
    env = make_env(observation_type="onehot")
    assert env.observation_space == gym.spaces.Box(0.0, 1.0, (104,), np.float32)
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.sum() == 1.0
    assert int(obs.argmax()) == env.cell_to_index(info["cell"])
    np.testing.assert_array_equal(env.obs_for_cell(info["cell"]), obs)

    env = make_env(observation_type="index")
    assert env.observation_space == gym.spaces.Discrete(104)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert obs == env.cell_to_index(info["cell"]) == env.obs_for_cell(info["cell"])


def test_walls_block():
    env = make_env(slip_prob=0.0)
    place(env, (1, 1))
    for action in (UP, LEFT):
        _, reward, terminated, _, info = env.step(action)
        assert info["cell"] == (1, 1) and reward == 0.0 and not terminated
    # Wall between the top rooms at (1, 6)
    place(env, (1, 5))
    assert env.step(RIGHT)[4]["cell"] == (1, 5)
    # Doorway at (3, 6) lets the agent through
    place(env, (3, 5))
    assert env.step(RIGHT)[4]["cell"] == (3, 6)
    assert env.step(RIGHT)[4]["cell"] == (3, 7)


def test_deterministic_moves():
    env = make_env(slip_prob=0.0)
    expected = {UP: (3, 3), DOWN: (5, 3), LEFT: (4, 2), RIGHT: (4, 4)}
    for action, cell in expected.items():
        place(env, (4, 3))
        assert env.step(action)[4]["cell"] == cell


def test_noise_distribution():
    env = make_env(goal_change_episodes=None)
    env.reset(seed=123)
    start = (4, 3)  # interior cell: all four moves are possible
    neighbours = {(3, 3): UP, (5, 3): DOWN, (4, 2): LEFT, (4, 4): RIGHT}
    n = 30_000
    counts = np.zeros(4)
    for _ in range(n):
        env.agent_cell = start
        counts[neighbours[env.step(RIGHT)[4]["cell"]]] += 1
    freqs = counts / n
    # Standard error ~0.003 for 2/3 and ~0.002 for 1/9; tolerance is > 4 sigma
    assert abs(freqs[RIGHT] - 2 / 3) < 0.015
    for action in (UP, DOWN, LEFT):
        assert abs(freqs[action] - 1 / 9) < 0.01


def test_transition_matrix_rows():
    env = make_env()
    probs = transition_matrix(env.wall_mask)
    np.testing.assert_allclose(probs.sum(axis=2), 1.0)
    i = env.cell_to_index((1, 1))
    # Corner: up and left bump into walls and stay put
    assert probs[UP, i, i] == pytest.approx(2 / 3 + 1 / 9)
    assert probs[RIGHT, i, i] == pytest.approx(2 / 9)


def test_goal_reward_and_termination():
    env = make_env(slip_prob=0.0)
    place(env, (6, 9))
    obs, reward, terminated, truncated, info = env.step(DOWN)
    assert reward == 1.0 and terminated and not truncated and info["cell"] == DEFAULT_GOAL
    with pytest.raises(RuntimeError):
        env.step(DOWN)
    # Start states never include the goal
    for seed in range(200):
        assert env.reset(seed=seed)[1]["cell"] != env.goal


def test_start_distribution_uniform():
    env = make_env(goal_change_episodes=None)
    env.reset(seed=0)
    counts = np.zeros(104)
    n = 20_000
    for _ in range(n):
        counts[env.cell_to_index(env.reset()[1]["cell"])] += 1
    goal_idx = env.cell_to_index(env.goal)
    assert counts[goal_idx] == 0
    others = np.delete(counts, goal_idx) / n
    # Expected 1/103 ~ 0.0097 each, std ~0.0007
    assert np.all(np.abs(others - 1 / 103) < 0.004)


def run_episodes(env: FourRoomsEnv, num_episodes: int, seed: int) -> list[tuple[int, int]]:
    """Complete episodes by teleporting next to the goal; return the goal seen at each reset."""
    goals = []
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(num_episodes):
        goals.append(env.goal)
        # Step onto the goal from a neighbouring free cell (slip-free env)
        moves = {DOWN: (-1, 0), UP: (1, 0), RIGHT: (0, -1), LEFT: (0, 1)}  # action -> offset of the cell it comes from
        action = next(a for a, (dr, dc) in moves.items() if not env.wall_mask[env.goal[0] + dr, env.goal[1] + dc])
        env.agent_cell = (env.goal[0] + moves[action][0], env.goal[1] + moves[action][1])
        assert env.step(action)[2]
        env.reset()
    goals.append(env.goal)
    return goals


def test_goal_change_after_n_episodes():
    env = make_env(slip_prob=0.0, goal_change_episodes=5)
    goals = run_episodes(env, 8, seed=0)
    assert all(goal == DEFAULT_GOAL for goal in goals[:5])
    new_goal = goals[5]
    assert new_goal != DEFAULT_GOAL and not env.wall_mask[new_goal]
    # Changes once only
    assert all(goal == new_goal for goal in goals[5:])
    assert env.goal_changed and env.episodes_completed == 8
    # Start states now avoid the new goal
    for _ in range(100):
        assert env.reset()[1]["cell"] != new_goal


def test_goal_change_reproducible():
    def new_goal(seed: int) -> tuple[int, int]:
        return run_episodes(make_env(slip_prob=0.0, goal_change_episodes=3), 3, seed=seed)[-1]

    assert new_goal(7) == new_goal(7)
    assert len({new_goal(seed) for seed in range(10)}) > 1


def test_truncated_episodes_count():
    register_envs()
    env = gym.make("FourRooms-v0", goal_change_episodes=2, max_episode_steps=3)
    env.reset(seed=0)
    unwrapped = env.unwrapped
    for _ in range(2):
        truncated = False
        while not truncated:
            unwrapped.agent_cell = (1, 1)
            _, _, terminated, truncated, _ = env.step(UP)
            assert not terminated
        assert unwrapped.goal == DEFAULT_GOAL
        env.reset()
    assert unwrapped.goal != DEFAULT_GOAL and unwrapped.episodes_completed == 2


def test_no_goal_change():
    env = make_env(slip_prob=0.0, goal_change_episodes=None)
    assert set(run_episodes(env, 20, seed=1)) == {DEFAULT_GOAL}


def test_explicit_goal():
    env = make_env(goal=(1, 1), slip_prob=0.0)
    assert env.goal == (1, 1)
    place(env, (1, 2))
    assert env.step(LEFT)[1:3] == (1.0, True)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"observation_type": "pixels"}, "observation_type"),
        ({"goal": (0, 0)}, "goal"),
        ({"goal": (7, 8)}, "goal"),
        ({"goal": (20, 3)}, "goal"),
        ({"goal": (1,)}, "goal"),
        ({"goal": (1.5, 2)}, "goal"),
        ({"goal": "a"}, "goal"),
        ({"goal_change_episodes": -1}, "goal_change_episodes"),
        ({"goal_change_episodes": 0}, "goal_change_episodes"),
        ({"goal_change_episodes": 2.5}, "goal_change_episodes"),
        ({"slip_prob": 1.5}, "slip_prob"),
        ({"slip_prob": -0.1}, "slip_prob"),
        ({"render_mode": "human"}, "render_mode"),
        ({"cell_size": 0}, "cell_size"),
    ],
)
def test_bad_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        make_env(**kwargs)


def test_bad_parameter_messages_list_choices():
    with pytest.raises(ValueError, match="onehot") as info:
        make_env(observation_type="pixels")
    assert "index" in str(info.value)


def test_bad_action():
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(4)


def test_render():
    env = make_env(render_mode="rgb_array", cell_size=8)
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (13 * 8, 13 * 8, 3) and image.dtype == np.uint8
    # Agent, goal and walls have distinct colours (sample cell centres)
    agent, goal = env.agent_cell, env.goal

    def centre(cell):
        return tuple(image[cell[0] * 8 + 4, cell[1] * 8 + 4])

    assert (
        len({centre(agent), centre(goal), centre((0, 0)), centre(next(c for c in env.free_cells if c not in (agent, goal)))})
        == 4
    )


def test_optimal_expected_steps_deterministic_equals_bfs():
    env = make_env(slip_prob=0.0)
    dist = bfs_distances(env.wall_mask, env.goal)
    mean_bfs = np.mean([dist[cell] for cell in env.free_cells if cell != env.goal])
    assert env.optimal_expected_steps() == pytest.approx(mean_bfs, abs=1e-9)
    # Sanity of BFS itself: the cell above the goal is one step away; from the top-left corner it is
    # 7 moves to the north doorway (3, 6), then 6 to (6, 9), then 1 onto the goal
    assert dist[6, 9] == 1 and dist[1, 1] == 14


def test_optimal_expected_steps_noisy():
    env = make_env()
    steps = env.expected_steps_map()
    assert np.isnan(steps[env.wall_mask]).all() and steps[env.goal] == 0.0
    free = np.array([steps[cell] for cell in env.free_cells if cell != env.goal])
    assert np.isfinite(free).all()
    # Noise can only slow the agent down
    dist = bfs_distances(env.wall_mask, env.goal)
    assert np.all(free >= np.array([dist[cell] for cell in env.free_cells if cell != env.goal]) - 1e-9)
    # Next to the goal: at best succeed w.p. 2/3 each step, so at least 1.5 steps, and not much more
    assert 1.5 <= steps[6, 9] < 3.0
    mean = env.optimal_expected_steps()
    assert mean == pytest.approx(free.mean())
    assert 14.0 < mean < 16.0


def test_optimal_expected_steps_matches_value_iteration():
    # Independent check of policy iteration by plain value iteration on T(s) = 1 + min_a sum P T
    env = make_env()
    probs = transition_matrix(env.wall_mask)
    goal_idx = env.cell_to_index(env.goal)
    values = np.zeros(104)
    for _ in range(5000):
        new = 1.0 + (probs @ values).min(axis=0)
        new[goal_idx] = 0.0
        if np.max(np.abs(new - values)) < 1e-12:
            break
        values = new
    steps = env.expected_steps_map()
    np.testing.assert_allclose([steps[cell] for cell in env.free_cells], values, atol=1e-8)


def test_optimal_expected_steps_discounted_policy():
    env = make_env()
    # The discounted-optimal policy cannot need fewer expected steps than the step-minimising one
    assert env.optimal_expected_steps(gamma=0.9) >= env.optimal_expected_steps() - 1e-9
    assert env.optimal_expected_steps(gamma=0.99) == pytest.approx(env.optimal_expected_steps(), rel=1e-3)
    with pytest.raises(ValueError, match="gamma"):
        expected_steps_to_goal(env.wall_mask, env.goal, gamma=1.0)


def test_optimal_expected_steps_other_goal():
    env = make_env(goal=(1, 1))
    assert env.optimal_expected_steps() > env.optimal_expected_steps(goal=DEFAULT_GOAL)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), actions=st.lists(st.integers(0, 3), min_size=1, max_size=60))
def test_random_walks_stay_consistent(seed, actions):
    env = make_env(goal_change_episodes=2)
    obs, info = env.reset(seed=seed)
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        cell = info["cell"]
        assert not env.wall_mask[cell] and env.observation_space.contains(obs)
        assert int(obs.argmax()) == env.cell_to_index(cell)
        assert reward == float(terminated) and terminated == (cell == env.goal) and not truncated
        if terminated:
            obs, info = env.reset()
            assert info["cell"] != env.goal


def test_sb3_vec_env():
    from stable_baselines3.common.env_util import make_vec_env

    register_envs()
    vec_env = make_vec_env("FourRooms-v0", n_envs=2, seed=0)
    obs = vec_env.reset()
    assert obs.shape == (2, 104)
    for _ in range(20):
        obs, rewards, dones, infos = vec_env.step(np.array([vec_env.action_space.sample() for _ in range(2)]))
        assert obs.shape == (2, 104) and all("cell" in info for info in infos)
