"""Train a batch of runs split across worker processes, one per core.

The native engine is single-threaded, so a second core only helps as a second process:
at R = 40 two workers of 20 runs each measured 1.5-1.8x one process of 40 here (README,
Speed). Results are those of one batch: a run's numbers do not depend on which other
runs share its batch (tests/test_trainer.py, tests/test_native.py).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import queue as queue_module
from collections.abc import Callable, Sequence

from ..env.dynamics import PendulumConfig
from .trainer import RunResult, RunSpec, train


def split_evenly(items: Sequence, parts: int) -> list[list]:
    """``items`` in ``parts`` contiguous chunks whose sizes differ by at most one."""
    size, extra = divmod(len(items), parts)
    chunks, start = [], 0
    for index in range(parts):
        stop = start + size + (index < extra)
        chunks.append(list(items[start:stop]))
        start = stop
    return [chunk for chunk in chunks if chunk]


def _worker(index: int, specs: list[RunSpec], pendulum: PendulumConfig, engine: str | None, threads: int, events,
            parent: int) -> None:
    import torch

    torch.set_num_threads(threads)

    def progress(report):
        if os.getppid() != parent:  # the parent was killed (kill -9 skips its clean-up): stop too
            os._exit(1)
        events.put(("progress", index, report))

    try:
        results = train(specs, pendulum=pendulum, engine=engine, progress=progress)
        events.put(("done", index, results))
    except BaseException as error:  # report, so the parent never waits forever
        events.put(("error", index, f"{type(error).__name__}: {error}"))


@contextlib.contextmanager
def _environment(**variables: str):
    """Set environment variables for the duration (the children started inside inherit them)."""
    saved = {name: os.environ.get(name) for name in variables}
    os.environ.update(variables)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def train_in_workers(specs: Sequence[RunSpec], *, workers: int, threads: int = 1,
                     pendulum: PendulumConfig = PendulumConfig(), engine: str | None = None,
                     progress: Callable[[dict], None] | None = None) -> list[RunResult]:
    """Like :func:`train`, with the runs shared out over ``workers`` processes.

    ``progress`` is called once per episode that every worker has finished, with that
    episode, the steps per run, and the mean return over the workers' latest reports.
    """
    chunks = split_evenly(list(specs), workers)
    if len(chunks) == 1:
        import torch

        torch.set_num_threads(threads)
        return train(chunks[0], pendulum=pendulum, engine=engine, progress=progress)
    context = multiprocessing.get_context("spawn")  # no forked torch thread pools
    events = context.Queue()
    processes = [context.Process(target=_worker, args=(i, chunk, pendulum, engine, threads, events, os.getpid()),
                                 daemon=True) for i, chunk in enumerate(chunks)]
    # NumPy's and SciPy's OpenBLAS would each start a thread per core in every worker, which
    # spin after a BLAS call (perf showed them at 4% of a worker's samples) on the core the
    # other worker needs; a spawned child reads its environment before importing them
    with _environment(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS=str(threads), MKL_NUM_THREADS="1"):
        for process in processes:
            process.start()
    latest: dict[int, dict] = {}
    results: dict[int, list[RunResult]] = {}
    reported = 0
    try:
        while len(results) < len(chunks):
            try:
                kind, index, payload = events.get(timeout=5.0)
            except queue_module.Empty:
                dead = [i for i, p in enumerate(processes) if not p.is_alive() and i not in results]
                if dead:
                    raise RuntimeError(f"training worker {dead[0]} died without reporting") from None
                continue
            if kind == "error":
                raise RuntimeError(f"training worker {index} failed: {payload}")
            if kind == "done":
                results[index] = payload
            elif progress is not None:
                latest[index] = payload
                slowest = min(r["episode"] for r in latest.values()) if len(latest) == len(chunks) else 0
                if slowest > reported:  # once per episode that every worker has finished
                    reported = slowest
                    weights = [len(chunks[i]) for i in latest]
                    progress({"episode": slowest, "steps": min(r["steps"] for r in latest.values()),
                              "mean_return": sum(w * r["mean_return"] for w, r in zip(weights, latest.values()))
                              / sum(weights)})
    finally:
        for process in processes:
            if process.is_alive():
                process.terminate()
            process.join()
    return [result for index in range(len(chunks)) for result in results[index]]
