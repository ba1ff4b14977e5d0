"""Training speed as a share of the machine's bound: run-steps/s of the trainer, and multiply-adds/s
against the CPU's rate of fused multiply-adds, measured beside each case.

A run-step is one environment step, one action selection and one minibatch update of one
run; its multiply-adds are what the kernel states for an update (``dqn_update_multiply_adds``:
2.42 M standard, 3.22 M with double Q). The bound is the kernel's own FMA loop
(training/native/throughput.py) on one core and on all cores at once, measured just before and
just after each case: a VM's rate wanders (by a fifth within an hour), so a share holds only
against a rate measured beside it, and each share is taken against the higher of the two.
Each case runs in its own process (so its peak RSS is its own) with one intra-op thread.

- Short cases (R runs, one process or one worker process per core, as ``train`` runs them) are
  timed at two episode counts (``--episodes``, 2 and 22): the difference excludes start-up and
  the first 128 steps, which make no update. Their buffers are small, so reused target values
  make them cheaper than the counted multiply-adds: their share overstates the study's.
- Full-length cases train R = 2 runs of one kind in the study (standard, no replay, a double-Q
  cell, a 100k-buffer cell, the confirmed cell) over all 1,000 episodes, with the study's
  evaluations and test rollouts (which the count leaves out), timed as a whole.

Run on an otherwise idle machine:

    nox -s bench -- --record           # and the README's speed table from docs/bench/
    python benchmarks/bench_trainer.py --runs 1 4 40 --worker-runs 40 --no-full
    python benchmarks/bench_trainer.py --device cuda --runs 40 4000 --engine torch --no-full
"""

from __future__ import annotations

import argparse
import json
import os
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


FULL_KINDS = ("standard", "no-replay", "double-q", "buffer-100k", "confirmed")
"""The kinds of run the study trains, one full-length case each."""


def full_config(kind: str):
    """The config of one full-length case: the study's, 1,000 episodes and its evaluations."""
    import dataclasses

    from pendulum_dqn.agent.config import DQNConfig, variant_config
    from pendulum_dqn.agent.factors import cell_config

    standard = DQNConfig()
    return {"standard": standard, "no-replay": variant_config("no-replay", standard),
            "double-q": dataclasses.replace(standard, double_q=True),
            "buffer-100k": dataclasses.replace(standard, replay_capacity=100_000),
            "confirmed": cell_config((1, 1, 1, 1, 1, 1), standard)}[kind]


def measure_full(kind: str, runs: int, workers: int = 1) -> tuple[float, int]:
    """Seconds to train ``runs`` full-length runs of ``kind`` in this process, or with ``workers`` > 1 over that many
    Dask worker processes as ``train`` runs them (their start included), and their multiply-adds."""
    import dataclasses

    from pendulum_dqn.training.executor import run_specs
    from pendulum_dqn.training.native.throughput import run_multiply_adds
    from pendulum_dqn.training.protocol import RunSpec
    from pendulum_dqn.training.trainer import train

    config = full_config(kind)
    train([RunSpec(kind, 0, dataclasses.replace(config, episodes=2))])  # warm-up: the kernel's load, the allocator
    specs = [RunSpec(kind, seed, config) for seed in range(runs)]
    started = time.perf_counter()
    train(specs) if workers == 1 else run_specs(specs, workers=workers)
    return time.perf_counter() - started, run_multiply_adds(specs)


def case(kind: str, runs: int, episodes: tuple[int, int], device: str, engine: str, threads: int) -> dict:
    """Time one case in this process; print JSON."""
    import torch

    torch.set_num_threads(threads)
    usage = {}
    if kind.startswith(("full:", "full-workers:")):
        workers = os.cpu_count() if kind.startswith("full-workers:") else 1
        seconds, multiply_adds = measure_full(kind.split(":", 1)[1], runs, workers)
        result = {"kind": kind, "runs": runs, "workers": workers, "engine": engine,
                  "run_steps_per_s": runs * 1000 * 100 / seconds, "seconds_per_step_ms": 1e3 * seconds / (1000 * 100),
                  "multiply_adds_per_s": multiply_adds / seconds, "seconds": seconds}
    else:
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
        rate = runs * steps / (long_time - short_time)
        from pendulum_dqn.agent.config import DQNConfig
        from pendulum_dqn.training.native.throughput import update_multiply_adds

        result = {"kind": kind, "runs": runs, "workers": workers, "engine": "plain" if kind == "plain" else engine,
                  "run_steps_per_s": rate, "seconds_per_step_ms": 1e3 * (long_time - short_time) / steps,
                  "multiply_adds_per_s": rate * update_multiply_adds(DQNConfig())}
    usage = {"peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
             "peak_rss_children_mib": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}
    result = {**result, "device": device, "threads": torch.get_num_threads(), **usage}
    print(json.dumps(result))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="*", default=[1, 4, 40, 400],
                        help="R for short cases in one process. Default: 1 4 40 400.")
    parser.add_argument("--worker-runs", type=int, nargs="*", default=[40],
                        help="R for short cases split over one worker process per core, as `train` runs them. "
                             "Default: 40.")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--engine", choices=["native", "torch"], default=None,
                        help="trainer engine (engines.py). Default: native on the CPU, torch on CUDA.")
    parser.add_argument("--torch-runs", type=int, nargs="*", default=[40],
                        help="R for extra one-process cases of the torch engine, for comparison. Default: 40.")
    parser.add_argument("--episodes", type=int, nargs=2, default=[2, 22], metavar=("SHORT", "LONG"),
                        help="the two episode counts whose time difference is measured. Default: 2 22.")
    parser.add_argument("--plain-episodes", type=int, nargs=2, default=[2, 12], metavar=("SHORT", "LONG"),
                        help="the same for the plain loop, which is slower. Default: 2 12.")
    parser.add_argument("--full-runs", type=int, default=2, help="R of each full-length case. Default: 2.")
    parser.add_argument("--full", nargs="*", choices=FULL_KINDS, default=list(FULL_KINDS),
                        help=f"the full-length cases. Default: {' '.join(FULL_KINDS)}.")
    parser.add_argument("--full-worker-runs", type=int, default=40,
                        help="R of the full-length standard case over a Dask worker per core (0: none). Default: 40.")
    parser.add_argument("--no-full", action="store_true", help="skip the full-length cases")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads per case. Default: 1.")
    parser.add_argument("--no-plain", action="store_true", help="skip the plain single-run loop")
    parser.add_argument("--record", action="store_true",
                        help="write the cases' figures as docs/bench/<cpu>-<family>-<target>.json and refresh the "
                             "README's speed table from every record there")
    parser.add_argument("--case", nargs=3, metavar=("KIND", "RUNS", "ENGINE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        kind, runs, engine = args.case[0], int(args.case[1]), args.case[2]
        case(kind, runs, args.plain_episodes if kind == "plain" else args.episodes, args.device, engine,
             args.threads)
        return
    engine = args.engine or ("native" if args.device == "cpu" else "torch")

    from pendulum_dqn.training.native.build import cpu_model

    load = os.getloadavg()[0]
    cores = os.cpu_count()
    print(f"machine: {cpu_model()}, {cores} cores, load average {load:.2f}"
          + ("  (not idle: figures will be low)" if load > 0.5 else ""))
    bound = None
    if args.device == "cpu":
        from pendulum_dqn.training.native.throughput import default_kernel, fma_bound

        built = default_kernel()
        print(f"kernel: target {built.target}, {built.vector_width} floats per vector, "
              f"{'the CPU' if built.hardware_fma else 'libm'}'s fused multiply-adds")

        def bound():
            return fma_bound(cores, built)
    cases = ([("batched", r, engine) for r in args.runs] + [("workers", r, engine) for r in args.worker_runs]
             + ([("batched", r, "torch") for r in args.torch_runs] if engine != "torch" else [])
             + ([] if args.no_plain else [("plain", 1, "plain")])
             + ([] if args.no_full or engine != "native" else [(f"full:{kind}", args.full_runs, engine)
                                                               for kind in args.full]
                + ([("full-workers:standard", args.full_worker_runs, engine)] if args.full_worker_runs else [])))
    print("FMA rate: G multiply-adds/s on one core and on all cores together, just before and after each case; "
          "share: the case's multiply-adds/s over the higher of the two (one core; all cores for workers)")
    print(f"{'case':>40} {'run-steps/s':>12} {'ms/step':>8} {'RSS MiB':>8} {'FMA rate one core, all':>26} "
          f"{'G MA/s':>7} {'share':>6}")
    results, recorded = {}, []
    for kind, runs, case_engine in cases:
        before = bound() if bound else None
        completed = subprocess.run([sys.executable, __file__, "--case", kind, str(runs), case_engine,
                                    "--device", args.device, "--episodes", *map(str, args.episodes),
                                    "--plain-episodes", *map(str, args.plain_episodes), "--threads", str(args.threads)],
                                   capture_output=True, text=True,
                                   env=dict(os.environ, OMP_NUM_THREADS=str(args.threads), OPENBLAS_NUM_THREADS="1"))
        after = bound() if bound else None
        if ":" in kind:  # a full-length case
            over = f" over {cores} workers" if kind.startswith("full-workers:") else ""
            name = f"{kind.split(':', 1)[1]}, R={runs}{over}, 1,000 episodes"
        else:
            name = {"batched": f"{case_engine} R={runs}", "workers": f"{case_engine} R={runs}, {cores} workers",
                    "plain": "plain single-run loop"}[kind]
        if completed.returncode != 0:
            print(f"{name}: failed\n{completed.stderr[-2000:]}")
            continue
        result = json.loads(completed.stdout.strip().splitlines()[-1])
        results[name] = result
        # a workers case's memory is that of its largest worker
        rss = max(result["peak_rss_mib"], result["peak_rss_children_mib"])
        rates = share = ""
        if before:
            key = "all_cores" if result["workers"] > 1 else "per_core"  # a case over workers has every core
            fraction = result["multiply_adds_per_s"] / max(before[key], after[key])
            rates = (f"{before['per_core'] / 1e9:.0f}, {before['all_cores'] / 1e9:.0f} → "
                     f"{after['per_core'] / 1e9:.0f}, {after['all_cores'] / 1e9:.0f}")
            share = f"{fraction:.0%}"
            recorded.append({"kind": kind, "name": name, "runs": runs, "engine": case_engine,
                             "run_steps_per_s": result["run_steps_per_s"],
                             "multiply_adds_per_s": result["multiply_adds_per_s"], "bound_before": before[key],
                             "bound_after": after[key], "share": fraction})
        print(f"{name:>40} {result['run_steps_per_s']:>12,.0f} {result['seconds_per_step_ms']:>8.2f} {rss:>8,.0f} "
              f"{rates:>26} {result['multiply_adds_per_s'] / 1e9:>7.1f} {share:>6}")
    if args.record and bound:
        record_bench(recorded, built, cores, load, sys.argv[1:])
    for baseline in ("plain single-run loop", *(f"torch R={r}" for r in args.torch_runs)):
        if baseline in results:
            for name, result in results.items():
                if (name != baseline and result["engine"] != "torch" and result["kind"] in ("batched", "workers")):
                    print(f"{name} / {baseline}: "
                          f"{result['run_steps_per_s'] / results[baseline]['run_steps_per_s']:.1f}x")


def record_bench(cases: list[dict], built, cores: int, load: float, arguments: list[str]) -> None:
    """The bench's record under docs/bench/, and the README's speed table refreshed from every record."""
    from pendulum_dqn.pipeline.bench_records import write_record, write_speed_table
    from pendulum_dqn.pipeline.results_page import cpu_family
    from pendulum_dqn.storage.store import current_commit
    from pendulum_dqn.training.native.build import cpu_features, cpu_model

    machine = {"cpu_model": cpu_model(), "cpu_family": cpu_family(cpu_features().split()),
               "cores": cores, "target": built.target, "vector_width": built.vector_width}
    record = {"machine": machine,
              "commit": current_commit(), "load_average": load,
              "command": " ".join(["python", "benchmarks/bench_trainer.py", *arguments]), "cases": cases}
    print(f"recorded: {write_record(record, ROOT).relative_to(ROOT)}")
    write_speed_table(ROOT)


if __name__ == "__main__":
    main()
