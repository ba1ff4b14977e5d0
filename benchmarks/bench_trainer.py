"""Training speed: run-steps/s of the trainer at several R, and of the plain single-run loop (agent.reference).

A run-step is one environment step, one action selection and one minibatch update of one
run. Each case runs in its own process (so its peak RSS is its own) with one intra-op
thread, and is timed at two episode counts (``--episodes``, 2 and 22): the difference
excludes start-up (imports, the kernel's load, worker spawning) and the first 128 steps,
which make no update, and every case covers the same stretch of training. Each count is
timed twice (the plain loop three times) and the fastest kept, since this VM's timings wander. "workers" cases split
the runs over one process per core, as ``train`` and ``reproduce`` do. The "steps" case
trains R = 4 standard runs for the full 1,000 episodes and reports the rate per 100
episodes: how the cost of a step changes as the buffer fills and ε anneals.
Run on an otherwise idle machine:

    nox -s bench                       # the README's table
    python benchmarks/bench_trainer.py --runs 1 4 40 400 4000 --worker-runs 40 400 --no-steps
    python benchmarks/bench_trainer.py --device cuda --runs 40 4000 --engine torch --no-steps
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


def measure_trainer(runs: int, episodes: int, device: str, engine: str, workers: int) -> float:
    import torch

    from pendulum_dqn.agent.config import DQNConfig
    from pendulum_dqn.training.executor import run_specs
    from pendulum_dqn.training.protocol import RunSpec
    from pendulum_dqn.training.trainer import train

    config = DQNConfig(episodes=episodes, eval_every_episodes=10**6, device=device)
    specs = [RunSpec("standard", seed, config) for seed in range(runs)]
    started = time.perf_counter()
    if workers == 1:  # one process: this one
        train(specs, engine=engine)
    else:  # as `train` runs it: Dask tasks on an embedded cluster of `workers` processes
        run_specs(specs, workers=workers, engine=engine)
    if device == "cuda":
        torch.cuda.synchronize()
    return time.perf_counter() - started


def measure_plain(episodes: int) -> float:
    sys.path.insert(0, str(ROOT))
    from pendulum_dqn.agent.config import DQNConfig
    from pendulum_dqn.agent.reference import reference_dqn

    started = time.perf_counter()
    reference_dqn(0, DQNConfig(episodes=episodes, eval_every_episodes=10**6))
    return time.perf_counter() - started


def steps_profile(runs: int, device: str, engine: str) -> list[float]:
    """Run-steps/s of each block of 100 episodes over a full-length training of ``runs`` runs."""
    from pendulum_dqn.agent.config import DQNConfig
    from pendulum_dqn.training.protocol import RunSpec
    from pendulum_dqn.training.trainer import train

    config = DQNConfig(eval_every_episodes=10**6, device=device)
    stamps = []
    train([RunSpec("standard", seed, config) for seed in range(runs)], engine=engine,
          progress=lambda report: stamps.append(time.perf_counter()) if report["episode"] % 100 == 0 else None)
    return [runs * 100 * 100 / (b - a) for a, b in zip(stamps, stamps[1:])]


def case(kind: str, runs: int, episodes: tuple[int, int], device: str, engine: str, threads: int) -> dict:
    """Time one case at two lengths in this process; print JSON."""
    import torch

    torch.set_num_threads(threads)
    if kind == "steps":
        result = {"kind": kind, "runs": runs, "engine": engine, "block_run_steps_per_s": steps_profile(runs, device,
                                                                                                      engine)}
        print(json.dumps(result))
        return result
    workers = os.cpu_count() if kind == "workers" else 1
    if kind == "plain":
        def measure(episodes):
            return measure_plain(episodes)
    else:
        def measure(episodes):
            return measure_trainer(runs, episodes, device, engine, workers)
    short, long = episodes
    measure(1)  # warm-up: imports, the kernel's build or load, the allocator
    repeats = 3 if kind == "plain" else 2  # the plain loop is the ratios' denominator, and quick
    short_time = min(measure(short) for _ in range(repeats))
    long_time = min(measure(long) for _ in range(repeats))
    steps = (long - short) * 100
    result = {"kind": kind, "runs": runs, "workers": workers, "device": device,
              "engine": "plain" if kind == "plain" else engine, "threads": torch.get_num_threads(),
              "run_steps_per_s": runs * steps / (long_time - short_time),
              "seconds_per_step_ms": 1e3 * (long_time - short_time) / steps,
              "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
              "peak_rss_children_mib": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}
    print(json.dumps(result))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[1, 4, 40, 400],
                        help="R for cases in one process. Default: 1 4 40 400.")
    parser.add_argument("--worker-runs", type=int, nargs="*", default=[40],
                        help="R for cases split over one worker process per core, as `train` runs them. Default: 40.")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--engine", choices=["native", "torch"], default=None,
                        help="trainer engine (engines.py). Default: native on the CPU, torch on CUDA.")
    parser.add_argument("--torch-runs", type=int, nargs="*", default=[40],
                        help="R for extra one-process cases of the torch engine, for comparison. Default: 40.")
    parser.add_argument("--episodes", type=int, nargs=2, default=[2, 22], metavar=("SHORT", "LONG"),
                        help="the two episode counts whose time difference is measured. Default: 2 22.")
    parser.add_argument("--plain-episodes", type=int, nargs=2, default=[2, 12], metavar=("SHORT", "LONG"),
                        help="the same for the plain loop, which is slower. Default: 2 12.")
    parser.add_argument("--steps-runs", type=int, default=4, help="R of the 'steps' case. Default: 4.")
    parser.add_argument("--no-steps", action="store_true", help="skip the full-length 'steps' case")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads per case. Default: 1.")
    parser.add_argument("--no-plain", action="store_true", help="skip the plain single-run loop")
    parser.add_argument("--case", nargs=3, metavar=("KIND", "RUNS", "ENGINE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        kind, runs, engine = args.case[0], int(args.case[1]), args.case[2]
        case(kind, runs, args.plain_episodes if kind == "plain" else args.episodes, args.device, engine,
             args.threads)
        return
    engine = args.engine or ("native" if args.device == "cpu" else "torch")

    load = os.getloadavg()[0]
    print(f"machine: {cpu_name()}, {os.cpu_count()} cores, load average {load:.2f}"
          + ("  (not idle: figures will be low)" if load > 0.5 else ""))
    if engine == "native":
        from pendulum_dqn.agent.config import DQNConfig
        from pendulum_dqn.env.dynamics import PendulumConfig
        from pendulum_dqn.training.native.kernel import kernel

        built = kernel(DQNConfig.hidden_size, PendulumConfig().n_actions, DQNConfig.batch_size)
        print(f"kernel: target {built.target}, {built.vector_width} floats per vector, "
              f"{'the CPU' if built.hardware_fma else 'libm'}'s fused multiply-adds")
    print(f"{'case':>30} {'run-steps/s':>12} {'ms/step':>9} {'peak RSS MiB':>13}")
    cases = ([("batched", r, engine) for r in args.runs] + [("workers", r, engine) for r in args.worker_runs]
             + ([("batched", r, "torch") for r in args.torch_runs] if engine != "torch" else [])
             + ([] if args.no_plain else [("plain", 1, "plain")])
             + ([] if args.no_steps else [("steps", args.steps_runs, engine)]))
    results = {}
    for kind, runs, case_engine in cases:
        completed = subprocess.run([sys.executable, __file__, "--case", kind, str(runs), case_engine,
                                    "--device", args.device, "--episodes", *map(str, args.episodes),
                                    "--plain-episodes", *map(str, args.plain_episodes), "--threads", str(args.threads)],
                                   capture_output=True, text=True,
                                   env=dict(os.environ, OMP_NUM_THREADS=str(args.threads), OPENBLAS_NUM_THREADS="1"))
        name = {"batched": f"{case_engine} R={runs}", "workers": f"{case_engine} R={runs}, {os.cpu_count()} workers",
                "plain": "plain single-run loop", "steps": f"{case_engine} R={runs}, 1,000 episodes"}[kind]
        if completed.returncode != 0:
            print(f"{name}: failed\n{completed.stderr[-2000:]}")
            continue
        result = json.loads(completed.stdout.strip().splitlines()[-1])
        if kind == "steps":
            blocks = result["block_run_steps_per_s"]
            print(f"{name}: run-steps/s in episodes 101-200, ..., 901-1000: "
                  + ", ".join(f"{rate:,.0f}" for rate in blocks))
            continue
        results[name] = result
        # a workers case's memory is that of its largest worker
        rss = max(result["peak_rss_mib"], result["peak_rss_children_mib"])
        print(f"{name:>30} {result['run_steps_per_s']:>12,.0f} {result['seconds_per_step_ms']:>9.2f} {rss:>13,.0f}"
              + (" (per worker)" if kind == "workers" else ""))
    for baseline in ("plain single-run loop", *(f"torch R={r}" for r in args.torch_runs)):
        if baseline in results:
            for name, result in results.items():
                if name != baseline and result["engine"] != "torch" and result["kind"] != "plain":
                    print(f"{name} / {baseline}: "
                          f"{result['run_steps_per_s'] / results[baseline]['run_steps_per_s']:.1f}x")


def cpu_name() -> str:
    """The CPU's model name (Linux), else what platform says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


if __name__ == "__main__":
    main()
