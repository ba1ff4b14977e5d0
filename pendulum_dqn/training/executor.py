"""Runs as Dask tasks: on an embedded ``LocalCluster`` by default, on any Dask scheduler when given one.

Every command that trains (``train``, ``reproduce``, ``sweep``) hands its runs to
:func:`run_specs`. The runs are cut into batches (runs of one batch share every config
field but the variant's two), one Dask task each; a batch is tens of seconds of compute, so
Dask's per-task cost (milliseconds) stays far below 2% of it. A run's numbers do not depend
on which runs share its batch or on which worker trains it (tests/test_trainer.py,
tests/test_native.py), so the files are those of one process on the same machine.

- No address: a ``LocalCluster`` of one single-threaded worker process per core, listening
  on 127.0.0.1 only, its dashboard off, closed when the command ends.
- ``scheduler="tcp://host:8786"`` (or ``PENDULUM_DQN_SCHEDULER``): connect to a running
  scheduler and start nothing. ``tls://`` addresses take Dask's own security settings
  (``distributed.comm.tls.*`` in Dask's configuration). A Dask worker runs whatever a client
  sends it: an unsecured scheduler on a shared network lets anyone who reaches it run code
  as you.

Before any run is sent, every worker imports the package and builds the kernel the runs
need; a worker that cannot is named with its error. A worker lost meanwhile is dropped with a
line, and one that dies mid-study (even by ``kill -9``) loses its task to another worker: Dask
reschedules it. A lost worker is never fatal; the study waits for workers when none is left.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import os
import platform
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence

from ..env.dynamics import PendulumConfig
from .engines import choose_engine
from .protocol import RunResult, RunSpec
from .trainer import VARIANT_FIELDS, train

SCHEDULER_VARIABLE = "PENDULUM_DQN_SCHEDULER"
WORKER_ENVIRONMENT = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""Single-threaded BLAS pools in every local worker: NumPy's and SciPy's OpenBLAS threads would
otherwise spin on the core the other worker needs (perf: 4% of a worker's samples)."""
UNSET_ENVIRONMENT = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}
"""Dask's default for its worker processes that local workers go without. MALLOC_TRIM_THRESHOLD_=65536
fixes glibc's mmap threshold at 128 KiB, so every larger NumPy array is a fresh mmap whose pages
fault in: value iteration took 27.9 s in a worker against 11.6 s alone (13.9 s in a worker without
it), and the notebooks' kernels inherit it."""
QUIET_WORKERS = {"distributed.worker.profile.enabled": False,
                 "distributed.worker.memory.monitor-interval": "1s",
                 "distributed.admin.system-monitor.interval": "5s"}
"""What local workers do without: Dask's sampling profiler (a stack walk under the GIL every 10 ms) and its
memory and system monitors (psutil every 100 and 500 ms) feed a dashboard that is off here, and take the
single core each worker trains on. Eight standard runs of 600 episodes on two workers took 0.66 to 0.95
(median 0.90) of the time with them, in four interleaved pairs (docs/performance.md)."""
TASKS_PER_WORKER = 4
"""Batches per worker: enough to balance the load and to lose little to a killed worker."""
WORKER_WAIT_S = 60.0
CONNECT_TIMEOUT_S = 10
BATCH_TIMING = "batch_timing"
"""The key of a kernel batch's own timing in what its task returns: its seconds, its runs and their multiply-adds,
and its core's FMA rate measured just before and after it (and their mean, ``fma_rate``), handed to ``on_batch``
and kept out of where its runs ran."""
PROGRESS_INTERVAL_S = 2.0
"""How often a training task reports the episodes it has played (a Dask event to the client)."""


class ExecutorError(RuntimeError):
    """The runs could not be trained where they were sent; the message names the worker or the scheduler."""


def scheduler_address(scheduler: str | None = None) -> str | None:
    """The scheduler given, else ``PENDULUM_DQN_SCHEDULER``, else None (an embedded local cluster)."""
    return scheduler or os.environ.get(SCHEDULER_VARIABLE) or None


def batches(specs: Sequence[RunSpec], n_batches: int) -> list[list[RunSpec]]:
    """``specs`` grouped by their shared config, each group cut into contiguous batches whose
    sizes differ by at most one; about ``n_batches`` in all, in the order of ``specs``."""
    groups: dict[str, list[RunSpec]] = {}
    for spec in specs:
        shared = {k: v for k, v in spec.config.to_dict().items() if k not in VARIANT_FIELDS}
        groups.setdefault(repr(sorted(shared.items())), []).append(spec)
    result = []
    for group in groups.values():
        parts = max(1, min(len(group), math.ceil(n_batches * len(group) / len(specs))))
        size, extra = divmod(len(group), parts)
        start = 0
        for index in range(parts):
            stop = start + size + (index < extra)
            result.append(group[start:stop])
            start = stop
    return result


def batch_cost(chunk: Sequence[RunSpec]) -> int:
    """A batch's compute in standard-update units: its runs' episodes, double for double DQN, whose
    targets take a second forward pass (1.5 to 2 times a standard update in profiles here)."""
    return sum(spec.config.episodes * (2 if spec.config.double_q else 1) for spec in chunk)


def where_it_ran(kernel=None) -> dict:
    """The machine a run was trained on, and the build of the kernel that trained it (its target,
    vector width and whether its FMAs are the CPU's), if one did. Every build gives the same
    bits (tests/test_cpu_targets.py); these say where the time was spent."""
    import hashlib

    from .native.build import NativeBuildError, compiler_version, cpu_features, cpu_model

    flags = cpu_features()
    try:
        version = (compiler_version().splitlines() or ["unknown"])[0]
    except NativeBuildError:  # no compiler: a torch-engine run
        version = "none"
    simd = sorted({f for f in flags.split() if f.startswith(("avx", "fma", "sse4", "asimd", "neon"))})
    build = {} if kernel is None else {"kernel": {"target": kernel.target, "vector_width": kernel.vector_width,
                                                  "hardware_fma": kernel.hardware_fma}}
    return {"host": platform.node(), "machine": platform.machine(), "cpu_model": cpu_model(), "cpu_simd": simd,
            "cpu_flags_sha256": hashlib.sha256(flags.encode()).hexdigest()[:16], "compiler": version, **build}


def train_batch(specs: list[RunSpec], pendulum: PendulumConfig, engine: str | None, threads: int,
                topic: str | None = None, batch: int = 0, interval_s: float = PROGRESS_INTERVAL_S
                ) -> tuple[list[RunResult], dict]:
    """One Dask task: train ``specs`` as one batch; the results and where they ran. With ``topic``,
    the episodes played so far go to the client as Dask events ({batch, episode}) every
    ``interval_s``, so that a batch minutes long shows progress before it ends."""
    import torch

    from .native.bindings import kernel
    from .native.throughput import core_rate, run_multiply_adds

    torch.set_num_threads(threads)
    config = specs[0].config
    native = choose_engine(config, engine, pendulum=pendulum) == "native"
    built = kernel(config.hidden_size, pendulum.n_actions, config.batch_size) if native else None
    report = None
    if topic is not None:
        from distributed import get_worker

        worker, last = get_worker(), [time.monotonic()]

        def report(state: dict) -> None:
            if time.monotonic() - last[0] >= interval_s:
                last[0] = time.monotonic()
                worker.log_event(topic, {"batch": batch, "episode": state["episode"]})
    before = core_rate(built) if native else None
    started = time.perf_counter()
    results = train(specs, pendulum=pendulum, engine=engine, progress=report)
    seconds = time.perf_counter() - started
    where = where_it_ran(built)
    if native:  # the core's rate beside the batch, for the pass's bound (native/throughput.beside_bound)
        after = core_rate(built)
        where[BATCH_TIMING] = {"seconds": seconds, "fma_rate": (before + after) / 2, "before": before, "after": after,
                               "runs": len(specs), "multiply_adds": run_multiply_adds(specs, pendulum, built)}
    return results, where


def _preflight(hidden_size: int, n_actions: int, batch_size: int, engine: str) -> str | None:
    """Run on every worker before any task: import the package and build the kernel the runs need.
    Returns None, or why this worker cannot train (its own answer, told apart from a lost worker)."""
    import importlib

    try:
        importlib.import_module("pendulum_dqn.training.trainer")
        if engine == "native":
            importlib.import_module("pendulum_dqn.training.native.bindings").kernel(hidden_size, n_actions, batch_size)
    except Exception as error:
        return f"{type(error).__name__}: {error}"
    return None


LOST = (OSError, TimeoutError, asyncio.CancelledError)
"""What ``client.run`` returns for a worker it lost (Dask's CommClosedError is an OSError), as
against an answer of the worker's: its preflight's, or an error unpickling it (no package)."""


def check_workers(client, hidden_size: int, n_actions: int, batch_size: int, engine: str, log) -> None:
    """Preflight every worker. One that answers it cannot train is an ExecutorError; one lost meanwhile
    (killed, its connection closed) is dropped with one line, and the study goes on with the others,
    or waits for a worker to join when none is left, as a study does that loses its workers later."""
    answers = client.run(_preflight, hidden_size, n_actions, batch_size, engine, on_error="return")
    lost = [worker for worker, answer in answers.items() if isinstance(answer, LOST)]
    for worker, answer in answers.items():
        if worker in lost:
            continue
        if isinstance(answer, BaseException):
            answer = f"{type(answer).__name__}: {answer}"
        if answer is not None:
            raise ExecutorError(f"Dask worker {worker} cannot train: {answer}")
    for worker in lost:
        log(f"Dask worker {worker} left before training ({type(answers[worker]).__name__}); "
            "the study goes on without it")
    if lost and len(lost) == len(answers):
        log("no Dask worker is left: the study waits for one to join")


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator:
    """A client of ``scheduler``, or of a local cluster of ``workers`` single-threaded processes
    on 127.0.0.1 that is closed on the way out."""
    import dask
    from distributed import Client, LocalCluster

    address = scheduler_address(scheduler)
    if address is not None:
        try:
            client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError) as error:
            raise ExecutorError(f"cannot reach the Dask scheduler at {address}: {error}") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                raise ExecutorError(f"no Dask worker joined the scheduler at {address} "
                                    f"within {WORKER_WAIT_S:.0f} s") from None
            yield client
        return
    # dashboard_address=None turns the dashboard off, but the scheduler's HTTP server (its health
    # and metrics routes) still binds port 8787, and warns "Port 8787 is already in use" when
    # another command's cluster holds it: it gets a free loopback port instead, which nothing prints
    with dask.config.set({**UNSET_ENVIRONMENT, **QUIET_WORKERS}), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                         env=WORKER_ENVIRONMENT, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def run_specs(specs: Sequence[RunSpec], *, workers: int = 1, scheduler: str | None = None, threads: int = 1,
              pendulum: PendulumConfig = PendulumConfig(), engine: str | None = None,
              on_result: Callable[[RunResult, dict], None] | None = None,
              progress: Callable[[dict], None] | None = None,
              progress_interval_s: float = PROGRESS_INTERVAL_S, log: Callable[[str], None] = print,
              on_batch: Callable[[dict], None] | None = None) -> list[RunResult]:
    """Train ``specs`` as Dask tasks; return their results in the order of ``specs``.

    ``on_result(result, where)`` is called as each run arrives (so a caller can save it at
    once, and a killed command keeps what finished); ``progress`` after each batch, and every
    few seconds from inside the batches, with the runs done, their total, the run-steps per
    second so far counting the episodes of unfinished batches, and the episode each unfinished
    batch that has reported is at (``done``, ``total``, ``run_steps_per_s``, ``in_flight``). It may be
    called from Dask's event thread, one call at a time. ``log`` gets a line for each worker lost
    before training. ``on_batch`` gets each kernel batch's timing as it finishes: its seconds and the
    FMA rate its core measured just before and after it (``{"seconds", "fma_rate"}``).
    """
    specs = list(specs)
    if not specs:
        return []
    results: dict[int, RunResult] = {}
    try:
        with dask_client(scheduler, workers) as client:
            _run(client, specs, results, pendulum=pendulum, engine=engine, threads=threads, on_result=on_result,
                 progress=progress, interval_s=progress_interval_s, log=log, on_batch=on_batch)
    except ExecutorError:
        raise
    except Exception as error:  # the scheduler or the connection went away mid-study
        raise ExecutorError(f"the Dask cluster failed ({type(error).__name__}: {error}); the runs saved so far "
                            "are kept, and running the command again trains the rest") from error
    return [results[i] for i in range(len(specs))]


def _run(client, specs: list[RunSpec], results: dict[int, RunResult], *, pendulum: PendulumConfig,
         engine: str | None, threads: int, on_result, progress, interval_s: float, log, on_batch=None) -> None:
    """:func:`run_specs` on a connected client: check the workers, submit the batches, collect
    the results into ``results`` (spec index → result) as they arrive."""
    from distributed import as_completed

    started, done, steps = time.perf_counter(), [0], [0]
    in_flight: dict[int, tuple[int, int]] = {}  # an unfinished batch → (its episodes played, its runs)
    lock = threading.Lock()  # the event thread and this one both report

    def report() -> None:
        if progress is None:
            return
        with lock:
            flying = sum(episodes * runs for episodes, runs in in_flight.values())
            elapsed = time.perf_counter() - started
            progress({"done": done[0], "total": len(specs),
                      "in_flight": [in_flight[index][0] for index in sorted(in_flight)],
                      "run_steps_per_s": (steps[0] + flying * pendulum.horizon) / max(elapsed, 1e-9)})
    n_workers = max(1, len(client.scheduler_info()["workers"]))
    config = specs[0].config
    native = any(choose_engine(spec.config, engine, pendulum=pendulum) == "native" for spec in specs)
    check_workers(client, config.hidden_size, pendulum.n_actions, config.batch_size, "native" if native else "torch",
                  log)
    # the costliest batches first (Dask runs higher priorities first), so that the last to
    # finish are short ones and no worker idles long at the end
    chunks = sorted(batches(specs, TASKS_PER_WORKER * n_workers), key=batch_cost, reverse=True)
    # pure=False: a task is never skipped as a duplicate of another; retries=2 on top of
    # Dask's rescheduling of the tasks of a worker that died
    topic = f"pendulum-dqn-progress-{uuid.uuid4().hex}"

    def on_event(event) -> None:
        _, message = event
        with lock:
            in_flight[message["batch"]] = (message["episode"], len(chunks[message["batch"]]))
        report()

    if progress is not None:
        client.subscribe_topic(topic, on_event)
    futures = {client.submit(train_batch, chunk, pendulum, engine, threads, topic if progress else None, index,
                             interval_s, pure=False, retries=2, priority=batch_cost(chunk)): (index, chunk)
               for index, chunk in enumerate(chunks)}
    positions: dict[int, list[int]] = {}  # a spec object listed twice gets its result in both places
    for i, spec in enumerate(specs):
        positions.setdefault(id(spec), []).append(i)
    try:
        for future in as_completed(futures):
            try:
                batch_results, where = future.result()
            except Exception as error:
                raise ExecutorError(f"a training task failed: {type(error).__name__}: {error}") from error
            index, chunk = futures[future]
            timing = where.pop(BATCH_TIMING, None)
            if timing is not None and on_batch is not None:
                on_batch(timing)
            for spec, result in zip(chunk, batch_results):
                for i in positions.pop(id(spec), []):
                    results[i] = result
                if on_result is not None:
                    on_result(result, where)
            with lock:
                in_flight.pop(index, None)
                done[0] += len(batch_results)
                steps[0] += sum(r.spec.config.episodes for r in batch_results) * pendulum.horizon
            report()
    finally:
        if progress is not None:
            client.unsubscribe_topic(topic)
