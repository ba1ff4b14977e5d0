"""Phase 2's design: the power of every planned test at the plan's seeds, from phase 1's runs,
and what the plan costs.

Phase 1 is the pilot (``analysis.phase2_plan``). Each test's power is simulated from the pilot
runs its entry names (``analysis.power``), at Bonferroni's level α/m of its family, at the
effect the plan names; beside it, the fewest seeds that would give the plan's target power.
Nothing here reads a phase-2 run.
"""

from __future__ import annotations

import numpy as np

from ..agent.config import DQNConfig
from ..agent.factors import CONFIRMATION_GROUP, cell_group
from ..env.dynamics import PendulumConfig
from ..storage.study import Study
from ..training.native.throughput import run_updates
from ..training.protocol import RunSpec
from . import phase2_plan as plan
from .phase2_measures import persistent_collapse, running_median
from .power import residual_pool, rule_power, seeds_needed
from .verdicts import DOES_NOT_HOLD, HOLDS

LARGEST = 120
"""The most seeds per arm :func:`design_power` searches for the target power."""


def update_multiply_adds(config: DQNConfig, n_inputs: int = 2, n_actions: int = 31) -> int:
    """Multiply-adds of one gradient step on a minibatch, biases and activations not counted.

    Per transition: the online forward at the taken action only (in·H + H·H + H), the target
    network's forward of s′ at every action (in·H + H·H + H·A), the backward (the three layers'
    weight gradients at the taken action, in·H + H·H + H, and the two hidden layers' input
    gradients, H + H·H), and with double Q the online network's forward of s′ (in·H + H·H + H·A).
    For the course's network (2 → 64 → 64 → 31): 4,288 + 6,208 + 8,448 = 18,944, and 25,152
    with double Q."""
    h = config.hidden_size
    taken = n_inputs * h + h * h + h
    every_action = n_inputs * h + h * h + h * n_actions
    backward = taken + h + h * h
    return config.batch_size * (taken + every_action + backward + (every_action if config.double_q else 0))


def run_multiply_adds(spec: RunSpec, pendulum: PendulumConfig = PendulumConfig()) -> int:
    """Multiply-adds of a run's gradient steps (``throughput.run_updates``), by this formula, which
    needs no compiled kernel (tests/test_throughput.py holds it to the kernel's)."""
    return run_updates(spec, pendulum) * update_multiply_adds(spec.config, n_actions=pendulum.n_actions)


def _difference_pool(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Centred residuals of first − second for two arms drawn apart (no shared seed): every pair of
    their residuals, each arm's inflated as :func:`analysis.power.residual_pool` does; (P₁·P₂,)."""
    return (residual_pool(first)[:, None] - residual_pool(second)[None, :]).ravel()


def confirmed_pilot(factorial: Study, confirmation: Study) -> np.ndarray:
    """Phase 1's final scores of the confirmed cell: its confirmation runs and its factorial cell's (n,)."""
    group = cell_group(plan.CONFIRMED_LEVELS)
    return np.concatenate([confirmation.scores(CONFIRMATION_GROUP, "final"), factorial.scores(group, "final")])


def pilot_values(test: plan.PlannedTest, ablation: Study, factorial: Study, confirmation: Study
                 ) -> tuple[np.ndarray, bool, float]:
    """The pilot's per-seed values of a test's measure, whether they are centred residuals already
    (two arms that shared no seed in phase 1), and the pilot's estimate of the test's mean."""
    if test.id == "ConfirmedOverCourse":
        confirmed, standard = confirmed_pilot(factorial, confirmation), ablation.scores("standard", "final")
        return _difference_pool(confirmed, standard), True, float(confirmed.mean() - standard.mean())
    if test.id == "ConfirmedReachesTarget":  # the pilot's scores as the same shares of phase 2's optimum
        values = confirmed_pilot(factorial, confirmation) * (plan.OPTIMUM / plan.PILOT_OPTIMUM)
    else:  # phase 1's four variants hold the same seeds, so the plan's own measures apply to them
        values = test.values(ablation)
    return values, False, float(np.mean(values))


def seeds_of(test: plan.PlannedTest) -> int:
    """The seeds a test is decided on: its one arm's, or those all its arms share."""
    return min(plan.arm(name).seeds for name in test.arms)


def test_design(test: plan.PlannedTest, pool: np.ndarray, centred: bool, estimate: float) -> dict:
    """One test's entry of :func:`design_power`, from its pilot's values."""
    level = plan.ALPHA / len(plan.family_tests(test.family))

    def power(n: int, truth: float, verdict: str) -> float:
        return rule_power(pool, n, test.rule, truth, verdict, level, centred=centred)

    seeds = seeds_of(test)
    return {"id": test.id, "family": test.family, "powered": test.id in plan.POWERED, "level": level, "seeds": seeds,
            "pilot": test.pilot, "pilot_n": len(pool), "pilot_sd": float(np.std(pool, ddof=0 if centred else 1)),
            "pilot_estimate": estimate,
            "powers": (powers := [{"truth": truth, "verdict": verdict, "power": power(seeds, truth, verdict)}
                                  for truth, verdict in test.powers]),
            "meets_target": all(point["power"] >= plan.TARGET_POWER for point in powers),
            "seeds_for_target": seeds_needed(lambda n: min(power(n, *point) for point in test.powers),
                                             largest=LARGEST),
            "at_pilot_estimate": {verdict: power(seeds, estimate, verdict) for verdict in (HOLDS, DOES_NOT_HOLD)}}


def design_power(ablation: Study, factorial: Study, confirmation: Study) -> list[dict]:
    """Every test of the plan with its family's level, its pilot's size, spread and estimate, its
    power at each named point at the plan's seeds and whether every one reaches the target power
    (which the plan's POWERED claims, ``powered``), the fewest seeds giving every point the target
    power (None: more than LARGEST), and the chance of each verdict were the truth the pilot's
    estimate (what to expect, not a power).

    Args: phase 1's studies, its 4 × 25 variants, its 48 factorial runs and its 8 confirmation runs.
    """
    return [test_design(test, *pilot_values(test, ablation, factorial, confirmation)) for test in plan.TESTS]


NULL_PERMUTATIONS = 200
NULL_SEED = 1988


def collapse_noise(ablation: Study, *, window: int, permutations: int = NULL_PERMUTATIONS, seed: int = NULL_SEED
                   ) -> dict:
    """How often the collapse rule fires from fluctuation alone, per variant, and the collapse test's
    mean per-seed value that gives (the plan's COLLAPSE_NOISE).

    Each pilot run's validation curve keeps its first half; its second half becomes a curve that
    never falls (the running maximum of its running median over ``window`` evaluations) plus its own
    second-half residuals about that median, in a random order: its fluctuation on the scale of the
    window, without any lasting fall (a wider window keeps slower wandering as fluctuation). The rule
    (``phase2_measures.persistent_collapse``) is applied ``permutations`` times. Returns {window,
    rates: {variant: rate}, difference: (no-replay + neither) − (standard + no-target)}.
    """
    rng = np.random.default_rng(seed)
    rates = {}
    for variant in plan.ARMS_2X2:
        curves = ablation.eval_curve(variant, discounted=True)
        middle = curves.shape[1] // 2
        median = running_median(curves, window)
        never_falls = np.maximum.accumulate(median, axis=1)[:, middle:]
        residuals = (curves - median)[:, middle:]
        fired = 0
        for _ in range(permutations):
            shuffled = np.take_along_axis(residuals, rng.permuted(np.tile(np.arange(residuals.shape[1]),
                                                                          (len(curves), 1)), axis=1), axis=1)
            null = np.concatenate([curves[:, :middle], never_falls + shuffled], axis=1)
            fired += int(persistent_collapse(null, plan.COLLAPSE_LAST, plan.COLLAPSE_MARGIN).sum())
        rates[variant] = fired / (permutations * len(curves))
    standard, no_target, no_replay, neither = (rates[v] for v in plan.ARMS_2X2)
    return {"window": window, "rates": rates, "difference": (no_replay + neither) - (standard + no_target)}


def plan_cost(pendulum: PendulumConfig = PendulumConfig()) -> dict:
    """The plan's runs and multiply-adds per arm, and in all."""
    arms = {a.name: {"runs": a.seeds, "multiply_adds": sum(run_multiply_adds(s, pendulum) for s in a.specs())}
            for a in plan.ARMS}
    return {"arms": arms, "runs": sum(a["runs"] for a in arms.values()),
            "multiply_adds": sum(a["multiply_adds"] for a in arms.values())}
