import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib.figure import Figure  # noqa: E402

from sb3_options.envs import DEFAULT_GOAL, FourRoomsEnv, register_envs  # noqa: E402
from sb3_options.plots import (  # noqa: E402
    bottleneck_termination_ratio,
    plot_option_trajectory,
    plot_termination_maps,
    rollout_option_trajectory,
    termination_maps_from_model,
)

NUM_OPTIONS = 3


class FakePolicy:
    """Termination probability of option k in cell index i is (i + k) / (104 + NUM_OPTIONS)."""

    def __init__(self, env: FourRoomsEnv):
        self.env = env
        self.calls = []

    def termination_probabilities(self, obs_batch: np.ndarray) -> np.ndarray:
        self.calls.append(obs_batch.shape)
        if self.env.observation_type == "onehot":
            indices = obs_batch.argmax(axis=1)
        else:
            indices = obs_batch.astype(int)
        return (indices[:, None] + np.arange(NUM_OPTIONS)[None]) / (104 + NUM_OPTIONS)


class FakeModel:
    """Walks right, then down; option = 0 in the left half of the grid, 1 in the right, 2 below row 6."""

    def __init__(self, env: FourRoomsEnv):
        self.env = env
        self.policy = FakePolicy(env)
        self.episode_starts = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        assert observation.shape[0] == 1 and episode_start.shape == (1,)
        self.episode_starts.append(bool(episode_start[0]))
        row, col = self.env.agent_cell
        option = 2 if row > 6 else (0 if col < 6 else 1)
        action = 1 if self.env.wall_mask[row, col + 1] else 3
        return np.array([action]), np.array([option])


@pytest.mark.parametrize("observation_type", ["onehot", "index"])
def test_termination_maps_from_model(observation_type):
    register_envs()
    import gymnasium as gym

    env = gym.make("FourRooms-v0", observation_type=observation_type)
    unwrapped = env.unwrapped
    model = FakeModel(unwrapped)
    maps = termination_maps_from_model(model, env)
    assert maps.shape == (NUM_OPTIONS, 13, 13)
    # One batched query with all free cells
    expected_obs_shape = (104,) if observation_type == "index" else (104, 104)
    assert model.policy.calls == [expected_obs_shape]
    assert np.isnan(maps[:, unwrapped.wall_mask]).all()
    assert not np.isnan(maps[:, ~unwrapped.wall_mask]).any()
    for index, cell in enumerate(unwrapped.free_cells):
        for k in range(NUM_OPTIONS):
            assert maps[k, cell[0], cell[1]] == pytest.approx((index + k) / (104 + NUM_OPTIONS))


def test_termination_maps_bad_shape():
    env = FourRoomsEnv()

    class BadModel:
        class policy:  # noqa: N801
            @staticmethod
            def termination_probabilities(obs_batch):
                return np.zeros(len(obs_batch))

    with pytest.raises(ValueError, match="termination_probabilities"):
        termination_maps_from_model(BadModel(), env)


def test_plot_termination_maps(tmp_path):
    env = FourRoomsEnv()
    maps = termination_maps_from_model(FakeModel(env), env)
    fig = plot_termination_maps(maps, env.wall_mask, goal=env.goal)
    assert isinstance(fig, Figure)
    # One panel per option plus the colorbar
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == [f"option {k}" for k in range(NUM_OPTIONS)]
    path = tmp_path / "termination.png"
    fig.savefig(path)
    assert path.stat().st_size > 1000

    # Into given axes, with titles and a grid layout
    fig2 = Figure()
    axes = fig2.subplots(1, NUM_OPTIONS)
    out = plot_termination_maps(maps, env.wall_mask, axes=axes, titles=["a", "b", "c"], colorbar=False)
    assert out is fig2 and [ax.get_title() for ax in axes] == ["a", "b", "c"]
    fig3 = plot_termination_maps(maps, env.wall_mask, ncols=2)
    assert sum(ax.get_visible() and bool(ax.get_title()) for ax in fig3.axes) == NUM_OPTIONS
    fig3.savefig(tmp_path / "grid.png")


def test_plot_termination_maps_bad_input():
    env = FourRoomsEnv()
    with pytest.raises(ValueError, match="termination_probs"):
        plot_termination_maps(np.zeros((2, 5, 5)), env.wall_mask)
    with pytest.raises(ValueError, match="titles"):
        plot_termination_maps(np.zeros((2, 13, 13)), env.wall_mask, titles=["x"])


def test_plot_termination_maps_other_grid(tmp_path):
    # Not tied to four rooms: any (H, W) grid
    wall_mask = np.zeros((4, 6), dtype=bool)
    wall_mask[0] = True
    probs = np.random.default_rng(0).random((2, 4, 6))
    probs[:, wall_mask] = np.nan
    fig = plot_termination_maps(probs, wall_mask, goal=(2, 3))
    fig.savefig(tmp_path / "small.png")


def test_rollout_option_trajectory():
    env = FourRoomsEnv(goal_change_episodes=None, slip_prob=0.0)
    model = FakeModel(env)
    trajectory = rollout_option_trajectory(model, env, seed=0, max_steps=1000)
    cells = [cell for cell, _ in trajectory]
    # Starts at the reset cell, ends where the episode stopped
    assert cells[0] == FourRoomsEnv(goal_change_episodes=None).reset(seed=0)[1]["cell"]
    assert model.episode_starts[0] and not any(model.episode_starts[1:])
    # Options as chosen by the fake model in each cell
    for cell, option in trajectory[:-1]:
        assert option == (2 if cell[0] > 6 else (0 if cell[1] < 6 else 1))
    # Consecutive cells are at most one move apart
    assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) <= 1 for a, b in zip(cells, cells[1:], strict=False))
    assert len(trajectory) == len(model.episode_starts) + 1


def test_rollout_reaches_goal():
    env = FourRoomsEnv(goal=(1, 11), slip_prob=0.0)
    # The fake policy walks right, so it reaches (1, 11) from any start in row 1 of the top-right room
    seed = next(
        s for s in range(1000) if FourRoomsEnv(goal=(1, 11)).reset(seed=s)[1]["cell"] in [(1, c) for c in range(7, 11)]
    )
    trajectory = rollout_option_trajectory(FakeModel(env), env, seed=seed)
    assert trajectory[-1][0] == (1, 11) and 2 <= len(trajectory) <= 5
    assert all(option == 1 for _, option in trajectory)


def test_rollout_max_steps():
    env = FourRoomsEnv(goal_change_episodes=None, slip_prob=0.0)
    trajectory = rollout_option_trajectory(FakeModel(env), env, seed=1, max_steps=5)
    assert len(trajectory) == 6


def test_plot_option_trajectory(tmp_path):
    env = FourRoomsEnv(goal_change_episodes=None, slip_prob=0.0)
    trajectory = rollout_option_trajectory(FakeModel(env), env, seed=0, max_steps=50)
    fig = plot_option_trajectory(trajectory, env.wall_mask, goal=DEFAULT_GOAL, num_options=NUM_OPTIONS, title="rollout")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    used = sorted({option for _, option in trajectory[:-1]})
    assert labels == [f"option {k}" for k in used]
    # One line segment per move (grid lines are axhline/axvline, which span the axes)
    segments = [line for line in ax.get_lines() if len(line.get_xdata()) == 2 and line.get_linewidth() == 2.5]
    assert len(segments) == len(trajectory) - 1
    path = tmp_path / "trajectory.png"
    fig.savefig(path)
    assert path.stat().st_size > 1000


def test_plot_option_trajectory_bad_input():
    env = FourRoomsEnv()
    with pytest.raises(ValueError, match="trajectory"):
        plot_option_trajectory([], env.wall_mask)
    with pytest.raises(ValueError, match="options"):
        plot_option_trajectory([((1, 1), 3), ((1, 2), 3)], env.wall_mask, num_options=2)


def test_doorways_are_the_four_bottlenecks():
    env = FourRoomsEnv()
    assert env.doorways == [(3, 6), (6, 2), (7, 9), (10, 6)]
    assert DEFAULT_GOAL in env.doorways


def test_bottleneck_termination_ratio():
    env = FourRoomsEnv()
    maps = np.where(env.wall_mask, np.nan, 0.1)[None].repeat(3, axis=0)
    for row, col in env.doorways:
        maps[0, row, col] = 0.5
    maps[2] = np.where(env.wall_mask, np.nan, 0.0)
    maps[2, 1, 1] = 0.2  # terminates at one room cell only
    assert bottleneck_termination_ratio(maps, env.doorways, options=[0]) == pytest.approx(5.0)
    assert bottleneck_termination_ratio(maps, env.doorways, options=[1]) == pytest.approx(1.0)
    assert bottleneck_termination_ratio(maps, env.doorways, options=[0, 1]) == pytest.approx(3.0)
    # The goal is left out of both means
    assert bottleneck_termination_ratio(maps, env.doorways, options=[0], exclude=[DEFAULT_GOAL]) == pytest.approx(5.0)
    assert bottleneck_termination_ratio(maps, env.doorways, options=[2]) == 0.0
    maps[2, 1, 1] = 0.0
    assert np.isnan(bottleneck_termination_ratio(maps, env.doorways, options=[2]))
    maps[2, 3, 6] = 0.3
    assert bottleneck_termination_ratio(maps, env.doorways, options=[2]) == float("inf")
    with pytest.raises(ValueError, match="options must be"):
        bottleneck_termination_ratio(maps, env.doorways, options=[3])
    with pytest.raises(ValueError, match="bottlenecks must hold"):
        bottleneck_termination_ratio(maps, [DEFAULT_GOAL], exclude=[DEFAULT_GOAL])


def test_rooms_are_the_four_regions_the_doorways_join():
    env = FourRoomsEnv()
    sizes = sorted(int((env.rooms == room).sum()) for room in range(4))
    assert env.rooms.max() == 3 and sum(sizes) == len(env.free_cells) - len(env.doorways)
    assert sizes == [20, 25, 25, 30]
    assert all(env.rooms[cell] == -1 for cell in env.doorways)
    assert env.rooms[1, 1] != env.rooms[1, 7] != env.rooms[8, 7] != env.rooms[8, 1]


def test_room_purity_is_each_options_share_of_its_most_visited_room():
    from sb3_options.plots.option_maps import room_purity

    rooms = FourRoomsEnv().rooms
    door = FourRoomsEnv().doorways[0]
    first = [((1, 1), 0), ((1, 2), 0), (door, 0), ((1, 7), 1), ((1, 8), 1)]
    second = [((8, 1), 1), ((2, 7), 1), ((8, 8), 2)]
    # option 0: two steps in room 0 (the doorway left out); option 1: three in the north-east room, one elsewhere
    assert room_purity([first, second], rooms, [0, 1]) == pytest.approx((1.0 + 0.75) / 2)
    assert room_purity([first, second], rooms, [1]) == pytest.approx(0.75)
    assert np.isnan(room_purity([first], rooms, [3]))
