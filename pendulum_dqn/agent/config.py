"""The agent's and the study's hyperparameters, and the four ablation variants.

Defaults are Table I of the course report this study reproduces ("AE 598 Reinforcement
Learning: DQN Homework", "the course report" below); where its prose contradicts its table
(learning rate 1e-3, batch 32) the table wins. Every field says where its value comes
from, and the report's Table "Hyperparameters" is generated from these docstrings.
Variants are explicit settings of ``replay_capacity`` and ``target_period`` derived from
the standard config, as the course defines its four ablations (:data:`VARIANTS`).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
from typing import Any

from .losses import LOSSES as LOSS_FUNCTIONS

DEVICES = ("cpu", "cuda")
ENGINES = ("native", "torch")
"""How the trainer runs (engines.py): the compiled CPU kernel, or batched torch tensors. The
default ('auto', or None) is the kernel where it supports the config, else torch."""
EPSILON_SCHEDULES = ("linear", "exponential")
LOSSES = LOSS_FUNCTIONS.keys()
"""The registered TD losses (``agent.losses``), a live view: a loss registered later is a choice too."""
OPTIMIZERS = ("adamw", "adam")
FIELD_TYPES = {"int": int, "float": float, "str": str, "bool": bool}
"""The Python type of each kind of :class:`DQNConfig` field (its annotations are strings)."""
FIELD_CHOICES = {"optimizer": OPTIMIZERS, "loss": LOSSES, "epsilon_schedule": EPSILON_SCHEDULES, "device": DEVICES}
"""The values a :class:`DQNConfig` text field may take."""


@dataclasses.dataclass(frozen=True)
class DQNConfig:
    """Everything one DQN run needs besides its seed and the pendulum's constants."""

    hidden_size: int = 64
    """Units in each of the two tanh hidden layers (the course report's Table I: a 2 → 64 → 64 → 31 MLP)."""
    gamma: float = 0.95
    """Discount factor of the infinite-horizon MDP (the course report's Table I; the 100-step limit is a truncation, so
    TD targets bootstrap through it)."""
    learning_rate: float = 1e-4
    """Optimizer step size (the course report's Table I; its prose's 1e-3 is overruled by the table)."""
    optimizer: str = "adamw"
    """'adamw' (the course report: torch.optim.AdamW with its defaults) or 'adam' (torch.optim.Adam,
    no weight decay, as Stable-Baselines3's DQN); β = (0.9, 0.999), ε = 1e-8 for both."""
    weight_decay: float = 0.01
    """AdamW's decoupled weight decay: PyTorch's default (the course report uses AdamW with defaults).
    Unused by 'adam', which has none."""
    loss: str = "mse"
    """TD loss, a name registered in agent/losses.py: 'mse', the mean squared TD error (the course
    report), or 'huber', its Huber form with δ = 1 (quadratic below 1, linear above; Mnih et al.
    2015, Stable-Baselines3)."""
    double_q: bool = False
    """Double DQN targets (van Hasselt et al. 2016): the online network picks the next action,
    the target network values it. False: the target network does both (the course report)."""
    max_grad_norm: float = 0.0
    """Clip each gradient to this global L2 norm (as torch.nn.utils.clip_grad_norm_) before
    the optimizer step; 0 clips nothing (the course report). Stable-Baselines3 uses 10."""
    epsilon_start: float = 0.9
    """Exploration rate at step 0 (the course report's Table I)."""
    epsilon_end: float = 0.05
    """Exploration rate after annealing (the course report's Table I)."""
    epsilon_schedule: str = "linear"
    """'linear' over ``epsilon_anneal_steps`` (the course report's Table I "Ann steps", the default), or
    'exponential' with time constant ``epsilon_decay_steps`` (its "epsilon decay")."""
    epsilon_anneal_steps: int = 10_000
    """Steps of the linear annealing from start to end (the course report's Table I "Ann steps")."""
    epsilon_decay_steps: int = 1_000
    """Time constant of the exponential schedule (the course report's Table I "Epsilon decay")."""
    target_period: int = 100
    """Gradient steps between hard copies (τ = 1) into the target network (the course report's prose,
    C = 100). 1 means re-copied after every step: no target network (the course's
    "reset after each step")."""
    batch_size: int = 128
    """Minibatch size of each gradient step (the course report's Table I; its prose's 32 is overruled)."""
    replay_capacity: int = 10_000
    """Ring-buffer size in transitions (the course report's Table I). Equal to ``batch_size`` means no
    experience replay: only the latest transitions (the course's no-replay variants)."""
    episodes: int = 1_000
    """Training episodes of 100 steps each: 100,000 steps (the course report's Table I)."""
    eval_every_episodes: int = 10
    """Episodes between greedy evaluations (not in the course report; a fixed schedule so curves
    of every run share their x-axis)."""
    n_eval_states: int = 100
    """Validation start states of each greedy evaluation during training, shared by every
    run (not in the course report): they draw the learning curves and choose the best checkpoint."""
    eval_seed: int = 598
    """Seed of the validation states, fixed so that every run and baseline is scored on
    the same ones (598 after the course, AE 598)."""
    n_test_states: int = 1000
    """Held-out test start states, drawn from the reset distribution, on which the final
    and the best-on-validation weights are scored once after training (not in the course report;
    1,000 puts a score's start-state noise near 0.1, a tenth of the claims' margin)."""
    test_seed: int = 2015
    """Seed of the test states, other than ``eval_seed`` so the two sets are independent
    (2015 after Mnih et al.)."""
    device: str = "cpu"
    """Where tensors live: 'cpu' (the course report's Table I) or 'cuda'."""

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            expected = FIELD_TYPES[field.type]
            if expected is float and isinstance(value, int) and not isinstance(value, bool):
                object.__setattr__(self, field.name, float(value))
                value = float(value)
            if isinstance(value, bool) is not (expected is bool) or not isinstance(value, expected):
                raise TypeError(f"{field.name} must be of type {expected.__name__}, got {value!r}")
            if expected is float and not math.isfinite(value):
                raise ValueError(f"{field.name} must be finite, got {value!r}")
        positive_ints = ("hidden_size", "epsilon_anneal_steps", "epsilon_decay_steps", "target_period",
                         "batch_size", "replay_capacity", "episodes", "eval_every_episodes", "n_eval_states",
                         "n_test_states")
        for name in positive_ints:
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)}")
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must lie in (0, 1], got {self.gamma}")
        if self.learning_rate <= 0.0:
            raise ValueError(f"learning_rate must be > 0, got {self.learning_rate}")
        if self.weight_decay < 0.0:
            raise ValueError(f"weight_decay must be >= 0, got {self.weight_decay}")
        if self.max_grad_norm < 0.0:
            raise ValueError(f"max_grad_norm must be >= 0 (0: no clipping), got {self.max_grad_norm}")
        for name, choices in FIELD_CHOICES.items():
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {tuple(choices)}, got {getattr(self, name)!r}")
        for name in ("epsilon_start", "epsilon_end"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)}")
        if self.replay_capacity < self.batch_size:
            raise ValueError(f"replay_capacity ({self.replay_capacity}) must be >= batch_size "
                             f"({self.batch_size}): a minibatch is drawn from the buffer")
        for name in ("eval_seed", "test_seed"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.test_seed == self.eval_seed:
            raise ValueError(f"test_seed must differ from eval_seed ({self.eval_seed}): the test states are held out")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def decoupled_weight_decay(self) -> float:
        """The weight decay the optimizer applies: ``weight_decay`` for AdamW, 0 for Adam."""
        return self.weight_decay if self.optimizer == "adamw" else 0.0


def field_docs(cls) -> dict[str, str]:
    """The docstring under each field of a dataclass, read from its source."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body
    docs = {}
    for statement, following in zip(body, body[1:]):
        if (isinstance(statement, ast.AnnAssign) and isinstance(following, ast.Expr)
                and isinstance(following.value, ast.Constant) and isinstance(following.value.value, str)):
            docs[statement.target.id] = " ".join(following.value.value.split())
    return docs


def no_target(config: DQNConfig) -> DQNConfig:
    """Targets from the current online weights: the copy is redone after every step."""
    return dataclasses.replace(config, target_period=1)


def no_replay(config: DQNConfig) -> DQNConfig:
    """A buffer of one minibatch: each update sees the latest ``batch_size`` transitions."""
    return dataclasses.replace(config, replay_capacity=config.batch_size)


VARIANTS = {
    "standard": lambda config: config,
    "no-target": no_target,
    "no-replay": no_replay,
    "no-replay-no-target": lambda config: no_target(no_replay(config)),
}
"""The course's four ablation variants, each a function of the standard config:
standard; no-target (target re-copied after every gradient step, so targets come from the
current online weights); no-replay (a buffer of one minibatch); and both at once."""


def variant_config(variant: str, standard: DQNConfig = DQNConfig()) -> DQNConfig:
    """The config of ``variant``, derived from ``standard``."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; choose from {', '.join(VARIANTS)}")
    return VARIANTS[variant](standard)
