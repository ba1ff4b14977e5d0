"""The compiled CPU kernel (native/*.c) against its slow twins, piece by piece and whole."""

import ctypes
import dataclasses
import math

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.agent.network import initial_parameters, q_values, stack_parameters
from pendulum_dqn.baselines import model
from pendulum_dqn.env.dynamics import PendulumConfig, step_states
from pendulum_dqn.training.native import bindings, build, contract
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.torch_engine.optimizer import StackedAdamW
from pendulum_dqn.training.trainer import train
from pendulum_dqn.training.update import td_loss

PENDULUM = PendulumConfig()


@pytest.fixture(scope="module")
def kernel():
    return bindings.kernel(64, PENDULUM.n_actions, 128)


def networks(seed, count=1):
    rng = np.random.default_rng(seed)
    return [initial_parameters(rng, hidden_size=64, n_actions=PENDULUM.n_actions) for _ in range(count)]


def test_parameter_rows_round_trip(kernel):
    parameters = networks(0, 3)
    flat = kernel.flatten(parameters)
    assert flat.shape == (3, kernel.parameter_count)
    back = kernel.unflatten(flat)
    for name in parameters[0]:
        np.testing.assert_array_equal(back[name], np.stack([p[name] for p in parameters]))


def test_pendulum_step_is_numpy_bit_for_bit(kernel):
    """Every action from 2,000 states, the |θ̇| = 15 edges and θ = ±π included."""
    rng = np.random.default_rng(1)
    states = np.stack([rng.uniform(-math.pi, math.pi, 2000), rng.uniform(-16, 16, 2000)], -1)
    states[:4] = [[-math.pi, 15.0], [math.pi - 1e-12, -15.0], [0.0, 0.0], [0.1 * math.pi, 14.999]]
    actions = rng.integers(0, PENDULUM.n_actions, len(states))
    actions[:PENDULUM.n_actions] = np.arange(PENDULUM.n_actions)
    expected_states, expected_rewards = step_states(states, actions, PENDULUM)
    stepped = states.copy()
    rewards = kernel.pendulum_steps(stepped, actions, PENDULUM)
    assert np.array_equal(stepped, expected_states)
    assert np.array_equal(rewards, expected_rewards)


def test_pendulum_stepper_is_step_states_and_falls_back_without_a_compiler(monkeypatch):
    rng = np.random.default_rng(2)
    states = np.stack([rng.uniform(-math.pi, math.pi, (7, 3)), rng.uniform(-16, 16, (7, 3))], -1)  # (7, 3, 2)
    actions = rng.integers(0, PENDULUM.n_actions, (7, 3))
    before = states.copy()
    expected_states, expected_rewards = step_states(states, actions, PENDULUM)
    for _ in range(2):
        stepped, rewards = model.pendulum_stepper(PENDULUM)(states, actions)
        assert np.array_equal(stepped, expected_states) and np.array_equal(rewards, expected_rewards)
        assert np.array_equal(states, before)  # the input is left alone

        def no_compiler(*_):
            raise build.NativeBuildError("no C compiler")

        monkeypatch.setattr(model, "kernel", no_compiler)  # the second pass: NumPy's step


def test_pendulum_step_follows_the_config(kernel):
    other = dataclasses.replace(PENDULUM, friction=0.0, gravity=3.7, integrator_substeps=2, max_torque=2.0)
    states = np.array([[0.5, 1.0], [-3.0, 14.0]])
    expected_states, expected_rewards = step_states(states, np.array([0, 30]), other)
    rewards = kernel.pendulum_steps(states, np.array([0, 30]), other)
    assert np.array_equal(states, expected_states) and np.array_equal(rewards, expected_rewards)


def test_tanh_within_3e7_of_torch(kernel):
    x = np.concatenate([np.linspace(-12, 12, 200_000, dtype=np.float32),
                        np.array([0.0, -0.0, 3e-4, -3e-4, 4e-4, 1e-30], dtype=np.float32),
                        np.zeros(10, dtype=np.float32)])
    got = kernel.tanh(x)
    np.testing.assert_allclose(got, torch.tanh(torch.from_numpy(x)).numpy(), rtol=0, atol=3e-7)
    assert np.all(np.abs(got) <= 1.0)


def minibatch(seed, size=128):
    rng = np.random.default_rng(seed)
    rows = np.empty((size, 6), dtype=np.float32)
    rows[:, 0], rows[:, 4] = rng.uniform(-math.pi, math.pi, (2, size))
    rows[:, 1], rows[:, 5] = rng.uniform(-8, 8, (2, size))
    rows[:, 2] = rng.integers(0, PENDULUM.n_actions, size)
    rows[:, 3] = rng.choice([0.0, 1.0, -100.0], size)
    return rows


@pytest.mark.parametrize("loss, double_q, max_grad_norm", [
    ("mse", False, 0.0), ("huber", False, 0.0), ("mse", True, 0.0), ("huber", True, 0.0), ("mse", False, 5.0),
    ("huber", True, 0.1)])
def test_loss_and_gradient_match_autograd(kernel, loss, double_q, max_grad_norm):
    """The hand-written C gradient against autograd on the readable td_loss (then clip_grad_norm_)."""
    online_np, target_np = networks(2, 2)
    rows = minibatch(3)
    hyperparameters = bindings.Hyperparameters(gamma=0.95, max_grad_norm=max_grad_norm, huber=int(loss == "huber"),
                                             double_q=int(double_q))
    loss_value, gradient = kernel.loss_and_gradient(kernel.flatten([online_np])[0], kernel.flatten([target_np])[0],
                                                    rows, hyperparameters)
    stacked = stack_parameters([online_np], torch.device("cpu"))
    online = {name: value.requires_grad_() for name, value in stacked.items()}
    target = stack_parameters([target_np], torch.device("cpu"))
    batch = (torch.from_numpy(rows[None, :, 0:2]), torch.from_numpy(rows[None, :, 2]).long(),
             torch.from_numpy(rows[None, :, 3]), torch.from_numpy(rows[None, :, 4:6]))
    expected_loss = td_loss(online, target, batch, 0.95, loss=loss, double_q=double_q)[0]
    expected_loss.backward()
    if max_grad_norm:
        norm = torch.nn.utils.clip_grad_norm_(list(online.values()), max_grad_norm)
        assert norm > 2 * max_grad_norm  # the clip acts on this minibatch
    assert loss_value == pytest.approx(expected_loss.item(), rel=2e-6)
    got = kernel.unflatten(gradient[None])
    for name, tensor in online.items():
        scale = tensor.grad.abs().max().item()
        np.testing.assert_allclose(got[name], tensor.grad.numpy(), rtol=0, atol=2e-5 * scale, err_msg=name)


def test_adamw_matches_torch(kernel):
    """Ten steps from the same gradients as StackedAdamW (torch's fused AdamW kernel)."""
    parameters = kernel.flatten(networks(4))[0]
    rng = np.random.default_rng(5)
    gradients = rng.normal(0, 1e-2, (10, kernel.parameter_count)).astype(np.float32)
    exp_avg, exp_avg_sq = np.zeros_like(parameters), np.zeros_like(parameters)
    expected = torch.from_numpy(parameters.copy())
    optimizer = StackedAdamW([expected], lr=1e-3, weight_decay=0.01)
    hyperparameters = bindings.Hyperparameters.of(DQNConfig(learning_rate=1e-3, weight_decay=0.01), (0.9, 0.999), 1e-8)
    for step, gradient in enumerate(gradients, start=1):
        kernel.adamw(parameters, exp_avg, exp_avg_sq, gradient, hyperparameters, step)
        optimizer.step([torch.from_numpy(gradient)])
    # the C loop orders its float32 operations as written (no contraction, the moments' flush
    # below FLT_MIN), torch's fused kernel its own way: a few ulps apart after ten steps of 1e-3
    np.testing.assert_allclose(parameters, expected.numpy(), rtol=0, atol=1e-6)


def test_greedy_actions_match_torch(kernel):
    parameters = networks(6)[0]
    states = np.random.default_rng(7).uniform(-3, 3, (500, 2))
    expected = q_values(stack_parameters([parameters], torch.device("cpu")),
                        torch.from_numpy(states[None]).float())[0].argmax(-1).numpy()
    got = kernel.greedy_actions(kernel.flatten([parameters])[0], states)
    assert np.mean(got == expected) >= 0.998  # a near-tie may round either way


def test_greedy_values_match_torch_and_belong_to_the_greedy_action(kernel):
    parameters = networks(10, 2)
    states = np.random.default_rng(11).uniform(-3, 3, (2, 300, 2))
    q = q_values(stack_parameters(parameters, torch.device("cpu")), torch.from_numpy(states).float()).numpy()
    flat = kernel.flatten(parameters)
    got = kernel.greedy_values(flat, states)
    assert got.shape == (2, 300) and got.dtype == np.float32
    np.testing.assert_allclose(got, q.max(-1), rtol=0, atol=1e-5)
    for r in range(2):  # the value of the action greedy_actions picks, so the greedy action's own Q
        actions = kernel.greedy_actions(flat[r], states[r])
        np.testing.assert_allclose(got[r], q[r, np.arange(300), actions], rtol=0, atol=1e-5)


def scan_argmax(q):
    """The slow twin of the output layer's argmax: the scan that keeps the first strictly greater value."""
    best = 0
    for a in range(1, len(q)):
        if q[a] > q[best]:
            best = a
    return best


@pytest.mark.parametrize("case", ["all equal", "two maxima", "signed zeros", "last action", "all -inf",
                                  "NaN first", "NaN inside", "random"])
def test_output_argmax_is_the_scan_ties_zeros_and_nan_included(kernel, case):
    """With the last hidden layer at 0, Q is the output bias exactly, so each case sets Q itself."""
    n = PENDULUM.n_actions
    q = np.random.default_rng(13).normal(size=n).astype(np.float32) - 5
    if case == "all equal":
        q[:] = 1.5
    elif case == "two maxima":
        q[[7, 20]] = 3.0
    elif case == "signed zeros":
        q[[3, 18]] = np.float32(-0.0), np.float32(0.0)
    elif case == "last action":
        q[n - 1] = 9.0
    elif case == "all -inf":
        q[:] = -np.inf
    elif case == "NaN first":
        q[0], q[12] = np.nan, 9.0
    elif case == "NaN inside":
        q[[4, 12]] = np.nan, 9.0
    parameters = networks(12)[0]
    parameters["b3"] = q[None].copy()
    actions = kernel.output_argmax(kernel.flatten([parameters])[0], np.zeros((9, 64), np.float32))  # 8 + 1 rows
    assert actions.tolist() == [scan_argmax(q)] * 9


def test_greedy_rewards_match_torch(kernel):
    """Greedy episodes of two networks from 150 states (two blocks of 128), against the torch path."""
    from pendulum_dqn.training.engines import Simulator, greedy_returns

    parameters = networks(8, 2)
    states = np.random.default_rng(9).uniform(-3, 3, (2, 150, 2))
    rewards = kernel.greedy_rewards(kernel.flatten(parameters), states, PENDULUM)
    undiscounted, _ = greedy_returns(stack_parameters(parameters, torch.device("cpu")), states, gamma=0.95,
                                     pendulum=PENDULUM, simulator=Simulator(torch.device("cpu")))
    assert rewards.shape == (2, 150, PENDULUM.horizon)
    assert np.mean(rewards.sum(-1) == undiscounted) >= 0.99  # a near-tie may round either way


SHORT = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=8, target_period=50, replay_capacity=256)


@pytest.mark.parametrize("variant", ["standard", "no-target", "no-replay", "no-replay-no-target"])
def test_native_engine_agrees_with_torch_engine(variant):
    config = variant_config(variant, SHORT)
    fast, readable = (train([RunSpec(variant, 11, config)], engine=engine)[0] for engine in ("native", "torch"))
    np.testing.assert_array_equal(fast.train_return, readable.train_return)
    np.testing.assert_array_equal(fast.eval_return, readable.eval_return)
    np.testing.assert_allclose(fast.loss, readable.loss, rtol=1e-4)
    np.testing.assert_allclose(fast.eval_greedy_value, readable.eval_greedy_value, rtol=0, atol=1e-5)
    np.testing.assert_allclose(fast.eval_parameter_norm, readable.eval_parameter_norm, rtol=1e-6)
    for name in fast.parameters:
        np.testing.assert_allclose(fast.parameters[name], readable.parameters[name], rtol=0, atol=1e-5)


def test_native_runs_are_independent_of_their_batch_bit_for_bit():
    alone = train([RunSpec("no-replay", 3, variant_config("no-replay", SHORT))])[0]
    batch = [RunSpec(v, s, variant_config(v, SHORT)) for v in ("standard", "no-replay") for s in (2, 3)]
    together = train(batch)[batch.index(RunSpec("no-replay", 3, variant_config("no-replay", SHORT)))]
    for name in alone.parameters:
        assert np.array_equal(alone.parameters[name], together.parameters[name])
    assert np.array_equal(alone.loss, together.loss, equal_nan=True)


@pytest.mark.parametrize("variant, double_q", [("standard", False), ("no-replay", False), ("standard", True)])
def test_memoized_targets_are_the_same_bits(variant, double_q):
    """Reusing max_a Q_target(s', a) between target copies changes no bit (4 copies in 400 steps);
    double DQN's targets, which follow the online network, are never reused."""
    from pendulum_dqn.agent.streams import RunStreams
    from pendulum_dqn.training.engines import NativeEngine

    config = dataclasses.replace(variant_config(variant, SHORT), double_q=double_q)
    results = []
    for memoize in (True, False):
        streams = RunStreams(5)
        initial = [initial_parameters(streams.init, hidden_size=64, n_actions=PENDULUM.n_actions)]
        engine = NativeEngine([config.replay_capacity], [config.target_period], initial, config, PENDULUM,
                              memoize_targets=memoize)
        outputs = []
        for _ in range(config.episodes):
            draws = streams.episode(pendulum=PENDULUM, batch_size=config.batch_size)
            outputs.append(engine.episode(draws.initial_state[None], draws.explore_uniforms[None] < 0.5,
                                          draws.random_actions[None], draws.replay_uniforms[None]))
        results.append((outputs, engine.online.copy()))
    (memoized, memoized_weights), (fresh, fresh_weights) = results
    assert np.array_equal(memoized_weights, fresh_weights)
    for (rewards_a, losses_a, _), (rewards_b, losses_b, _) in zip(memoized, fresh):
        assert np.array_equal(rewards_a, rewards_b) and np.array_equal(losses_a, losses_b)


def test_hidden_size_not_a_multiple_of_16_is_refused_clearly():
    with pytest.raises(build.NativeBuildError, match="multiple of 16.*engine='torch'"):
        build.build(60, 31, 128)
    result = train([RunSpec("standard", 0, DQNConfig(hidden_size=12, episodes=2, eval_every_episodes=2,
                                                      n_eval_states=2))], engine="torch")[0]
    assert result.parameters["w2"].shape == (12, 12)


def test_missing_compiler_is_named(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    with pytest.raises(build.NativeBuildError, match="no-such-compiler-here.*not found"):
        build.build(64, 31, 64)


def test_unwritable_cache_is_named(monkeypatch, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(blocker / "native"))
    with pytest.raises(build.NativeBuildError, match="PENDULUM_DQN_NATIVE_CACHE"):
        build.build(64, 31, 16)


def test_failed_build_leaves_nothing_and_a_build_is_reused(monkeypatch, tmp_path):
    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "false")  # runs, prints nothing, fails every compile
    with pytest.raises(build.NativeBuildError, match="building the CPU kernel failed"):
        build.build(64, 31, 32)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.delenv("CC")
    first = build.build(64, 31, 32)
    assert first.parent == tmp_path and first.stat().st_size > 0
    assert build.build(64, 31, 32) == first
    assert [p.name for p in tmp_path.iterdir()] == [first.name]


def test_every_config_field_is_declared_for_the_kernel():
    """A new DQNConfig field must say whether the kernel implements it (native.contract.KERNEL_FIELDS)."""
    fields = {field.name for field in dataclasses.fields(DQNConfig)}
    assert set(contract.KERNEL_FIELDS) == fields, (f"declare {sorted(fields - set(contract.KERNEL_FIELDS))} in "
                                                 "native.contract.KERNEL_FIELDS")


def test_an_undeclared_field_runs_on_the_kernel_only_at_its_default(monkeypatch):
    from pendulum_dqn.training.engines import choose_engine

    monkeypatch.delitem(contract.KERNEL_FIELDS, "epsilon_end")
    assert choose_engine(SHORT) == "native"
    notices = []
    assert choose_engine(dataclasses.replace(SHORT, epsilon_end=0.1), notify=notices.append) == "torch"
    assert notices == ["training on the torch engine: the CPU kernel does not support epsilon_end=0.1 (a field "
                       "the kernel does not declare in KERNEL_FIELDS: it runs only the default, 0.05)"]


@pytest.mark.parametrize("compiler, reason", [("/nonexistent", "'/nonexistent' was not found"),
                                              ("false", "building the CPU kernel failed: no output")])
def test_a_kernel_that_cannot_be_built_falls_back_to_torch_with_one_line(monkeypatch, tmp_path, compiler, reason):
    from pendulum_dqn.training.engines import choose_engine

    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", compiler)
    bindings._kernel.cache_clear()
    try:
        notices = []
        assert choose_engine(SHORT, notify=notices.append) == "torch"
        assert len(notices) == 1 and reason in notices[0] and "\n" not in notices[0]
        with pytest.raises(build.NativeBuildError, match=f"{reason}.*; use engine='auto' or 'torch'"):
            choose_engine(SHORT, "native")
        result = train([RunSpec("standard", 1, SHORT)])[0]  # engine='auto': the torch engine
        assert np.isfinite(result.loss[-1])
    finally:
        bindings._kernel.cache_clear()


def test_a_compile_error_is_its_first_error_line(monkeypatch, tmp_path):
    script = tmp_path / "cc"
    script.write_text("#!/bin/sh\necho 'dqn.c: In function f:' >&2\necho 'dqn.c:61:1: error: something' >&2\n"
                      "for i in $(seq 300); do echo 'note: context' >&2; done\nexit 1\n")
    script.chmod(0o755)
    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(script))
    with pytest.raises(build.NativeBuildError) as raised:
        build.build(64, 31, 48)
    assert str(raised.value) == "building the CPU kernel failed: dqn.c:61:1: error: something"
    assert "note: context" in raised.value.details


OTHER_MACHINE = ("x86-64-v3", "is for x86_64") if build.host_machine() == "aarch64" else ("armv8-a", "is for aarch64")


@pytest.mark.parametrize("target, reason", [("pentium", "is not a target"), OTHER_MACHINE])
def test_a_target_this_machine_cannot_run_is_named(monkeypatch, target, reason):
    monkeypatch.setenv("PENDULUM_DQN_CPU", target)
    with pytest.raises(build.NativeBuildError, match=f"PENDULUM_DQN_CPU.*{reason}"):
        build.build(64, 31, 128)


@pytest.mark.skipif("avx2" not in build.cpu_features().split(), reason="needs an x86-64 CPU with AVX2")
def test_named_targets_build_apart_and_report_their_width(monkeypatch, tmp_path):
    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(tmp_path))
    v3, v2 = bindings.Kernel(64, 31, 128, "x86-64-v3"), bindings.Kernel(64, 31, 128, "x86-64-v2")
    assert (v3.vector_width, v3.hardware_fma, v2.vector_width, v2.hardware_fma) == (8, True, 4, False)
    assert len(list(tmp_path.glob("dqn-x86-64-v*.so"))) == 2


@pytest.mark.skipif("avx2" not in build.cpu_features().split(), reason="needs an x86-64 CPU with AVX2")
def test_a_kernel_without_hardware_fma_says_it_is_slow(monkeypatch, tmp_path):
    from pendulum_dqn.training.engines import choose_engine

    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(tmp_path))
    notices = []
    monkeypatch.setenv("PENDULUM_DQN_CPU", "x86-64-v3")
    assert choose_engine(SHORT, notify=notices.append) == "native" and notices == []
    monkeypatch.setenv("PENDULUM_DQN_CPU", "x86-64-v2")
    assert choose_engine(SHORT, notify=notices.append) == "native"
    assert len(notices) == 1 and "without hardware FMA" in notices[0] and "--engine torch" in notices[0]


def test_the_bindings_structs_are_checked_against_the_c_code(kernel, monkeypatch):
    """A field added to one side only is refused when the library loads, not passed as garbage."""
    bindings.check_struct_offsets(kernel.library)  # as built: the same offsets

    class Shorter(ctypes.Structure):
        _fields_ = bindings.Hyperparameters._fields_[:-1]  # double_q forgotten

    monkeypatch.setattr(bindings, "Hyperparameters", Shorter)
    with pytest.raises(build.NativeBuildError, match="does not match the C struct"):
        bindings.check_struct_offsets(kernel.library)
    monkeypatch.undo()
    monkeypatch.setattr(bindings, "ROW", 7)
    with pytest.raises(build.NativeBuildError, match="replay transition is 6 floats"):
        bindings.check_struct_offsets(kernel.library)
