"""The gap study's arms: the course's DQN with the choices that might close its gap to the optimum.

Stable-Baselines3's DQN, given the course's network, γ, buffer, minibatch, target period and
exploration, differs from the course's in three choices: the Huber loss (δ = 1, as Mnih et
al. 2015), Adam without weight decay, and clipping the gradient at global norm 10. A
fourth is the textbook remedy for Q-learning's overestimation, double DQN (van Hasselt et
al. 2016). Each arm is the standard variant with some of them, so "standard" itself is the
ablation's standard variant, on the same seeds.

The last arm, "tuned", also raises the learning rate to 3e-4 and the buffer to the whole
run (100,000 transitions). The four fixes alone did not reach 95% of the optimum in a pilot
(6 seeds), and the README's learning-rate sweep had found the course's 1e-4 slow; of the
pilot's candidates on top of the four fixes (learning rate 3e-4 or 1e-3; with 3e-4, a
100,000-transition buffer, 30,000 annealing steps, or a target period of 300), this one had
the highest validation score (the mean of the last 10% of the validation evaluations). The
pilot and the sweep used seeds 0 to 5, so the gap study is scored on seeds none of them saw
(``pipeline.reproduce.Budget.gap_seeds``) and on the test states, which the choice never saw.
"""

from __future__ import annotations

import dataclasses

from .config import DQNConfig

FIXES = {"huber": {"loss": "huber"}, "double": {"double_q": True}, "adam": {"optimizer": "adam"},
         "clip": {"max_grad_norm": 10.0}}
"""Each fix as the config fields it sets."""
ALL_FIXES = {name: value for fix in FIXES.values() for name, value in fix.items()}
TUNED = {"learning_rate": 3e-4, "replay_capacity": 100_000}
"""What the tuned arm changes on top of the four fixes."""

ARMS = {"standard": {}, **{f"+{name}": fields for name, fields in FIXES.items()}, "+all": ALL_FIXES,
        "+tuned": {**ALL_FIXES, **TUNED}}
"""arm → the fields it changes in the standard config; the order of the report's tables."""
LABELS = {"standard": "standard (course)", "+huber": "+ Huber loss", "+double": "+ double Q", "+adam": "+ Adam",
          "+clip": "+ clip at 10", "+all": "+ all four", "+tuned": "+ all four, lr 3e-4, buffer 100k"}
"""How the report names each arm."""


def arm_variant(arm: str) -> str:
    """The run name (``RunSpec.variant``) of an arm's runs: 'standard', or e.g. 'standard+huber'."""
    check_arm(arm)
    return "standard" if arm == "standard" else f"standard{arm}"


def arm_config(arm: str, standard: DQNConfig = DQNConfig()) -> DQNConfig:
    """The config of ``arm``: the standard config with the arm's fields set."""
    check_arm(arm)
    return dataclasses.replace(standard, **ARMS[arm])


def check_arm(arm: str) -> None:
    if arm not in ARMS:
        raise ValueError(f"unknown gap-study arm {arm!r}; choose from {', '.join(ARMS)}")
