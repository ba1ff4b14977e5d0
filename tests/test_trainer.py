"""The batched trainer against the reference implementation (agent.reference), itself, and hand computations."""

import dataclasses
import itertools

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.agent.reference import reference_dqn
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.training.engines import Simulator, greedy_returns
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train
from pendulum_dqn.training.update import td_loss

SHORT = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=8, target_period=50,
                  replay_capacity=256)


def spec(variant="standard", seed=0, config=SHORT):
    return RunSpec(variant, seed, variant_config(variant, config))


ENGINES = ["native", "torch"]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("variant", ["standard", "no-target", "no-replay", "no-replay-no-target"])
def test_agrees_with_the_reference_implementation(variant, engine):
    """Same streams, 400 steps, 273 updates, the ring buffer wrapping for capacity 256."""
    batched = train([spec(variant, seed=4)], engine=engine)[0]
    reference = reference_dqn(4, variant_config(variant, SHORT))
    # rewards are 0, 1 or -100: equal returns mean the same actions were taken
    np.testing.assert_array_equal(batched.train_return, reference["train_return"])
    # float32 rounding differs between bmm (or the C kernel) and addmm; 1e-4 relative is ~1000 ulps of slack
    np.testing.assert_allclose(batched.loss, reference["loss"], rtol=1e-4)
    for name, value in reference["parameters"].items():
        np.testing.assert_allclose(batched.parameters[name], value, rtol=0, atol=1e-5, err_msg=name)


GAP_OPTIONS = {"loss": ("mse", "huber"), "double_q": (False, True), "optimizer": ("adamw", "adam"),
               "max_grad_norm": (0.0, 0.05)}
"""Each of the gap study's fields at the course's value and at the other (a clip small enough to act)."""
COMBINATIONS = [dict(zip(GAP_OPTIONS, values)) for values in itertools.product(*GAP_OPTIONS.values())][1:]


def combination_id(options):
    return "-".join(f"{name}={value}" for name, value in options.items())


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("options", COMBINATIONS, ids=combination_id)
def test_every_combination_of_the_gap_fields_agrees_with_the_reference_implementation(options, engine):
    """Huber loss, double Q, Adam and the gradient clip, in all 15 combinations besides the
    course's, against the reference's F.smooth_l1_loss, argmax-then-gather, torch.optim.Adam
    and clip_grad_norm_; as test_agrees_with_the_reference_implementation."""
    config = dataclasses.replace(SHORT, **options)
    batched = train([RunSpec("standard", 4, config)], engine=engine)[0]
    reference = reference_dqn(4, config)
    np.testing.assert_array_equal(batched.train_return, reference["train_return"])
    np.testing.assert_allclose(batched.loss, reference["loss"], rtol=1e-4)
    for name, value in reference["parameters"].items():
        np.testing.assert_allclose(batched.parameters[name], value, rtol=0, atol=1e-5, err_msg=name)


@pytest.mark.parametrize("name", GAP_OPTIONS)
def test_each_gap_field_changes_the_run(name):
    """Each field alone moves the weights well beyond the agreement tolerance above, so that
    agreement is not that of two runs of the course's DQN."""
    default = train([spec()])[0]
    changed = train([RunSpec("standard", 0, dataclasses.replace(SHORT, **{name: GAP_OPTIONS[name][1]}))])[0]
    assert max(np.abs(default.parameters[k] - changed.parameters[k]).max() for k in default.parameters) > 1e-4


@pytest.mark.parametrize("engine", ENGINES)
def test_batch_invariance(engine):
    """A run trained alone equals the same run inside a batch of 8 mixed runs."""
    alone = train([spec("no-replay", seed=3)], engine=engine)[0]
    batch = [spec(v, s) for v in ["standard", "no-target", "no-replay", "no-replay-no-target"] for s in (2, 3)]
    together = train(batch, engine=engine)[batch.index(spec("no-replay", seed=3))]
    np.testing.assert_array_equal(alone.train_return, together.train_return)
    np.testing.assert_array_equal(alone.eval_return, together.eval_return)
    # bmm over 1 or 8 matrices may block the float32 sums differently: allow a few ulps
    # (the native engine's runs are bit-identical; tests/test_native.py checks that)
    np.testing.assert_allclose(alone.loss, together.loss, rtol=1e-5)
    for name in alone.parameters:
        np.testing.assert_allclose(alone.parameters[name], together.parameters[name], rtol=0, atol=1e-6)


def test_same_seed_bitwise_equal_different_seed_differs():
    first, second = train([spec(seed=9)])[0], train([spec(seed=9)])[0]
    other = train([spec(seed=10)])[0]
    for name in first.parameters:
        assert np.array_equal(first.parameters[name], second.parameters[name])
        assert not np.array_equal(first.parameters[name], other.parameters[name])
    assert np.array_equal(first.loss, second.loss, equal_nan=True)
    assert not np.array_equal(first.train_return, other.train_return)


def test_records_have_documented_shapes():
    result = train([spec()])[0]
    assert result.train_return.shape == result.train_discounted_return.shape == (4,)
    assert result.loss.shape == result.epsilon.shape == (4,)
    assert np.isnan(result.loss[0]) and np.all(np.isfinite(result.loss[1:]))  # learning starts at 128
    assert result.epsilon[0] == pytest.approx(0.9)
    assert result.eval_episodes.tolist() == [2, 4]
    assert result.eval_return.shape == result.eval_discounted_return.shape == (2, 8)
    assert result.parameters["w2"].shape == (64, 64)


def constant_q(values):
    """Stacked parameters of one network whose Q(s, ·) = values for every s."""
    values = torch.as_tensor(values, dtype=torch.float32)
    hidden = 4
    return {"w1": torch.zeros(1, 2, hidden), "b1": torch.zeros(1, 1, hidden),
            "w2": torch.zeros(1, hidden, hidden), "b2": torch.zeros(1, 1, hidden),
            "w3": torch.zeros(1, hidden, len(values)), "b3": values[None, None]}


def test_td_target_bootstraps_through_truncation():
    """Two transitions, the second the 100th step of an episode (truncated).

    Online Q ≡ (0.5, 1.0, 2.0), target Q ≡ (1.0, 3.0, -1.0), γ = 0.9.
      t = 42:  a = 0, r = 1    y = 1 + 0.9·3 = 3.7,  δ = 0.5 - 3.7 = -3.2
      t = 100: a = 2, r = 0    y = 0 + 0.9·3 = 2.7,  δ = 2.0 - 2.7 = -0.7
    loss = (3.2² + 0.7²) / 2 = (10.24 + 0.49) / 2 = 5.365.
    Treating the time limit as terminal would give y = 0 at t = 100 and loss 7.12.
    """
    online, target = constant_q([0.5, 1.0, 2.0]), constant_q([1.0, 3.0, -1.0])
    observations = torch.tensor([[[0.3, 1.0], [-2.0, 4.0]]])
    batch = (observations, torch.tensor([[0, 2]]), torch.tensor([[1.0, 0.0]]), observations.flip(1))
    assert td_loss(online, target, batch, gamma=0.9).item() == pytest.approx(5.365)


def test_greedy_returns_hand_computed():
    """Q prefers action 15 (zero torque) everywhere; from upright at rest the pendulum
    stays upright for all 100 steps: return 100, discounted (1 - γ^100) / (1 - γ)."""
    values = np.zeros(31)
    values[15] = 1.0
    states = np.zeros((1, 1, 2))
    undiscounted, discounted = greedy_returns(constant_q(values), states, gamma=0.95, pendulum=PendulumConfig(),
                                              simulator=Simulator(torch.device("cpu")))
    assert undiscounted.item() == 100.0
    assert discounted.item() == pytest.approx((1 - 0.95**100) / (1 - 0.95))


def test_runs_must_share_non_variant_fields():
    with pytest.raises(ValueError, match="gamma"):
        train([spec(), RunSpec("standard", 1, dataclasses.replace(SHORT, gamma=0.9))])


def test_standard_dqn_clearly_beats_a_random_policy():
    """Three seeds, 100 episodes (a tenth of the default budget): the greedy policies'
    mean discounted return from the 100 evaluation states beats uniform random actions
    (≈ 0.8) by a wide margin (seen here: ≈ 4.6)."""
    from pendulum_dqn.agent.streams import evaluation_states
    from pendulum_dqn.analysis.evaluation import rollouts

    config = DQNConfig(episodes=100, eval_every_episodes=100)
    results = train([RunSpec("standard", seed, config) for seed in range(3)])
    learned = np.mean([result.eval_discounted_return[-1].mean() for result in results])
    rng = np.random.default_rng(0)
    random_return = rollouts(lambda states: rng.integers(0, 31, len(states)),
                             evaluation_states(config.n_eval_states, config.eval_seed)).returns(config.gamma).mean()
    assert learned > random_return + 2.0


@pytest.mark.parametrize("engine", ENGINES)
def test_best_checkpoint_is_chosen_on_validation_and_scored_on_test(engine):
    """The checkpoint is the first maximum of the validation curve; its kept weights, replayed
    by the plain NumPy rollout, give that curve point on the validation states and the run's
    'best' row on the held-out test states; the final weights give the 'final' row."""
    from pendulum_dqn.agent.streams import evaluation_states
    from pendulum_dqn.analysis.evaluation import rollouts
    from pendulum_dqn.storage.policy import greedy_policy
    from pendulum_dqn.training.protocol import TEST_ROWS

    config = DQNConfig(episodes=16, eval_every_episodes=2, n_eval_states=8, n_test_states=24, replay_capacity=512)
    result = train([RunSpec("standard", 3, config)], engine=engine)[0]
    validation = result.eval_discounted_return.mean(-1)  # (V,)
    assert result.best_index == int(np.argmax(validation)) and len(np.unique(validation)) > 1
    assert result.test_discounted_return.shape == (len(TEST_ROWS), 24)
    validation_states = evaluation_states(8, config.eval_seed)
    test_states = evaluation_states(24, config.test_seed)
    assert not np.isin(test_states, validation_states).any()
    best, final = greedy_policy(result.best_parameters), greedy_policy(result.parameters)
    np.testing.assert_allclose(rollouts(best, validation_states).returns(config.gamma),
                               result.eval_discounted_return[result.best_index], atol=1e-9)
    np.testing.assert_allclose(rollouts(best, test_states).returns(config.gamma),
                               result.test_discounted_return[TEST_ROWS.index("best")], atol=1e-9)
    np.testing.assert_allclose(rollouts(final, test_states).returns(),
                               result.test_return[TEST_ROWS.index("final")], atol=1e-9)
