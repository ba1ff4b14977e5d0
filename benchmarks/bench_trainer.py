"""Training speed: run-steps/s of the batched trainer at several R, and of the plain loop.

A run-step is one environment step, one action selection and one minibatch update of one
run. "workers" cases split the runs over one process per core, as ``train`` does. Each
case runs in its own process (so its peak RSS is its own) with one intra-op
thread, and is timed twice, at two episode counts; the difference excludes start-up and
the first 128 steps, which make no update; each is the best of two. Run on an otherwise idle
machine:

    nox -s bench                       # R = 1, 4, 40, 400 and the plain loop
    python benchmarks/bench_trainer.py --runs 1 4 40 400 4000 --device cpu
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def measure_batched(runs: int, episodes: int, device: str, workers: int = 1) -> float:
    import torch

    from pendulum_dqn.config import DQNConfig
    from pendulum_dqn.parallel import train_in_workers
    from pendulum_dqn.trainer import RunSpec

    config = DQNConfig(episodes=episodes, eval_every_episodes=10**6, device=device)
    specs = [RunSpec("standard", seed, config) for seed in range(runs)]
    started = time.perf_counter()
    train_in_workers(specs, workers=workers)
    if device == "cuda":
        torch.cuda.synchronize()
    return time.perf_counter() - started


def measure_plain(episodes: int) -> float:
    sys.path.insert(0, str(ROOT))
    from pendulum_dqn.config import DQNConfig
    from tests.plain_dqn import plain_dqn

    started = time.perf_counter()
    plain_dqn(0, DQNConfig(episodes=episodes, eval_every_episodes=10**6))
    return time.perf_counter() - started


def case(kind: str, runs: int, short: int, long: int, device: str, threads: int) -> dict:
    """Time one case at two lengths in this process; print JSON."""
    import torch

    torch.set_num_threads(threads)
    workers = os.cpu_count() if kind == "workers" else 1
    measure = (lambda e: measure_plain(e)) if kind == "plain" else (lambda e: measure_batched(runs, e, device, workers))
    measure(1)  # warm-up: imports, allocator, kernels
    # the best of two of each: this VM's timings wander by ±20% between runs
    short_time, long_time = min(measure(short) for _ in range(2)), min(measure(long) for _ in range(2))
    steps = (long - short) * 100
    result = {"kind": kind, "runs": runs, "workers": workers, "device": device, "threads": torch.get_num_threads(),
              "run_steps_per_s": runs * steps / (long_time - short_time),
              "seconds_per_step_ms": 1e3 * (long_time - short_time) / steps,
              "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    print(json.dumps(result))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[1, 4, 40, 400])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--episodes", type=int, nargs=2, default=[2, 6], metavar=("SHORT", "LONG"),
                        help="the two episode counts whose time difference is measured. Default: 2 6.")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads per case. Default: 1.")
    parser.add_argument("--worker-runs", type=int, nargs="*", default=[40],
                        help="R for cases split over one worker process per core, as `train` runs them. Default: 40.")
    parser.add_argument("--no-plain", action="store_true", help="skip the plain single-run loop")
    parser.add_argument("--case", nargs=2, metavar=("KIND", "RUNS"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    short, long = args.episodes
    if args.case:
        case(args.case[0], int(args.case[1]), short, long, args.device, args.threads)
        return

    load = os.getloadavg()[0]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average {load:.2f}"
          + ("  (not idle: figures will be low)" if load > 0.5 else ""))
    print(f"{'case':>22} {'run-steps/s':>12} {'ms/step':>9} {'peak RSS MiB':>13}")
    cases = ([("batched", r) for r in args.runs] + [("workers", r) for r in args.worker_runs]
             + ([] if args.no_plain else [("plain", 1)]))
    results = {}
    for kind, runs in cases:
        completed = subprocess.run([sys.executable, __file__, "--case", kind, str(runs), "--device", args.device,
                                    "--episodes", str(short), str(long), "--threads", str(args.threads)],
                                   capture_output=True, text=True,
                                   env=dict(os.environ, OMP_NUM_THREADS=str(args.threads)))
        if completed.returncode != 0:
            print(f"{kind} R={runs}: failed\n{completed.stderr[-2000:]}")
            continue
        result = json.loads(completed.stdout.strip().splitlines()[-1])
        results[(kind, runs)] = result
        name = {"batched": f"batched R={runs}", "workers": f"R={runs}, {os.cpu_count()} workers",
                "plain": "plain single-run loop"}[kind]
        print(f"{name:>22} {result['run_steps_per_s']:>12,.0f} {result['seconds_per_step_ms']:>9.2f} "
              f"{result['peak_rss_mib']:>13,.0f}")
    plain = results.get(("plain", 1))
    if plain:
        for (kind, runs), result in results.items():
            if kind != "plain":
                print(f"{kind} R={runs} / plain loop: {result['run_steps_per_s'] / plain['run_steps_per_s']:.1f}x")


if __name__ == "__main__":
    main()
