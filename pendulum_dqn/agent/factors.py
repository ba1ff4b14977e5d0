"""The gap study's factors: the choices that might close the course's DQN's gap to the optimum.

Stable-Baselines3's DQN, given the course's network, γ, buffer, minibatch, target period and
exploration, differs from the course's in three choices: the Huber loss (δ = 1, as Mnih et
al. 2015), Adam without weight decay, and clipping the gradient at global norm 10. A
fourth is the textbook remedy for Q-learning's overestimation, double DQN (van Hasselt et
al. 2016). Two more are settings a pilot found promising (the 4-seed, one-at-a-time study
this design replaces, and the README's learning-rate sweep): a learning rate of 3e-4 and a
buffer of the whole run (100,000 transitions).

Each factor has two levels: "−" is the course's choice, "+" the alternative. A cell of the
design (``analysis.factorial``) is one setting of every factor, and its config is the
standard config with the "+" factors' fields set.
"""

from __future__ import annotations

import dataclasses

from .config import DQNConfig


@dataclasses.dataclass(frozen=True)
class Factor:
    """One two-level factor: the config field it sets, its "−" (the course's) and "+" values."""

    name: str
    field: str
    low: object
    high: object
    label: str
    """How the report names the "+" level."""


FACTORS = (
    Factor("huber", "loss", "mse", "huber", "Huber loss"),
    Factor("double", "double_q", False, True, "double Q"),
    Factor("adam", "optimizer", "adamw", "adam", "Adam"),
    Factor("clip", "max_grad_norm", 0.0, 10.0, "clip at 10"),
    Factor("lr", "learning_rate", 1e-4, 3e-4, "lr 3e-4"),
    Factor("buffer", "replay_capacity", 10_000, 100_000, "buffer 100k"),
)
"""The design's factors, in the order of its columns (A to F)."""
FACTOR_NAMES = tuple(factor.name for factor in FACTORS)


def cell_config(levels, standard: DQNConfig = DQNConfig()) -> DQNConfig:
    """The config of one cell: ``levels`` (K,) of ±1, one per factor of :data:`FACTORS`; the
    standard config's own value of a field must be the factor's "−" level."""
    levels = tuple(int(level) for level in levels)
    if len(levels) != len(FACTORS) or set(levels) - {-1, 1}:
        raise ValueError(f"a cell sets each of the {len(FACTORS)} factors to -1 or +1, got {levels}")
    fields = {}
    for factor, level in zip(FACTORS, levels):
        if getattr(standard, factor.field) != factor.low:
            raise ValueError(f"the standard config's {factor.field} is {getattr(standard, factor.field)!r}, not the "
                             f"factor {factor.name}'s '-' level {factor.low!r}")
        fields[factor.field] = factor.high if level > 0 else factor.low
    return dataclasses.replace(standard, **fields)


def cell_group(levels) -> str:
    """The run name (``RunSpec.group``) of a cell's runs, e.g. 'gap+huber+adam+lr' ('gap' when
    every factor is at its course level)."""
    return "gap" + "".join(f"+{factor.name}" for factor, level in zip(FACTORS, levels) if level > 0)


def cell_label(levels, *, short: bool = False) -> str:
    """How the report names a cell: its "+" factors ('Huber loss, lr 3e-4'; with ``short``,
    'huber + lr'), or 'course' when there are none."""
    names = [factor.name if short else factor.label for factor, level in zip(FACTORS, levels) if level > 0]
    return (" + " if short else ", ").join(names) or "course"


CONFIRMATION_GROUP = "gap-confirmation"
"""The run name of the confirmation runs of the configuration the factorial predicts best."""
