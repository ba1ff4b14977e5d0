"""The machine's bound on training, and a measured time's share of it.

The bound is the CPU's rate of fused multiply-adds, measured by the kernel's own loop
(``dqn_fma_rate`` in native/dqn.c: independent chains in the kernel's vectors, so that
neither their latency nor loads limit it), over one core and over every core at once. A
run's work is the multiply-adds the kernel states for an update (``dqn_update_multiply_adds``)
times its updates. A VM's rate wanders (here by a fifth within an hour), so a share means
something only against a rate measured beside it.
"""

from __future__ import annotations

import ctypes
import threading
import time
from collections.abc import Iterable

from ...agent.config import DQNConfig
from ...agent.schedules import learning_starts
from ...env.dynamics import PendulumConfig
from ..protocol import RunSpec
from .bindings import Kernel, kernel

MEASURE_S = 0.2
"""Seconds of each measurement of the rate."""
REPEATS = 3
"""Measurements of which the fastest is kept: a core's rate, not a neighbour's interruption."""


def _bind(built: Kernel) -> Kernel:
    built.library.dqn_fma_rate.restype = ctypes.c_double
    built.library.dqn_fma_rate.argtypes = [ctypes.c_int64]
    built.library.dqn_update_multiply_adds.restype = ctypes.c_int64
    built.library.dqn_update_multiply_adds.argtypes = [ctypes.c_int64]
    return built


def default_kernel(config: DQNConfig = DQNConfig(), pendulum: PendulumConfig = PendulumConfig()) -> Kernel:
    """The kernel the study's runs train with, its measuring functions bound."""
    return _bind(kernel(config.hidden_size, pendulum.n_actions, config.batch_size))


def update_multiply_adds(config: DQNConfig, built: Kernel | None = None) -> int:
    """Multiply-adds of one gradient step of ``config``, as the kernel states them."""
    built = _bind(built) if built is not None else default_kernel(config)
    return int(built.library.dqn_update_multiply_adds(int(config.double_q)))


def run_updates(spec: RunSpec, pendulum: PendulumConfig = PendulumConfig()) -> int:
    """A run's gradient steps: one a step once a minibatch is stored."""
    return spec.config.episodes * pendulum.horizon - learning_starts(spec.config) + 1


def run_multiply_adds(specs: Iterable[RunSpec], pendulum: PendulumConfig = PendulumConfig(),
                      built: Kernel | None = None) -> int:
    """Multiply-adds of the runs' gradient steps, as the kernel states an update's."""
    return sum(run_updates(spec, pendulum) * update_multiply_adds(spec.config, built) for spec in specs)


def _rate(built: Kernel, seconds: float) -> float:
    """One core's multiply-adds per second, over about ``seconds``."""
    iterations = 10_000
    while True:  # a first guess, then enough rounds for the time asked
        started = time.perf_counter()
        rate = built.library.dqn_fma_rate(iterations)
        if time.perf_counter() - started >= seconds / 4:
            break
        iterations *= 4
    return max(rate, built.library.dqn_fma_rate(int(rate * seconds / (12 * built.vector_width))))


def _together(built: Kernel, cores: int, seconds: float) -> float:
    """The summed rate of ``cores`` threads measuring at once."""
    rates = [0.0] * cores

    def measure(index: int) -> None:
        rates[index] = _rate(built, seconds)

    threads = [threading.Thread(target=measure, args=(i,)) for i in range(cores)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return sum(rates)


def fma_bound(cores: int, built: Kernel | None = None, seconds: float = MEASURE_S) -> dict:
    """The rate of fused multiply-adds of one core alone and of ``cores`` cores at once (a thread
    each: ctypes releases the GIL), the fastest of :data:`REPEATS` measurements each:
    ``{"per_core": …, "all_cores": …, "cores": …, "vector_width": …}``, rates in multiply-adds/s."""
    built = _bind(built) if built is not None else default_kernel()
    per_core = core_rate(built, seconds)
    all_cores = max(_together(built, cores, seconds) for _ in range(REPEATS))
    return {"per_core": per_core, "all_cores": all_cores, "cores": cores, "vector_width": built.vector_width}


BESIDE_S = 0.05
"""Seconds of each measurement beside a training batch: REPEATS of them before and after a batch of a
minute take half a percent of it."""


def core_rate(built: Kernel, seconds: float = BESIDE_S) -> float:
    """This core's rate now, the fastest of :data:`REPEATS` short measurements (an interruption only lowers
    one): taken beside a training batch, on a core whose neighbours are training too, so that it is the
    rate that batch could have had."""
    built = _bind(built)
    return max(_rate(built, seconds) for _ in range(REPEATS))


def beside_bound(batches: Iterable[dict], cores: int) -> float:
    """The bound of ``cores`` cores over a training pass from its batches' own measurements
    (``{"seconds": …, "fma_rate": …}`` each, the rate the core measured just before and after it):
    ``cores`` times the per-core rate averaged over the batches' time."""
    batches = list(batches)
    seconds = sum(batch["seconds"] for batch in batches)
    return cores * sum(batch["seconds"] * batch["fma_rate"] for batch in batches) / seconds


def efficiency_line(multiply_adds: float, seconds: float, bound: float, cores: int) -> str:
    """One line: the work, the bound on these cores, the time, and its share of the bound."""
    floor = multiply_adds / bound
    return (f"{multiply_adds / 1e12:.2f} T multiply-adds in {seconds:.0f} s; the bound is {bound / 1e9:.1f} G/s "
            f"over {cores} core{'s' if cores > 1 else ''} ({floor:.0f} s): {floor / seconds:.0%} of it")
