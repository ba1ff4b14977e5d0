"""The timings behind four design choices, each printed as the fastest of several repeats.

    python benchmarks/bench_components.py

- the torch engine's pendulums step in NumPy on the CPU (``engines.Simulator``): NumPy
  against torch, 40 pendulums, one step;
- Q-learning steps through the kernel's C step (``baselines.q_learning``): 25 seeds for
  ``--q-episodes`` episodes with the C step and with NumPy's;
- value iteration's sweep is one sparse product (``baselines.value_iteration``): one sweep
  of the 201² grid, sparse against gathering ``values[successors]`` and summing;
- the torch engine's optimizer calls the fused AdamW kernel itself
  (``torch_engine.optimizer``): one step at R = 40, against ``torch.optim.AdamW(fused=True)``.

One process, one intra-op thread; run on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import torch


def fastest(function, repeats: int) -> float:
    """The shortest wall time of ``repeats`` calls, in seconds."""
    best = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - started)
    return best


def simulator_step(repeats: int) -> dict[str, float]:
    from pendulum_dqn.env.dynamics import PendulumConfig, step_states

    pendulum, rng = PendulumConfig(), np.random.default_rng(0)
    states, actions = rng.uniform(-3, 3, (40, 2)), rng.integers(0, 31, 40)
    as_tensors = torch.from_numpy(states), torch.from_numpy(actions)

    def many(states, actions):
        return lambda: [step_states(states, actions, pendulum) for _ in range(100)]

    return {"numpy_ms": fastest(many(states, actions), repeats) * 10,  # per step: 100 steps a call, in ms
            "torch_ms": fastest(many(*as_tensors), repeats) * 10}


def q_learning_stepping(episodes: int, repeats: int) -> dict[str, float]:
    from pendulum_dqn.agent.config import DQNConfig
    from pendulum_dqn.baselines.q_learning import q_learning

    config = DQNConfig(episodes=episodes, eval_every_episodes=episodes)
    return {name: fastest(lambda native=native: q_learning(list(range(25)), config=config, native=native), repeats)
            for name, native in (("kernel_s", True), ("numpy_s", False))}


def value_iteration_sweep(repeats: int) -> dict[str, float]:
    from pendulum_dqn.baselines.model import PeriodicGrid, grid_transitions
    from pendulum_dqn.baselines.value_iteration import SPEED_LIMIT, backup, expectation_matrix
    from pendulum_dqn.env.dynamics import PendulumConfig

    grid = PeriodicGrid(201, 201, SPEED_LIMIT)
    successors, weights, rewards = grid_transitions(grid, PendulumConfig())  # (A, N, 4), (A, N, 4), (A, N)
    expectation = expectation_matrix(successors, weights)  # what value iteration sweeps with
    values = np.random.default_rng(0).normal(size=rewards.shape[1])
    return {"sparse_ms": fastest(lambda: backup(expectation, rewards, values, 0.95), repeats) * 1e3,
            "gather_ms": fastest(lambda: (rewards + 0.95 * (values[successors] * weights).sum(-1)).max(0),
                                 repeats) * 1e3}


def optimizer_step(repeats: int) -> dict[str, float]:
    from pendulum_dqn.agent.network import initial_parameters, stack_parameters
    from pendulum_dqn.training.torch_engine.optimizer import StackedAdamW

    rng = np.random.default_rng(0)
    stacked = stack_parameters([initial_parameters(rng, hidden_size=64, n_actions=31) for _ in range(40)],
                               torch.device("cpu"))
    ours = [p.clone() for p in stacked.values()]
    theirs = [p.clone().requires_grad_() for p in stacked.values()]
    gradients = [torch.randn_like(p) for p in ours]
    stacked_adamw = StackedAdamW(ours, lr=1e-4, weight_decay=0.01)
    reference = torch.optim.AdamW(theirs, lr=1e-4, weight_decay=0.01, fused=True)
    for p, g in zip(theirs, gradients):
        p.grad = g

    def many(step):
        return lambda: [step() for _ in range(100)]

    return {"stacked_ms": fastest(many(lambda: stacked_adamw.step(gradients)), repeats) * 10,
            "torch_optim_ms": fastest(many(reference.step), repeats) * 10}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--q-episodes", type=int, default=100, help="Q-learning's episodes (the study's: 1000)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"{platform.processor() or platform.machine()}, torch {torch.__version__}, one intra-op thread, "
          f"fastest of {args.repeats}")
    step = simulator_step(args.repeats)
    print(f"pendulum step, 40 states:        NumPy {step['numpy_ms']:.3f} ms, torch {step['torch_ms']:.3f} ms")
    sweep = value_iteration_sweep(args.repeats)
    print(f"value-iteration sweep, 201²:     sparse {sweep['sparse_ms']:.1f} ms, gather {sweep['gather_ms']:.1f} ms")
    adamw = optimizer_step(args.repeats)
    print(f"AdamW step, R = 40:              stacked fused {adamw['stacked_ms']:.3f} ms, "
          f"torch.optim fused {adamw['torch_optim_ms']:.3f} ms")
    tabular = q_learning_stepping(args.q_episodes, min(args.repeats, 2))
    print(f"Q-learning, 25 seeds × {args.q_episodes} episodes (fastest of {min(args.repeats, 2)}): "
          f"kernel step {tabular['kernel_s']:.2f} s, NumPy step {tabular['numpy_s']:.2f} s")


if __name__ == "__main__":
    main()
