"""kappa / eta sequences of each counting rule on scripted option choices, per env, with episode resets."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sb3_options import DeliberationCostCallback, FlexibleDeliberationCost

# Two envs, six steps. Columns: episode start, termination of the previous option, option chosen.
# env 0: start w0 | keep w0 | terminate, re-choose w0 | terminate, switch to w1 | keep w1 | new episode w1
# env 1: start w2 | terminate, re-choose w2 | same | keep w2 | terminate, switch to w3 | keep w3
STARTS = np.array([[1, 1], [0, 0], [0, 0], [0, 0], [0, 0], [1, 0]], dtype=bool)
TERMINATIONS = np.array([[0, 0], [0, 1], [1, 1], [1, 0], [0, 1], [0, 0]], dtype=bool)
OPTIONS = np.array([[0, 2], [0, 2], [0, 2], [1, 2], [1, 3], [1, 3]])

EXPECTED_KAPPA = {
    "duration": [[0, 0], [1, 1], [2, 2], [0, 3], [1, 0], [0, 1]],
    "reselect": [[0, 0], [0, 1], [1, 2], [0, 2], [0, 0], [0, 0]],
    "literal": [[0, 0], [0, 1], [1, 2], [2, 2], [2, 3], [2, 3]],
}


def run_script(cost: FlexibleDeliberationCost) -> tuple[np.ndarray, np.ndarray]:
    kappas, etas = [], []
    previous = OPTIONS[0]
    for starts, terminations, options in zip(STARTS, TERMINATIONS, OPTIONS, strict=True):
        etas.append(cost.step(options, previous, terminations, starts))
        kappas.append(cost.kappa.copy())
        previous = options
    return np.array(kappas), np.array(etas)


@pytest.mark.parametrize("rule", sorted(EXPECTED_KAPPA))
def test_kappa_and_eta_sequences(rule):
    kappas, etas = run_script(FlexibleDeliberationCost(n_envs=2, kappa_rule=rule))
    expected = np.array(EXPECTED_KAPPA[rule], dtype=float)
    np.testing.assert_array_equal(kappas, expected)
    np.testing.assert_allclose(etas, 1.0 / (1.0 + expected), rtol=1e-6)


def test_envs_are_independent():
    # Env 1 alone follows the same sequence as in the two-env run.
    cost = FlexibleDeliberationCost(n_envs=1, kappa_rule="duration")
    previous = OPTIONS[0, 1:]
    out = []
    for starts, terminations, options in zip(STARTS[:, 1:], TERMINATIONS[:, 1:], OPTIONS[:, 1:], strict=True):
        cost.step(options, previous, terminations, starts)
        out.append(cost.kappa[0])
        previous = options
    np.testing.assert_array_equal(out, np.array(EXPECTED_KAPPA["duration"])[:, 1])


@pytest.mark.parametrize(
    "schedule, expected",
    [
        ("inverse", lambda k: 2.0 / (1 + k)),
        ("inverse_sqrt", lambda k: 2.0 / np.sqrt(1 + k)),
        ("exponential", lambda k: 2.0 * np.exp(-0.5 * k)),
    ],
)
def test_schedules(schedule, expected):
    kappas, etas = run_script(FlexibleDeliberationCost(n_envs=2, schedule=schedule, scale=2.0, decay=0.5))
    np.testing.assert_allclose(etas, expected(kappas), rtol=1e-6)


def test_smoothing_is_a_moving_average_reset_at_episode_starts():
    cost = FlexibleDeliberationCost(n_envs=2, kappa_rule="duration", smoothing=0.5)
    _, etas = run_script(cost)
    raw = np.array(EXPECTED_KAPPA["duration"], dtype=float)
    smoothed = np.zeros(2)
    expected = []
    for step, kappa in enumerate(raw):
        smoothed = np.where(STARTS[step], kappa, 0.5 * smoothed + 0.5 * kappa)
        expected.append(1.0 / (1.0 + smoothed))
    np.testing.assert_allclose(etas, np.array(expected), rtol=1e-6)
    # Smoothing damps the jump of eta when an option changes (env 0, step 3)
    assert etas[3, 0] < 1.0


def test_reset_and_pickle_roundtrip():
    import pickle

    cost = FlexibleDeliberationCost(n_envs=2, kappa_rule="literal", schedule="exponential")
    run_script(cost)
    restored = pickle.loads(pickle.dumps(cost))
    np.testing.assert_array_equal(restored.kappa, cost.kappa)
    np.testing.assert_allclose(
        restored.step(OPTIONS[0], OPTIONS[0], [1, 1], [0, 0]), cost.step(OPTIONS[0], OPTIONS[0], [1, 1], [0, 0])
    )
    cost.reset([0])
    assert cost.kappa[0] == 0 and cost.kappa[1] > 0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(kappa_rule="steps"), "kappa_rule"),
        (dict(schedule="linear"), "schedule"),
        (dict(scale=float("nan")), "scale"),
        (dict(scale=-1.0), "scale"),
        (dict(smoothing=1.0), "smoothing"),
        (dict(decay="fast"), "decay"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, message):
    with pytest.raises((ValueError, TypeError), match=message):
        DeliberationCostCallback(**kwargs)
    with pytest.raises((ValueError, TypeError), match=message):
        FlexibleDeliberationCost(n_envs=1, **kwargs)


def test_unknown_rule_lists_accepted_values():
    with pytest.raises(ValueError, match="'duration', 'reselect', 'literal'"):
        FlexibleDeliberationCost(n_envs=1, kappa_rule="typo")


def reference_kappa(rule: str, starts, terminations, options) -> list[list[float]]:
    """Plain per-env loop of the three counting rules, written from their definitions."""
    n_steps, n_envs = len(options), len(options[0])
    out = [[0.0] * n_envs for _ in range(n_steps)]
    for env in range(n_envs):
        kappa, previous = 0.0, None
        for t in range(n_steps):
            start, option = bool(starts[t][env]), int(options[t][env])
            terminated = bool(terminations[t][env]) and not start
            if rule == "duration":
                kappa = 0.0 if start or option != previous else kappa + 1
            elif rule == "reselect":
                if start:
                    kappa = 0.0
                elif terminated:
                    kappa = kappa + 1 if option == previous else 0.0
            else:  # literal: every termination counts, nothing resets
                kappa += terminated
            out[t][env] = kappa
            previous = option
    return out


@settings(max_examples=60, deadline=None)
@given(
    data=st.data(),
    n_envs=st.integers(1, 4),
    n_steps=st.integers(1, 30),
    rule=st.sampled_from(["duration", "reselect", "literal"]),
)
def test_kappa_rules_match_reference(data, n_envs, n_steps, rule):
    num_options = data.draw(st.integers(1, 4))
    cells = st.lists(st.lists(st.booleans(), min_size=n_envs, max_size=n_envs), min_size=n_steps, max_size=n_steps)
    starts = data.draw(cells)
    starts[0] = [True] * n_envs  # every env starts with an episode
    terminations = data.draw(cells)
    options = data.draw(
        st.lists(
            st.lists(st.integers(0, num_options - 1), min_size=n_envs, max_size=n_envs), min_size=n_steps, max_size=n_steps
        )
    )
    # Between terminations and episode starts the option cannot change: enforce it on the drawn sequence
    for t in range(1, n_steps):
        for env in range(n_envs):
            if not starts[t][env] and not terminations[t][env]:
                options[t][env] = options[t - 1][env]
    cost = FlexibleDeliberationCost(n_envs=n_envs, kappa_rule=rule)
    previous = np.array(options[0])
    got = []
    for t in range(n_steps):
        eta = cost.step(np.array(options[t]), previous, np.array(terminations[t]), np.array(starts[t]))
        got.append(cost.kappa.copy())
        np.testing.assert_allclose(eta, 1.0 / (1.0 + cost.kappa), rtol=1e-6)
        previous = np.array(options[t])
    np.testing.assert_array_equal(np.array(got), np.array(reference_kappa(rule, starts, terminations, options)))


class ScriptedCost:
    """A deliberation-cost source that hands out a given eta per call, and records what it was asked."""

    def __init__(self, eta: float):
        self.eta, self.calls = eta, 0

    def deliberation_costs(self, options, previous_options, terminations, episode_starts):
        self.calls += 1
        return np.full(len(options), self.eta, dtype=np.float32)


def test_the_algorithm_asks_its_deliberation_cost_source(tmp_path):
    from sb3_options import OptionCritic

    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, n_epochs=1, deliberation_cost=0.5, seed=0)
    with pytest.raises(TypeError, match="deliberation_costs"):
        model.use_deliberation_cost_source(object())
    model._setup_learn(16)
    source = ScriptedCost(0.25)
    model.use_deliberation_cost_source(source)
    from stable_baselines3.common.callbacks import CallbackList

    callback = CallbackList([])
    callback.init_callback(model)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=16)
    assert source.calls == 16 and np.all(model.rollout_buffer.etas == 0.25)
    model.save(tmp_path / "model")  # the source is not saved with the model
    assert OptionCritic.load(tmp_path / "model").deliberation_cost_source is None
    # learn starts from the fixed cost again unless a callback hands in its own
    model.learn(16)
    assert model.deliberation_cost_source is None and np.all(model.rollout_buffer.etas == 0.5)


def test_a_cost_saved_by_0_1_0_loads_in_reward_units_and_one_in_option_gap_units_is_refused():
    cost = FlexibleDeliberationCost(n_envs=2, scale=0.5)
    run_script(cost)
    # what 0.1.0 saved: relative_to and its running gap (which did nothing in reward units) beside the counters
    saved = {**cost.__getstate__(), "relative_to": None, "gap_momentum": 0.5, "gap_scale": 1.0, "gap_updates": 0}
    restored = pickle.loads(pickle.dumps(cost))
    restored.__setstate__(saved)
    assert restored.__getstate__().keys() == cost.__getstate__().keys() and restored.config() == cost.config()
    np.testing.assert_array_equal(restored.kappa, cost.kappa)
    np.testing.assert_array_equal(run_script(restored)[1], run_script(cost)[1])
    with pytest.raises(ValueError, match=r"relative_to='option_gap'\), which sb3-options removed after 0.1.0"):
        restored.__setstate__({**saved, "relative_to": "option_gap", "gap_scale": 0.03, "gap_updates": 5})
    for removed in (dict(relative_to="option_gap"), dict(relative_to=None), dict(gap_momentum=0.9)):
        with pytest.raises(TypeError, match="unexpected keyword"):
            DeliberationCostCallback(**removed)
        with pytest.raises(TypeError, match="unexpected keyword"):
            FlexibleDeliberationCost(1, **removed)


def test_training_end_before_the_callback_was_initialised_is_a_no_op():
    # the zoo calls callbacks[0].on_training_end() in a finally block, also when learn failed before initialising them
    DeliberationCostCallback().on_training_end()
