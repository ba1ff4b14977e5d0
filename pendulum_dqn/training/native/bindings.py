"""The kernel's ctypes bindings: the compiled functions of native/dqn.c and pendulum.c for one network
shape, the C structs mirrored (and checked against the C code's field offsets when the library
loads), and where each weight lies in the C code's parameter row.
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np

from ...agent.config import DQNConfig
from ...agent.network import PARAMETER_NAMES
from ...agent.replay import ROW
from ...env.dynamics import PendulumConfig
from .build import NativeBuildError, build, target_name

TRANSPOSED = ("w3",)
"""Weights the kernel stores as (out, in)."""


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


def struct_offsets(struct: type[ctypes.Structure]) -> list[int]:
    """A ctypes struct's size, then each field's offset in declaration order (as dqn_struct_offsets)."""
    return [ctypes.sizeof(struct), *(getattr(struct, name).offset for name, _ in struct._fields_)]


def check_struct_offsets(library: ctypes.CDLL) -> None:
    """A NativeBuildError unless the C code's structs and replay row are laid out as these bindings
    mirror them: a field added on one side only would otherwise pass garbage without a word."""
    library.dqn_transition_width.restype = ctypes.c_int64
    width = int(library.dqn_transition_width())
    if width != ROW:
        raise NativeBuildError(f"the kernel's replay transition is {width} floats, agent/replay.py's ROW is {ROW}")
    hyperparameters, pendulum = np.zeros(10, dtype=np.int64), np.zeros(10, dtype=np.int64)
    library.dqn_struct_offsets(_pointer(hyperparameters, np.int64), _pointer(pendulum, np.int64))
    for struct, offsets in ((Hyperparameters, hyperparameters), (PendulumConstants, pendulum)):
        if offsets.tolist() != struct_offsets(struct):
            raise NativeBuildError(f"bindings.{struct.__name__} (size, offsets {struct_offsets(struct)}) does not "
                                   f"match the C struct ({offsets.tolist()}): mirror the C declaration field by field")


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
        check_struct_offsets(self.library)
        self.library.dqn_episode.restype = ctypes.c_int64
        self.library.dqn_loss_and_gradient.restype = ctypes.c_float
        self.parameter_count = self.library.dqn_parameter_count()
        offsets = np.zeros(6, dtype=np.int64)
        self.library.dqn_parameter_offsets(_pointer(offsets, np.int64))
        shapes = [(2, hidden_size), (1, hidden_size), (hidden_size, hidden_size), (1, hidden_size),
                  (hidden_size, n_actions), (1, n_actions)]
        self.parameter_blocks = {name: (int(offset), shape)
                                 for name, offset, shape in zip(PARAMETER_NAMES, offsets, shapes)}

    def flatten(self, parameters: list[dict[str, np.ndarray]]) -> np.ndarray:
        """R networks' weights, w (in, out) and b (1, out) each, as rows (R, parameter_count) float32."""
        flat = np.zeros((len(parameters), self.parameter_count), dtype=np.float32)
        for row, network in zip(flat, parameters):
            for name, (offset, shape) in self.parameter_blocks.items():
                value = np.asarray(network[name], dtype=np.float32).reshape(shape)
                # the kernel keeps the output weights as (out, in) rows (native/dqn.c)
                row[offset:offset + value.size] = (value.T if name in TRANSPOSED else value).ravel()
        return flat

    def unflatten(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """Rows (R, parameter_count) back to stacked copies w (R, in, out), b (R, 1, out)."""
        stacked = {}
        for name, (offset, (rows, columns)) in self.parameter_blocks.items():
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
        """The TD loss of one minibatch of replay rows (B, ROW) and the gradient (P,) the optimizer
        steps with (clipped if ``max_grad_norm`` asks); weights (P,) float32."""
        if rows.shape != (self.batch_size, ROW):
            raise ValueError(f"rows must be {(self.batch_size, ROW)}, got {rows.shape}")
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

    def output_argmax(self, online: np.ndarray, hidden: np.ndarray) -> np.ndarray:
        """The actions the output layer picks, as greedy evaluations and double Q's targets do, for one
        network (P,) at (n, H) float32 rows of its last hidden layer; (n,) int64."""
        hidden = np.ascontiguousarray(hidden, dtype=np.float32)
        if hidden.ndim != 2 or hidden.shape[1] != self.hidden_size:
            raise ValueError(f"hidden must be (n, {self.hidden_size}), got {hidden.shape}")
        actions = np.empty(len(hidden), dtype=np.int64)
        self.library.dqn_output_argmax(_pointer(online, np.float32), ctypes.c_int64(len(hidden)),
                                       _pointer(hidden, np.float32), _pointer(actions, np.int64))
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
        online, target, exp_avg, exp_avg_sq (R, P) float32; replay (R, C, ROW) float32 with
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
        if replay.shape[0] != n_runs or replay.shape[1] < capacities.max() or replay.shape[2] != ROW:
            raise ValueError(f"replay must be (R, ≥{capacities.max()}, {ROW}), got {replay.shape}")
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
