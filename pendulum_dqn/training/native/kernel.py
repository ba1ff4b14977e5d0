"""The compiled CPU kernel (``native/*.c``): built once per machine and network shape, called with ctypes.

The C sources are compiled on first use with the system's C compiler (``$CC``, else
``cc``) for a *target* (``$PENDULUM_DQN_CPU``, else ``native``: this CPU's own
instructions; :data:`TARGETS` lists the named ones, so that the AVX2 path can be built and
tested on an AVX-512 machine). Every target gives the same bits (dqn.c says how;
tests/test_cpu_targets.py holds it). The library goes to a cache folder
(``$PENDULUM_DQN_NATIVE_CACHE``, else ``~/.cache/pendulum-dqn/native``) under a name that
hashes the sources, the flags, the target, the compiler's version and, for ``native``, the
CPU's features, so a change to any of them builds afresh and a shared home folder never
hands one machine another's instructions. A build is written to a temporary name and
renamed into place: an interrupted one leaves nothing behind.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ...agent.config import DQNConfig
from ...agent.losses import NATIVE_LOSSES
from ...agent.network import PARAMETER_NAMES
from ...env.dynamics import PendulumConfig

SOURCE_DIR = Path(__file__).resolve().parent
SOURCES = ("pendulum.h", "pendulum.c", "simd.h", "dqn.c")
FLAGS = ("-O3", "-ffp-contract=off", "-fno-math-errno", "-fPIC", "-std=gnu11", "-Wall", "-Werror")
"""Every target's flags. ``-ffp-contract=off``: no a·b + c is fused unless the source says so,
so the bits do not depend on what the compiler chooses for a target."""
TARGET_VARIABLE = "PENDULUM_DQN_CPU"


@dataclasses.dataclass(frozen=True)
class Target:
    """What to build the kernel for: the machine it runs on (``platform.machine()``), the
    compiler flags, and the CPU features (``/proc/cpuinfo`` flags) it needs."""

    machine: str
    flags: tuple[str, ...]
    needs: tuple[str, ...] = ()


TARGETS = {
    "x86-64-v4": Target("x86_64", ("-march=x86-64-v4",), ("avx512f", "avx512bw", "avx512dq", "avx512vl", "fma")),
    "x86-64-v3": Target("x86_64", ("-march=x86-64-v3",), ("avx2", "fma", "bmi2")),
    "x86-64-v2": Target("x86_64", ("-march=x86-64-v2",), ("sse4_2", "popcnt")),
    "armv8-a": Target("aarch64", ("-march=armv8-a",)),
}
"""The named targets: 16-float vectors (AVX-512), 8 (AVX2 + FMA), 4 without FMA (its fused
multiply-adds are libm's fmaf: the same bits, many times slower), and 4 on ARM's NEON."""
NATIVE_FLAGS = {"x86_64": ("-march=native",), "aarch64": ("-mcpu=native",)}
"""``native`` on each machine the kernel knows."""
MACHINES = {"x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}


TRANSPOSED = ("w3",)
"""Weights the kernel stores as (out, in)."""


class NativeBuildError(RuntimeError):
    """The kernel could not be compiled or loaded; the message is one line that says why, and
    ``details`` holds the compiler's whole output where there is one."""

    def __init__(self, message: str, details: str = ""):
        super().__init__(message)
        self.details = details


class PendulumConstants(ctypes.Structure):
    """native/pendulum.h's struct, filled from the PendulumConfig terms dynamics.py uses."""

    _fields_ = [(name, ctypes.c_double) for name in ("max_torque", "torque_step", "friction", "gravity_torque",
                                                     "inertia", "substep", "upright_angle", "max_speed")] + [
        ("substeps", ctypes.c_int64)]

    @classmethod
    def of(cls, config: PendulumConfig) -> PendulumConstants:
        return cls(max_torque=config.max_torque, torque_step=config.torque_step, friction=config.friction,
                   gravity_torque=config.gravity_torque, inertia=config.inertia, substep=config.substep,
                   upright_angle=config.upright_angle, max_speed=config.max_speed,
                   substeps=config.integrator_substeps)


class Hyperparameters(ctypes.Structure):
    """native/dqn.c's struct: the optimizer's terms (``weight_decay`` 0 for Adam), the global-norm
    clip (0: none), and whether the loss is Huber's and the targets double DQN's (0 or 1)."""

    _fields_ = [(name, ctypes.c_double) for name in ("gamma", "learning_rate", "weight_decay", "beta1", "beta2",
                                                     "eps", "max_grad_norm")] + [
        (name, ctypes.c_int64) for name in ("huber", "double_q")]

    @classmethod
    def of(cls, config: DQNConfig, betas: tuple[float, float], eps: float) -> Hyperparameters:
        return cls(gamma=config.gamma, learning_rate=config.learning_rate,
                   weight_decay=config.decoupled_weight_decay, beta1=betas[0], beta2=betas[1], eps=eps,
                   max_grad_norm=config.max_grad_norm, huber=int(config.loss == "huber"),
                   double_q=int(config.double_q))


def cache_dir() -> Path:
    if "PENDULUM_DQN_NATIVE_CACHE" in os.environ:
        return Path(os.environ["PENDULUM_DQN_NATIVE_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "pendulum-dqn" / "native"


def _compiler() -> str:
    name = os.environ.get("CC", "cc")
    if shutil.which(name) is None:
        raise NativeBuildError(f"the CPU kernel needs a C compiler and {name!r} was not found: install gcc or set CC "
                               "(or train with engine='torch')")
    return name


def compiler_version() -> str:
    """What the C compiler says of itself (``cc --version``): part of the kernel's cache key,
    and of where a run ran."""
    return subprocess.run([_compiler(), "--version"], capture_output=True, text=True).stdout


def cpu_features() -> str:
    """The CPU flags line (Linux; ``Features`` on ARM), or the processor's name elsewhere."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features")):
                return line
    except OSError:
        pass
    return platform.processor() or platform.machine()


def host_machine() -> str:
    """This machine's architecture as :data:`TARGETS` names it ('x86_64', 'aarch64'), or what
    ``platform.machine()`` says where the kernel has no target for it."""
    return MACHINES.get(platform.machine().lower(), platform.machine())


def target_name() -> str:
    """The target asked for: ``$PENDULUM_DQN_CPU``, else 'native'."""
    return os.environ.get(TARGET_VARIABLE, "").strip() or "native"


def target_flags(name: str) -> tuple[str, ...]:
    """The compiler flags of target ``name`` on this machine; a NativeBuildError for a target
    this machine cannot run (another architecture, a CPU feature it lacks) or does not know."""
    machine = host_machine()
    if name == "native":
        if machine not in NATIVE_FLAGS:
            raise NativeBuildError(f"the CPU kernel has no target for a {machine!r} machine (it knows "
                                   f"{', '.join(NATIVE_FLAGS)}); train with engine='torch'")
        return NATIVE_FLAGS[machine]
    if name not in TARGETS:
        raise NativeBuildError(f"{TARGET_VARIABLE}={name!r} is not a target: choose 'native' or one of "
                               f"{', '.join(TARGETS)}")
    target = TARGETS[name]
    if target.machine != machine:
        raise NativeBuildError(f"{TARGET_VARIABLE}={name} is for {target.machine}, and this machine is {machine}")
    features = set(cpu_features().split())
    missing = [need for need in target.needs if need not in features]
    if missing:
        raise NativeBuildError(f"{TARGET_VARIABLE}={name} needs CPU features this CPU lacks: {', '.join(missing)}")
    return target.flags


def first_error(output: str) -> str:
    """The compiler's first error line (or its first line) of ``output``."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    for line in lines:
        if "error" in line.lower():
            return line
    return lines[0] if lines else "no output"


def _run(command: list[str]) -> None:
    try:
        completed = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise NativeBuildError(f"building the CPU kernel failed: {command[0]}: {error.strerror}") from None
    if completed.returncode != 0:
        output = completed.stderr + completed.stdout
        raise NativeBuildError(f"building the CPU kernel failed: {first_error(output)}",
                               details=f"{' '.join(command)}\n{output}")


def build(hidden_size: int, n_actions: int, batch_size: int, target: str | None = None) -> Path:
    """The shared library for this network shape and minibatch size, built for ``target``
    (default :func:`target_name`), compiled if missing."""
    if hidden_size % HIDDEN_MULTIPLE:
        raise NativeBuildError(f"the CPU kernel needs hidden_size to be a multiple of {HIDDEN_MULTIPLE}, got "
                               f"{hidden_size} (train with engine='torch' for other sizes)")
    target = target or target_name()
    flags = [*FLAGS, *target_flags(target)]
    compiler = _compiler()
    defines = [f"-DHIDDEN={hidden_size}", f"-DN_ACTIONS={n_actions}", f"-DBATCH={batch_size}"]
    digest = hashlib.sha256()
    sources = [(SOURCE_DIR / name).read_text() for name in SOURCES]
    for part in [*sources, *flags, *defines, target, compiler_version(), cpu_features() if target == "native" else ""]:
        digest.update(part.encode() + b"\0")
    library = cache_dir() / f"dqn-{target}-{digest.hexdigest()[:20]}.so"
    if library.exists():
        return library
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise NativeBuildError(f"cannot create the kernel cache {library.parent} ({error.strerror}); "
                               "set PENDULUM_DQN_NATIVE_CACHE to a writable folder") from None
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as scratch:
        objects = []
        for source, extra in (("pendulum.c", []), ("dqn.c", defines)):
            objects.append(str(Path(scratch) / f"{source}.o"))
            _run([compiler, *flags, *extra, "-c", str(SOURCE_DIR / source), "-o", objects[-1]])
        built = Path(scratch) / "dqn.so"
        _run([compiler, "-shared", *objects, "-o", str(built), "-lm"])
        os.replace(built, library)
    return library


def _pointer(array: np.ndarray, dtype) -> ctypes.c_void_p:
    if array.dtype != dtype or not array.flags.c_contiguous:
        raise TypeError(f"the kernel needs a C-contiguous {np.dtype(dtype)} array, got {array.dtype} "
                        f"{'contiguous' if array.flags.c_contiguous else 'strided'}")
    return ctypes.c_void_p(array.ctypes.data)


class Kernel:
    """The compiled functions for one network shape (hidden H, A actions, minibatch B)."""

    def __init__(self, hidden_size: int, n_actions: int, batch_size: int, target: str | None = None):
        self.hidden_size, self.n_actions, self.batch_size = hidden_size, n_actions, batch_size
        self.target = target or target_name()
        path = build(hidden_size, n_actions, batch_size, self.target)
        try:
            self.library = ctypes.CDLL(str(path))
        except OSError as error:
            raise NativeBuildError(f"loading the CPU kernel failed: {error}") from None
        for name in ("dqn_parameter_count", "dqn_vector_width", "dqn_hardware_fma"):
            getattr(self.library, name).restype = ctypes.c_int64
        self.vector_width = int(self.library.dqn_vector_width())
        """Floats per vector: 16 (AVX-512), 8 (AVX2), 4 (NEON, SSE)."""
        self.hardware_fma = bool(self.library.dqn_hardware_fma())
        """Whether the fused multiply-adds are the CPU's, or libm's fmaf (the same bits, slower)."""
        self.library.dqn_episode.restype = ctypes.c_int64
        self.library.dqn_loss_and_gradient.restype = ctypes.c_float
        self.parameter_count = self.library.dqn_parameter_count()
        offsets = np.zeros(6, dtype=np.int64)
        self.library.dqn_parameter_offsets(_pointer(offsets, np.int64))
        shapes = [(2, hidden_size), (1, hidden_size), (hidden_size, hidden_size), (1, hidden_size),
                  (hidden_size, n_actions), (1, n_actions)]
        self.layout = {name: (int(offset), shape) for name, offset, shape in zip(PARAMETER_NAMES, offsets, shapes)}

    def flatten(self, parameters: list[dict[str, np.ndarray]]) -> np.ndarray:
        """R networks' weights, w (in, out) and b (1, out) each, as rows (R, parameter_count) float32."""
        flat = np.zeros((len(parameters), self.parameter_count), dtype=np.float32)
        for row, network in zip(flat, parameters):
            for name, (offset, shape) in self.layout.items():
                value = np.asarray(network[name], dtype=np.float32).reshape(shape)
                # the kernel keeps the output weights as (out, in) rows (native/dqn.c)
                row[offset:offset + value.size] = (value.T if name in TRANSPOSED else value).ravel()
        return flat

    def unflatten(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """Rows (R, parameter_count) back to stacked copies w (R, in, out), b (R, 1, out)."""
        stacked = {}
        for name, (offset, (rows, columns)) in self.layout.items():
            block = flat[:, offset:offset + rows * columns]
            stacked[name] = (block.reshape(len(flat), columns, rows).transpose(0, 2, 1) if name in TRANSPOSED
                             else block.reshape(len(flat), rows, columns)).copy()
        return stacked

    def pendulum_steps(self, states: np.ndarray, actions: np.ndarray, pendulum: PendulumConfig) -> np.ndarray:
        """Step (n, 2) float64 states in place under (n,) int64 actions; returns the (n,) rewards."""
        rewards = np.empty(len(states))
        self.library.pendulum_steps(ctypes.byref(PendulumConstants.of(pendulum)), ctypes.c_int64(len(states)),
                                    _pointer(states, np.float64), _pointer(actions, np.int64),
                                    _pointer(rewards, np.float64))
        return rewards

    def loss_and_gradient(self, online: np.ndarray, target: np.ndarray, rows: np.ndarray,
                          hyperparameters: Hyperparameters) -> tuple[float, np.ndarray]:
        """The TD loss of one minibatch of replay rows (B, 6) and the gradient (P,) the optimizer
        steps with (clipped if ``max_grad_norm`` asks); weights (P,) float32."""
        if rows.shape != (self.batch_size, 6):
            raise ValueError(f"rows must be {(self.batch_size, 6)}, got {rows.shape}")
        gradient = np.zeros(self.parameter_count, dtype=np.float32)
        loss = self.library.dqn_loss_and_gradient(_pointer(online, np.float32), _pointer(target, np.float32),
                                                  _pointer(rows, np.float32), ctypes.byref(hyperparameters),
                                                  _pointer(gradient, np.float32))
        return float(loss), gradient

    def adamw(self, parameters: np.ndarray, exp_avg: np.ndarray, exp_avg_sq: np.ndarray, gradient: np.ndarray,
              hyperparameters: Hyperparameters, step: int) -> None:
        """One AdamW step (1-based ``step``) of flat (P,) float32 arrays, in place."""
        self.library.dqn_adamw(_pointer(parameters, np.float32), _pointer(exp_avg, np.float32),
                               _pointer(exp_avg_sq, np.float32), _pointer(gradient, np.float32),
                               ctypes.byref(hyperparameters), ctypes.c_int64(step))

    def tanh(self, x: np.ndarray) -> np.ndarray:
        """The kernel's tanh of a float32 array whose size is a multiple of 16."""
        if x.size % 16:
            raise ValueError(f"tanh takes a multiple of 16 values, got {x.size}")
        out = np.empty_like(x)
        self.library.dqn_tanh(ctypes.c_int64(x.size), _pointer(x, np.float32), _pointer(out, np.float32))
        return out

    def greedy_actions(self, online: np.ndarray, states: np.ndarray) -> np.ndarray:
        """argmax_a Q(s, a) of one network (P,) at (n, 2) float64 states; (n,) int64."""
        actions = np.empty(len(states), dtype=np.int64)
        self.library.dqn_greedy_actions(_pointer(online, np.float32), ctypes.c_int64(len(states)),
                                        _pointer(states, np.float64), _pointer(actions, np.int64))
        return actions

    def greedy_values(self, online: np.ndarray, states: np.ndarray) -> np.ndarray:
        """max_a Q(s, a) (R, S) float32 of R networks (R, P) at (R, S, 2) float64 states."""
        if online.shape != (len(states), self.parameter_count) or states.shape[2:] != (2,):
            raise ValueError(f"need online (R, {self.parameter_count}) and states (R, S, 2), "
                             f"got {online.shape} and {states.shape}")
        states = np.ascontiguousarray(states, dtype=np.float64)
        values = np.empty(states.shape[:2], dtype=np.float32)
        self.library.dqn_greedy_values(ctypes.c_int64(states.shape[0]), ctypes.c_int64(states.shape[1]),
                                       _pointer(online, np.float32), _pointer(states, np.float64),
                                       _pointer(values, np.float32))
        return values

    def greedy_rewards(self, online: np.ndarray, initial_states: np.ndarray, pendulum: PendulumConfig) -> np.ndarray:
        """Rewards (R, S, horizon) float64 of R networks' (R, P) greedy episodes from (R, S, 2) states."""
        if online.shape != (len(initial_states), self.parameter_count) or initial_states.shape[2:] != (2,):
            raise ValueError(f"need online (R, {self.parameter_count}) and states (R, S, 2), "
                             f"got {online.shape} and {initial_states.shape}")
        states = np.array(initial_states, dtype=np.float64)  # stepped in place
        rewards = np.empty((*states.shape[:2], pendulum.horizon))
        self.library.dqn_greedy_rewards(ctypes.c_int64(states.shape[0]), ctypes.c_int64(states.shape[1]),
                                        ctypes.c_int64(pendulum.horizon), ctypes.byref(PendulumConstants.of(pendulum)),
                                        _pointer(online, np.float32), _pointer(states, np.float64),
                                        _pointer(rewards, np.float64))
        return rewards

    def episode(self, *, pendulum: PendulumConfig, hyperparameters: Hyperparameters, learning_starts: int,
                stored: int, updates: int, states: np.ndarray, online: np.ndarray, target: np.ndarray,
                exp_avg: np.ndarray, exp_avg_sq: np.ndarray, replay: np.ndarray, capacities: np.ndarray,
                target_periods: np.ndarray, explore: np.ndarray, random_actions: np.ndarray,
                replay_uniforms: np.ndarray, target_cache: np.ndarray | None = None,
                target_stamps: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int]:
        """One training episode of every run (native/dqn.c ``dqn_episode``), updating the arrays in place.

        Shapes, R runs, H steps, B = batch_size, P = parameter_count: states (R, 2) float64;
        online, target, exp_avg, exp_avg_sq (R, P) float32; replay (R, C, 6) float32 with
        C ≥ capacities (R,) int64; target_periods (R,) int64; explore (R, H) bool;
        random_actions (R, H) int64; replay_uniforms (R, H, B) float64. ``target_cache``
        (R, C) float32 and ``target_stamps`` (R, C) int64, kept from episode to episode
        (stamps -1 at first), let runs with a target network reuse max_a Q_target(s', a)
        between copies; None computes every target afresh, to the same bits.
        Returns rewards (R, H) float64, each run's summed TD loss (R,) float32 and the
        number of gradient steps each run made.
        """
        n_runs, horizon = explore.shape
        if replay_uniforms.shape != (n_runs, horizon, self.batch_size):
            raise ValueError(f"replay_uniforms must be {(n_runs, horizon, self.batch_size)}, "
                             f"got {replay_uniforms.shape}")
        for name, array in (("online", online), ("target", target), ("exp_avg", exp_avg), ("exp_avg_sq", exp_avg_sq)):
            if array.shape != (n_runs, self.parameter_count):
                raise ValueError(f"{name} must be {(n_runs, self.parameter_count)}, got {array.shape}")
        if replay.shape[0] != n_runs or replay.shape[1] < capacities.max() or replay.shape[2] != 6:
            raise ValueError(f"replay must be (R, ≥{capacities.max()}, 6), got {replay.shape}")
        memoized = target_cache is not None
        if memoized and (target_cache.shape != replay.shape[:2] or target_stamps.shape != replay.shape[:2]):
            raise ValueError(f"target_cache and target_stamps must be {replay.shape[:2]}")
        rewards = np.empty((n_runs, horizon))
        loss_sums = np.zeros(n_runs, dtype=np.float32)
        made = self.library.dqn_episode(
            ctypes.c_int64(n_runs), ctypes.c_int64(horizon), ctypes.byref(PendulumConstants.of(pendulum)),
            ctypes.byref(hyperparameters), ctypes.c_int64(learning_starts), ctypes.c_int64(stored),
            ctypes.c_int64(updates), _pointer(states, np.float64), _pointer(online, np.float32),
            _pointer(target, np.float32), _pointer(exp_avg, np.float32), _pointer(exp_avg_sq, np.float32),
            _pointer(replay, np.float32), _pointer(capacities, np.int64), ctypes.c_int64(replay.shape[1]),
            _pointer(target_periods, np.int64),
            _pointer(target_cache, np.float32) if memoized else None,
            _pointer(target_stamps, np.int64) if memoized else None, _pointer(explore.view(np.uint8), np.uint8),
            _pointer(random_actions, np.int64), _pointer(replay_uniforms, np.float64),
            _pointer(rewards, np.float64), _pointer(loss_sums, np.float32))
        return rewards, loss_sums, int(made)


def pendulum_stepper(pendulum: PendulumConfig, *, native: bool = True):
    """``step(states (..., 2), actions (...)) → (next states, rewards)`` like ``dynamics.step_states``,
    through the kernel's C step: the same bits (tests/test_native.py), without NumPy's ~300
    array operations a call, which dominate on a few dozen states. NumPy's own step if not
    ``native`` or where the kernel cannot be built (no C compiler)."""
    from ...env.dynamics import step_states

    def numpy_step(states: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return step_states(states, actions, pendulum)

    if not native:
        return numpy_step
    try:
        compiled = kernel(DQNConfig.hidden_size, pendulum.n_actions, DQNConfig.batch_size)
    except NativeBuildError:
        return numpy_step

    def step(states: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        stepped = np.array(states, dtype=np.float64).reshape(-1, 2)  # a copy, stepped in place
        rewards = compiled.pendulum_steps(stepped, np.ascontiguousarray(actions, dtype=np.int64).reshape(-1),
                                          pendulum)
        return stepped.reshape(np.shape(states)), rewards.reshape(np.shape(actions))

    return step


EVERY_VALUE = "every value"
KERNEL_FIELDS: dict[str, tuple | str] = {
    "hidden_size": EVERY_VALUE,  # a multiple of HIDDEN_MULTIPLE, checked by unsupported()
    "gamma": EVERY_VALUE, "learning_rate": EVERY_VALUE, "weight_decay": EVERY_VALUE,
    "optimizer": ("adamw", "adam"), "loss": NATIVE_LOSSES, "double_q": (False, True),
    "max_grad_norm": EVERY_VALUE,  # the clip is in C
    "target_period": EVERY_VALUE, "batch_size": EVERY_VALUE, "replay_capacity": EVERY_VALUE,
    # exploration is drawn in Python (agent/streams.py) and handed to the kernel
    "epsilon_start": EVERY_VALUE, "epsilon_end": EVERY_VALUE, "epsilon_schedule": EVERY_VALUE,
    "epsilon_anneal_steps": EVERY_VALUE, "epsilon_decay_steps": EVERY_VALUE,
    # the evaluation protocol is Python's (training/protocol.py); the kernel plays the states it is given
    "episodes": EVERY_VALUE, "eval_every_episodes": EVERY_VALUE, "n_eval_states": EVERY_VALUE,
    "eval_seed": EVERY_VALUE, "n_test_states": EVERY_VALUE, "test_seed": EVERY_VALUE,
    "device": ("cpu",),
}
"""The kernel's contract with :class:`DQNConfig`, field by field: the values native/dqn.c (or the
Python around it) implements, or every value. A field missing here runs on the kernel only at its
default (any other value trains on the torch engine under ``engine='auto'``), and
tests/test_native.py fails until it is declared: a new field is never silently ignored. A new
loss or optimizer is C code before the kernel can run it."""
HIDDEN_MULTIPLE = 16
"""The kernel's layers are whole logical vectors of 16 floats (native/dqn.c's LANES)."""


def unsupported(config: DQNConfig) -> str | None:
    """The first field of ``config`` the kernel cannot run, as "loss='cauchy' (the kernel has
    'mse', 'huber')"; None when it runs the config."""
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        values = KERNEL_FIELDS.get(field.name)
        if values is None:
            if value != field.default:
                return (f"{field.name}={value!r} (a field the kernel does not declare in KERNEL_FIELDS: it runs "
                        f"only the default, {field.default!r})")
        elif values != EVERY_VALUE and value not in values:
            return f"{field.name}={value!r} (the kernel has {', '.join(repr(v) for v in values)})"
    if config.hidden_size % HIDDEN_MULTIPLE:
        return f"hidden_size={config.hidden_size} (the kernel needs a multiple of {HIDDEN_MULTIPLE})"
    return None


@functools.cache
def _kernel(hidden_size: int, n_actions: int, batch_size: int, target: str) -> Kernel:
    return Kernel(hidden_size, n_actions, batch_size, target)


def kernel(hidden_size: int, n_actions: int, batch_size: int, target: str | None = None) -> Kernel:
    """The kernel for this shape and ``target`` (default :func:`target_name`), built and loaded
    once per process."""
    return _kernel(hidden_size, n_actions, batch_size, target or target_name())


def build_failure(config: DQNConfig, pendulum: PendulumConfig) -> str | None:
    """Why the kernel for ``config``'s shape cannot be built or loaded here, in one line; None
    when it can (it is then built, once per process)."""
    try:
        kernel(config.hidden_size, pendulum.n_actions, config.batch_size)
    except NativeBuildError as error:
        return str(error)
    return None
