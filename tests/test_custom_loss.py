"""A loss added the way the README's "Change the algorithm" says: one function, one name.

It trains at once with the default engine ('auto' picks the torch engine, since the C kernel
does not have it), agrees with the reference implementation (agent.reference) given the same
formula, and the native engine refuses it by name rather than training something else.
"""

import dataclasses

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.agent.losses import LOSSES, register_loss
from pendulum_dqn.agent.reference import reference_dqn
from pendulum_dqn.training.engines import choose_engine
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

SHORT = DQNConfig(episodes=4, replay_capacity=256, target_period=50, eval_every_episodes=2, n_eval_states=5,
                  n_test_states=5)


@pytest.fixture(scope="module")
def cauchy():
    """log(1 + δ²), a robust loss the study does not ship, registered for this module only."""
    @register_loss("test-cauchy")
    def loss(errors):
        return torch.log1p(errors.square())

    yield "test-cauchy"
    del LOSSES["test-cauchy"]


def test_a_registered_loss_trains_on_the_torch_engine_and_agrees_with_the_reference_implementation(cauchy):
    config = dataclasses.replace(SHORT, loss=cauchy)
    notices = []
    assert choose_engine(config, notify=notices.append) == "torch"
    assert notices == ["training on the torch engine: the CPU kernel does not support loss='test-cauchy' "
                       "(the kernel has 'mse', 'huber')"]
    batched = train([RunSpec("standard", 4, config)])[0]  # engine='auto'
    reference = reference_dqn(4, config,
                              td_loss=lambda predicted, targets: torch.log1p((predicted - targets) ** 2).mean())
    np.testing.assert_array_equal(batched.train_return, reference["train_return"])
    np.testing.assert_allclose(batched.loss, reference["loss"], rtol=1e-4)
    for name, value in reference["parameters"].items():
        np.testing.assert_allclose(batched.parameters[name], value, rtol=0, atol=1e-5, err_msg=name)
    mse = train([RunSpec("standard", 4, SHORT)], engine="torch")[0]
    assert np.abs(mse.parameters["w3"] - batched.parameters["w3"]).max() > 1e-4  # the loss was used


def test_the_native_engine_refuses_what_the_kernel_lacks(cauchy):
    config = dataclasses.replace(SHORT, loss=cauchy)
    with pytest.raises(ValueError, match="native engine cannot run this config: loss='test-cauchy'"):
        train([RunSpec("standard", 0, config)], engine="native")
    assert choose_engine(SHORT) == "native"  # the course's config stays on the kernel
    assert choose_engine(dataclasses.replace(SHORT, hidden_size=24)) == "torch"
    with pytest.raises(ValueError, match="hidden_size=24"):
        choose_engine(dataclasses.replace(SHORT, hidden_size=24), "native")


def test_an_unregistered_loss_is_refused_by_the_config():
    with pytest.raises(ValueError, match="loss must be one of"):
        DQNConfig(loss="cauchy-unregistered")
