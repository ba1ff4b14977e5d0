"""Environment steps per second of the Gymnasium vector env against SyncVectorEnv of the single env.

    python benchmarks/bench_vector_env.py [--envs 4096] [--steps 200]

Both step ``--envs`` pendulums with random actions, autoresets included, for ``--steps``
calls after a reset; each is timed three times and the best is printed. One process, one
thread (NumPy's BLAS pools play no part: the step is elementwise).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import pendulum_dqn


def steps_per_second(mode: str, n_envs: int, steps: int, repeats: int = 3) -> float:
    env = gym.make_vec(pendulum_dqn.ENV_ID, num_envs=n_envs, vectorization_mode=mode)
    actions = np.random.default_rng(0).integers(0, 31, (steps, n_envs))
    best = float("inf")
    for _ in range(repeats):
        env.reset(seed=0)
        started = time.perf_counter()
        for t in range(steps):
            env.step(actions[t])
        best = min(best, time.perf_counter() - started)
    env.close()
    return n_envs * steps / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    vector = steps_per_second("vector_entry_point", args.envs, args.steps)
    sync = steps_per_second("sync", args.envs, max(args.steps // 20, 5))
    print(f"{args.envs} pendulums: vector_entry_point {vector:,.0f} env-steps/s, SyncVectorEnv {sync:,.0f} "
          f"env-steps/s, {vector / sync:.0f}x")


if __name__ == "__main__":
    main()
