"""Phase 2's analysis plan: the confirmatory tests, fixed in code before any of their runs exist.

Everything this project ran before phase 2 is **phase 1, exploratory** (``analysis.plan``):
no part of its plan was fixed before its data, and its reported training replaced an
earlier one after that one had been seen. Phase 1's runs are phase 2's **pilot**: the spread
every sample size below is chosen from (``analysis.phase2_design``), and where the
measurements below were worked out. Phase 2 asks phase 1's questions again, on seeds and
test states that no earlier run, pilot, sweep or extension used, with every test's score,
margin or direction, level, family, sample size, collapse rule and optimum fixed here first.

**How the plan is held to.** The SHA-256 of :data:`PLAN_SOURCES` (this file, its measures, the
code that decides its tests and the rules that code runs) and of every planned run's spec is
recorded in ``phase2_plan.sha256`` beside this file, one line per version, oldest first.
Training refuses a phase-2 run (:func:`is_phase2`) while the digest is not the last line there,
while the checkout has uncommitted changes, or on any engine but the CPU kernel; each phase-2
run's manifest entry records the digest, the plan's commit and the commit it was trained at
(``pipeline.phase2_guard``), and the decisions refuse a study that is not exactly the planned
runs under that digest (``analysis.phase2_analysis.check_planned``). A change after the plan has
landed is a new line there and an entry in :data:`DEVIATIONS` with its reason;
``tests/test_phase2_plan.py`` holds the two counts together. ``git log --
pendulum_dqn/analysis/phase2_plan.py`` shows the plan's commit, and the manifests the first
commit that trained a phase-2 run.

**Conventions** (phase 1's, restated so that this plan holds them; ``analysis.verdicts``):

- Every test has two directions ("holds" and "does not hold"), each a one-sided test at level
  :data:`ALPHA`; its p-value is the smaller of the two. With a 95% interval a direction is taken
  exactly when the interval clears its boundary.
- Within a family, Holm's procedure adjusts the p-values (``analysis.multiplicity``); a test is
  decided when its adjusted p-value is below ALPHA, and is otherwise **inconclusive**, whatever
  its raw interval says. Because a test's p-value is the smaller of its two directions', the
  error controlled is that of deciding any test of a family in a wrong direction: at most about
  2·ALPHA = 5% per family. Families are adjusted apart, each answering its own question; there
  is no correction across the three.
- Design power is the chance of a declared verdict at a truth named here
  (:attr:`PlannedTest.powers`), not at an estimate, simulated from the pilot's per-seed values
  (``analysis.power``: their residuals resampled, the truth added), at Bonferroni's level
  ALPHA/m, a lower bound on the power under Holm's procedure. A test is *powered* when every one
  of its named points has power ≥ :data:`TARGET_POWER` at its seeds.
- Scores: *final*, the final weights' mean discounted return over the phase-2 test states;
  *checkpoint*, the same of the weights chosen on the validation states (the first evaluation
  with the highest mean validation return). The validation states (seed 598) are phase 1's, as
  is every run's training protocol; the measures of fluctuation and collapse read the validation
  curve, on the states phase 1 developed them on. Seed k of every arm shares its random streams,
  so a test of several arms pairs them by seed, on the seeds they all hold (FIRST_SEED to
  FIRST_SEED + n − 1, n the smallest arm's); a test of one arm uses all its seeds.
- Phase 2 is analysed once, when all of :func:`specs` are trained: no interim look, no run left
  out (a collapsed run counts as it scored). Every run trains on the CPU kernel, whose bits are
  the same on every CPU, so one seed gives one run anywhere: a run that fails to train is a fault
  to mend (a deviation), not an outcome, and is trained again to the same bits.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..agent.config import VARIANTS, DQNConfig, variant_config
from ..agent.factors import FACTORS, cell_config
from ..storage.study import Study
from ..training.protocol import RunSpec
from .claims import QUOTES
from .phase2_measures import fluctuation, persistent_collapse
from .plan import Deviation
from .verdicts import DOES_NOT_HOLD, HOLDS, Equivalence, Exceeds, Greater, Rule

PLAN_SOURCES = ("analysis/phase2_plan.py", "analysis/phase2_measures.py", "analysis/phase2_analysis.py",
                "analysis/verdicts.py", "analysis/statistics.py", "analysis/multiplicity.py", "storage/study.py")
"""The files, in ``pendulum_dqn/``, whose bytes are the plan (docstrings included: the reasons are
part of it): this file; the two measures it defines; the code that decides its tests
(``phase2_analysis``); the rules, intervals and Holm's procedure that code runs; and the scores it
reads (``storage.study``). Phase 1 uses the last four too, so a change to any of them after the plan
has landed is a declared deviation. The digest also covers every run's spec (:func:`specs`: group,
seed and the whole config), so that the arms cannot change with the code that builds them; the
training code is recorded run by run instead (the commit each run was trained at)."""
PACKAGE = Path(__file__).resolve().parents[1]
DIGESTS = Path(__file__).with_name("phase2_plan.sha256")

# ---------------------------------------------------------------------------------------------
# Levels, power, margins

ALPHA = 0.025
"""Each one-sided test's level; two-sided 95% intervals (as phase 1; ``analysis.verdicts``
reads phase 1's, and a test holds the two equal)."""
TARGET_POWER = 0.8
MARGIN = 1.0
"""δ, the one margin of the family ``course``: "roughly x" holds when the 95% interval lies
inside [x − δ, x + δ], "similar" and "no significant impact" when the paired value's lies
inside [−δ, δ].

Why 1, fixed before phase 2's data: the course states its numbers in whole units of
discounted return ("roughly 13", "11", "10"), so a claim stated to the unit is taken to mean
within one unit of it. One unit is 8% of the optimum (:data:`OPTIMUM`), well above the standard
error of a score over its 1,000 test states (0.12 to 0.26 across the variants in phase 1; every
run is scored on the same states, so this is an offset shared by the runs, and the claims are
about these test states) and well below the distance between "roughly 13" and "roughly 10".
Phase 1 used the same δ, with a robustness table at 0.5 and 1.5; here it is fixed, with no
alternative. Since 13 lies above the optimum, "roughly 13" can hold only through the part of
[12, 14] below it."""
DIRECTIONAL_EFFECT = 2 * MARGIN
"""The truth at which the family ``course``'s two directional tests are powered, each in its own
units (discounted return): 2δ, one δ beyond their margin. Both are asked for more than an effect
above 0, as the course words them: replay "critical" as a main effect above δ, whereas "no
significant impact" is one within ±δ; "much more erratic" as fluctuation more than δ above
standard's, about a doubling of standard's in phase 1 (1.17)."""
TARGET_SHARE = 0.95
"""The share of the optimum the confirmed cell is asked to exceed (phase 1's question, kept)."""
GAP_MARGIN = 1 - TARGET_SHARE
"""The one margin of the family ``gap``, as a share of the optimum: the distance from the target
share to the optimum itself. The share test is powered at a true share half-way between the two,
97.5% ("holds"), and as far below the target, 92.5% ("does not hold"); the paired test against
the course's cell at an advantage of GAP_MARGIN × OPTIMUM (0.63), the advantage that would carry a
cell from 90% to 95% of the optimum."""
COLLAPSE_EFFECT = 0.25
"""The collapse test is powered at a collapse rate without replay this far above what fluctuation
alone gives (:data:`COLLAPSE_NOISE`), phase 1's effect for its factorial's collapse family."""

# ---------------------------------------------------------------------------------------------
# Seeds, test states and the configuration

FIRST_SEED = 4000
"""Phase 2's seeds are FIRST_SEED onwards, which nothing before it used: phase 1's runs used
seeds 0-24 (the ablation, and within it its pilots, every sweep and the Q-learning baseline),
100-147 (the factorial), 200-207 (the confirmation) and 300-307 (the extension's long runs).
Every seed from here up is phase 2's (:func:`is_phase2`)."""
TEST_SEED = 1957
"""The phase-2 test states' seed (1957, the year of Bellman's *Dynamic Programming*): neither the
validation states' 598 nor phase 1's test states' 2015."""
N_TEST_STATES = 1000
CONFIG = DQNConfig(test_seed=TEST_SEED, n_test_states=N_TEST_STATES)
"""Every phase-2 run's base configuration: the course's (``agent.config``), with phase 1's
protocol (1,000 episodes, a greedy evaluation every 10 on the same 100 validation states) and
the fresh test states."""


@dataclasses.dataclass(frozen=True)
class Arm:
    """One configuration of phase 2, trained on seeds FIRST_SEED to FIRST_SEED + seeds − 1."""

    name: str
    """Its runs' group (``RunSpec.group``)."""
    seeds: int
    config: DQNConfig
    why: str

    def specs(self) -> list[RunSpec]:
        return [RunSpec(self.name, FIRST_SEED + k, self.config) for k in range(self.seeds)]


CONFIRMED_LEVELS = (1,) * len(FACTORS)
"""The confirmed cell: every factor of ``agent.factors`` at "+" (Huber loss, double Q, Adam, clip
at 10, lr 3e-4, buffer 100k), the cell phase 1's factorial predicted best and its confirmation
trained; fixed here, not recomputed from phase 2's data."""
ARMS_2X2 = ("standard", "no-target", "no-replay", "no-replay-no-target")
"""The ablation as a 2 × 2, (replay, target network) = (+, +), (+, −), (−, +), (−, −)."""
SEEDS = {"standard": 30, "no-target": 30, "no-replay": 50, "no-replay-no-target": 30, "confirmed": 19}
"""Seeds per arm. Why these, from phase 1's runs (``analysis.phase2_design.design_power``;
``python -m pendulum_dqn design`` prints every power from a full build): each arm has the seeds its
tests in :data:`POWERED` need for power ≥ 0.8 at every named point. Standard and no-target: 30
("similar" on the final score needs 27, the collapse test 25, "roughly 10" 21); no-replay: 50
("roughly 11" needs 49, its spread being almost twice standard's); no-replay-no-target: 30, the
seeds the 2 × 2 and collapse tests share; the confirmed cell: 19 (its test against the course's
cell needs 17, the share test 4, and the budget's remainder pays for two more, since phase 1's
share lies near the share test's boundary). The five arms cost 40.01 T multiply-adds
(``phase2_design.plan_cost``), 99% of what phase 1's ablation, factorial and confirmation cost
(40.32 T): the budget."""
ARMS = (
    *(Arm(variant, SEEDS[variant], variant_config(variant, CONFIG), "an ablation variant of the course's DQN; "
          "standard is also the course's cell, the gap's concurrent control") for variant in VARIANTS),
    Arm("confirmed", SEEDS["confirmed"], cell_config(CONFIRMED_LEVELS, CONFIG), "the confirmed cell"),
)


PROBE_CONFIG = DQNConfig(episodes=6, eval_every_episodes=2, n_eval_states=10, n_test_states=10)
PROBE_SPECS = (RunSpec("probe-standard", 1, PROBE_CONFIG),
               RunSpec("probe-confirmed", 1, cell_config(CONFIRMED_LEVELS, PROBE_CONFIG)))
"""Two short runs, of the course's config and of the confirmed cell's (seed 1 and phase 1's test
states: no phase-2 run), whose every record pins what the training code computes: the plan's
digest covers the plan, not the trainer, which may be made faster between the plan and its runs,
but must then give these bits (:data:`PROBE_DIGEST`); training refuses phase-2 runs otherwise."""
PROBE_DIGEST = "942147992004b04c9cf72a2b5d7d978e83c4eb1c2656b813941a2af896e3f6b2"
"""SHA-256 of :data:`PROBE_SPECS`' records (:func:`probe_digest`) from the training code at the
plan's commit."""


def probe_digest(results) -> str:
    """SHA-256 of every array of each run's record (weights included), in the record's field order."""
    digest = hashlib.sha256()
    for result in results:
        for field in dataclasses.fields(result):
            value = getattr(result, field.name)
            arrays = value if isinstance(value, dict) else {"": value} if isinstance(value, np.ndarray) else {}
            for key in sorted(arrays):
                digest.update(f"{field.name}.{key}".encode() + np.ascontiguousarray(arrays[key]).tobytes())
    return digest.hexdigest()


def arm(name: str) -> Arm:
    for candidate in ARMS:
        if candidate.name == name:
            return candidate
    raise ValueError(f"unknown phase-2 arm {name!r}; the plan declares {', '.join(a.name for a in ARMS)}")


def specs() -> list[RunSpec]:
    """Every run of phase 2, arm by arm."""
    return [spec for candidate in ARMS for spec in candidate.specs()]


def is_phase2(spec: RunSpec) -> bool:
    """Whether a run is phase 2's: a seed from FIRST_SEED on, or the phase-2 test states."""
    return spec.seed >= FIRST_SEED or spec.config.test_seed == TEST_SEED


# ---------------------------------------------------------------------------------------------
# Measures

FLUCTUATION_WINDOW = 5
"""Evaluations (50 episodes) in the running median that "more erratic" measures fluctuation about."""
FLUCTUATION_SHARE = 0.5
"""The first half of training: the course's "initially"."""
COLLAPSE_LAST = 10
"""A run collapses when the mean of its last 10 evaluations (episodes 910 to 1,000, the last tenth
of training) lies more than Δ below the best mean of 10 successive evaluations over its training
(``analysis.phase2_measures.persistent_collapse``). Phase 1's rule compared the final weights
alone with the checkpoint, and 16 of its 29 dated collapses fell at episode 990 or later: a dip
at the last evaluation. Means over a tenth of training on both sides ask that the fall last, and
keep the best single evaluation, a maximum of noisy values, from counting as the level lost."""
COLLAPSE_MARGIN = 1.0
"""Δ, in discounted return: as δ, one unit of the course's stated precision."""
COLLAPSE_NOISE = 0.35
"""The one margin of the family ``collapse``: how far the collapse test's per-seed value (the runs
without replay that collapse minus those with it, :func:`collapses_without_replay`) lies above 0
from fluctuation alone. A best stretch of 10 evaluations is a maximum of fluctuating values, so a
run that fluctuates more crosses the rule more often without losing any level, and runs without
replay fluctuate more. Measured on the pilot (``analysis.phase2_design.collapse_noise``): each
phase-1 run's second half replaced by a curve that never falls (the running maximum of its running
median over w evaluations) plus its own residuals about that median in a random order, 200 times,
for w in COLLAPSE_NOISE_WINDOWS, the wider keeping slower wandering as fluctuation; the largest
difference, 0.342 at w = 21 (rates 2.9%, 6.4%, 20.6% and 22.9% of standard's, no-target's,
no-replay's and no-replay-no-target's runs; 0.263 at w = 5), rounded up. The test holds only
above it, and does not hold only below it. The margin is itself an estimate from 25 pilot seeds
(its standard error about 0.08) and is taken as known; a null that keeps each run's order of
residuals, shifting them circularly instead of shuffling, gave nearly the same (0.346 at w = 21)."""
COLLAPSE_NOISE_WINDOWS = (5, 11, 21)


def arm_fluctuation(study: Study, arm_name: str) -> np.ndarray:
    """Per seed, the fluctuation of an arm's validation curve over the first half of training (S,)."""
    return fluctuation(study.eval_curve(arm_name, discounted=True), FLUCTUATION_WINDOW, FLUCTUATION_SHARE)


def arm_collapsed(study: Study, arm_name: str) -> np.ndarray:
    """Per seed, whether an arm's run collapsed by the persistence rule, as 0 or 1 (S,)."""
    curves = study.eval_curve(arm_name, discounted=True)
    return persistent_collapse(curves, COLLAPSE_LAST, COLLAPSE_MARGIN).astype(np.float64)


MEASURES = {"final": lambda study, name: study.scores(name, "final"),
            "checkpoint": lambda study, name: study.scores(name, "best"),
            "fluctuation": arm_fluctuation, "collapsed": arm_collapsed}
"""Each per-seed measure of an arm: (study, arm) → (S,)."""


def common(study: Study, arms: tuple[str, ...], measure: str) -> np.ndarray:
    """``measure`` of each of ``arms`` on the seeds they all hold, (S, len(arms)); a ValueError if
    the arms' first seeds differ (every arm trains FIRST_SEED onwards)."""
    seeds = [study.seeds(name) for name in arms]
    n = min(map(len, seeds))
    if any(s[:n] != seeds[0][:n] for s in seeds):
        shown = ", ".join(f"{name} {held[:n]}" for name, held in zip(arms, seeds))
        raise ValueError(f"paired tests need seed-aligned arms: {shown}")
    return np.stack([MEASURES[measure](study, name)[:n] for name in arms], axis=1)


def paired(study: Study, first: str, second: str, measure: str) -> np.ndarray:
    """Per shared seed, ``first``'s ``measure`` − ``second``'s (S,)."""
    values = common(study, (first, second), measure)
    return values[:, 0] - values[:, 1]


def main_effect(study: Study, factor: str, measure: str = "final") -> np.ndarray:
    """Per shared seed, the 2 × 2 ablation's main effect of ``factor`` ('replay' or 'target') (S,):
    replay's is ((standard + no-target) − (no-replay + neither))/2, the target network's
    ((standard + no-replay) − (no-target + neither))/2."""
    standard, no_target, no_replay, neither = common(study, ARMS_2X2, measure).T
    if factor == "replay":
        return ((standard + no_target) - (no_replay + neither)) / 2
    if factor == "target":
        return ((standard + no_replay) - (no_target + neither)) / 2
    raise ValueError(f"the 2 × 2 ablation's factors are 'replay' and 'target', got {factor!r}")


def collapses_without_replay(study: Study) -> np.ndarray:
    """Per shared seed, how many of no-replay's and no-replay-no-target's runs collapse minus how many
    of standard's and no-target's (S,), in {−2, ..., 2}: its mean is twice the difference between
    the collapse rates without replay and with it."""
    standard, no_target, no_replay, neither = common(study, ARMS_2X2, "collapsed").T
    return (no_replay + neither) - (standard + no_target)


# ---------------------------------------------------------------------------------------------
# The optimum

OPTIMUM_HORIZON = 100
"""The optimum is the **100-step** optimal discounted return of each test state,
V*_100(s) = max over policies of Σ_{t<100} γ^t r_{t+1}, the most an episode can return, by
backward induction over the 100 steps on the known model (``baselines.finite_horizon``). The
infinite-horizon E[V*] over the reset distribution, phase 1's ceiling, stays as a check only."""
OPTIMUM_GRIDS = ((100, 101), (200, 201), (400, 401), (800, 801))
"""(n_θ, n_θ̇) of the backward induction's grids (θ periodic, θ̇ over ±20, bilinear values), each
halving both spacings of the last. The three coarsest gave an error bound of 0.056, above
:data:`OPTIMUM_MAX_ERROR`, so the fourth was added (the plan's rule: add a finer grid, remove none,
until the bound holds); the observed order of convergence was 1.34 over the first three and 1.41
over the last three."""
OPTIMUM_MAX_ERROR = 0.03
"""The optimum, one number, is Richardson's extrapolation of the mean of V*_100 over the test
states from the three finest grids; its error bound, the distance from the finest grid's mean to
that limit, must be below 0.03, under a twentieth of the share test's margin (GAP_MARGIN × the
optimum, 0.63) and of δ. The finest grid's greedy policy, played from each test state on the
simulator, is a feasible policy: its mean return must lie below the optimum, and within the bound
of it. Against the confirmed cell's small spread (0.06 between seeds in phase 1) even this bound
is not negligible, hence the band of :data:`OPTIMUM_FEASIBLE`."""
OPTIMUM = 12.6734
"""The optimum of the phase-2 test states, computed before any phase-2 run (``baselines.
finite_horizon.finite_horizon_optimum`` on OPTIMUM_GRIDS: grid means 12.3140, 12.5343, 12.6211,
12.6537; limit 12.6734, order 1.41). The build computes it again and decides nothing against
another value; every share phase 2 reports is of this number."""
OPTIMUM_BOUND = 0.0197
"""Its error bound, |OPTIMUM − the finest grid's mean|: Richardson's estimate of the error, not a
guarantee (it assumes the observed order holds beyond the finest grid)."""
OPTIMUM_FEASIBLE = 12.6617
"""The mean return of the finest grid's greedy policy on the simulator: a policy's return, so a
lower bound on the true optimum whatever the grids' error. The share test decides "holds" only
against OPTIMUM + OPTIMUM_BOUND and "does not hold" only against this: the optimum's uncertainty
can make it inconclusive; "does not hold" cannot be wrong on its account, and "holds" only if the
optimum exceeds Richardson's bound."""
PILOT_OPTIMUM = 12.6711
"""The same optimum of phase 1's test states (seed 2015), computed the same way at the same time
(grid means 12.3312, 12.5453, 12.6296, 12.6574; order 1.60, error bound 0.0137; the greedy policy
returns 12.6632): the denominator of the pilot's shares in the design."""

# ---------------------------------------------------------------------------------------------
# The tests


@dataclasses.dataclass(frozen=True)
class PlannedTest:
    """One confirmatory test."""

    id: str
    family: str
    claim: str
    """The hypothesis in this study's words."""
    measure: str
    """What is measured, per seed."""
    method: str
    """The interval that decides it."""
    rule: Rule
    """The t-interval rule that decides it (``analysis.verdicts``)."""
    values: Callable[[Study], np.ndarray]
    """Per-seed values (S,) from phase 2's study."""
    powers: tuple[tuple[float, str], ...]
    """The named points of its design power: (truth, the verdict whose chance is its power there),
    in the values' units. An equivalence is powered at its target (holds) and 2δ from it on the
    side phase 1's estimate lay (does not hold); a directional test at its named effect."""
    pilot: str
    """Phase 1's runs its design power draws the spread from."""
    arms: tuple[str, ...]
    quote: str = ""
    """The course report's words, verbatim, for the course's claims (``analysis.claims.QUOTES``)."""


def _about(test_id: str, variant: str, value: float, holds_at: float, not_at: float) -> PlannedTest:
    return PlannedTest(test_id, "course", f"{variant}'s final score is roughly {value:g}",
                       f"final score of {variant}", "95% t-interval inside [x − δ, x + δ]",
                       Equivalence(value, MARGIN), lambda study: MEASURES["final"](study, variant),
                       ((holds_at, HOLDS), (not_at, DOES_NOT_HOLD)), f"phase 1's 25 {variant} runs", (variant,),
                       QUOTES[variant])


TESTS = (
    _about("StandardThirteen", "standard", 13.0, 12.5, 11.0),  # 13 lies above the optimum: "holds" at 12.5
    _about("NoReplayEleven", "no-replay", 11.0, 11.0, 9.0),
    _about("NoTargetTen", "no-target", 10.0, 10.0, 12.0),
    PlannedTest(
        "NoTargetSimilar", "course", "no-target performs similarly to standard",
        "paired difference of final scores, no-target − standard", "95% t-interval inside [−δ, δ]",
        Equivalence(0.0, MARGIN), lambda study: paired(study, "no-target", "standard", "final"),
        ((0.0, HOLDS), (-2.0, DOES_NOT_HOLD)), "phase 1's 25 seed pairs", ("standard", "no-target"),
        QUOTES["similar"]),
    PlannedTest(
        "NoTargetSimilarMaximum", "course", "no-target reaches a maximum similar to standard's",
        "paired difference of checkpoint scores, no-target − standard", "95% t-interval inside [−δ, δ]",
        Equivalence(0.0, MARGIN), lambda study: paired(study, "no-target", "standard", "checkpoint"),
        ((0.0, HOLDS), (-2.0, DOES_NOT_HOLD)), "phase 1's 25 seed pairs", ("standard", "no-target"),
        QUOTES["similar"]),
    PlannedTest(
        "TargetErraticEarly", "course", "without the target network, early training fluctuates much more",
        "paired difference, no-target − standard, of the fluctuation over the first half of training: the mean "
        "absolute residual of the validation curve about its running median over 5 evaluations, which a rise "
        "(learning) leaves at 0", "95% t-interval above δ (holds) or below δ (does not hold)",
        Exceeds(above=MARGIN, below=MARGIN), lambda study: paired(study, "no-target", "standard", "fluctuation"),
        ((DIRECTIONAL_EFFECT, HOLDS),), "phase 1's 25 seed pairs", ("standard", "no-target"), QUOTES["erratic"]),
    PlannedTest(
        "ReplayCritical", "course", "experience replay is critical: its main effect on the final score exceeds δ",
        "per seed, replay's main effect in the 2 × 2 ablation on the final score (:func:`main_effect`)",
        "95% t-interval above δ (holds) or below δ (does not hold)", Exceeds(above=MARGIN, below=MARGIN),
        lambda study: main_effect(study, "replay"), ((DIRECTIONAL_EFFECT, HOLDS),), "phase 1's 25 seed quadruples",
        ARMS_2X2, QUOTES["replay"]),
    PlannedTest(
        "TargetNoImpact", "course", "the target network has no significant impact on the final score",
        "per seed, the target network's main effect in the 2 × 2 ablation on the final score", "95% t-interval "
        "inside [−δ, δ]", Equivalence(0.0, MARGIN), lambda study: main_effect(study, "target"),
        ((0.0, HOLDS), (2.0, DOES_NOT_HOLD)), "phase 1's 25 seed quadruples", ARMS_2X2, QUOTES["replay"]),
    PlannedTest(
        "ConfirmedOverCourse", "gap", "the confirmed cell scores above the course's cell, on the same seeds",
        "paired difference of final scores, confirmed − standard", "95% t-interval above 0", Greater(),
        lambda study: paired(study, "confirmed", "standard", "final"), ((GAP_MARGIN * OPTIMUM, HOLDS),),
        "phase 1's 11 runs of the confirmed cell (its 8 confirmation runs and the factorial's 3) and its 25 "
        "standard runs, drawn apart: they shared no seed, so the spread is that of unpaired runs, which pairing "
        "by seed can only narrow when the two arms' scores correlate positively", ("confirmed", "standard")),
    PlannedTest(
        "ConfirmedReachesTarget", "gap", f"the confirmed cell's final score exceeds {TARGET_SHARE:.0%} of the optimum",
        "final score of the confirmed cell", "95% t-interval above 0.95 × (OPTIMUM + OPTIMUM_BOUND), or below 0.95 × "
        "OPTIMUM_FEASIBLE",
        Exceeds(above=TARGET_SHARE * (OPTIMUM + OPTIMUM_BOUND), below=TARGET_SHARE * OPTIMUM_FEASIBLE),
        lambda study: MEASURES["final"](study, "confirmed"),
        (((TARGET_SHARE + GAP_MARGIN / 2) * OPTIMUM, HOLDS),
         ((TARGET_SHARE - GAP_MARGIN / 2) * OPTIMUM, DOES_NOT_HOLD)),
        "phase 1's 11 runs of the confirmed cell, scaled by OPTIMUM / PILOT_OPTIMUM (none of them collapsed, so "
        "their spread may understate phase 2's; their mean lies near the boundary, 95.3% of the optimum, where "
        "'holds' has a chance of 0.27 at 19 seeds)", ("confirmed",)),
    PlannedTest(
        "ReplayPreventsCollapse", "collapse", "without experience replay more runs collapse than fluctuation explains",
        "per shared seed, the runs of no-replay and no-replay-no-target that collapse minus those of standard and "
        "no-target (:func:`collapses_without_replay`): the seed, not the run, is the unit, since a seed's four "
        "runs share their random streams", "95% t-interval above COLLAPSE_NOISE (holds) or below it (does not hold)",
        Exceeds(above=COLLAPSE_NOISE, below=COLLAPSE_NOISE), collapses_without_replay,
        ((COLLAPSE_NOISE + 2 * COLLAPSE_EFFECT, HOLDS),), "phase 1's 25 seed quadruples", ARMS_2X2),
)
"""Every confirmatory test, family by family. The course's claims are tested as the course words
them, with the measurements phase 1 worked out after its data, fixed now before the new data:
"roughly x" on the final score ("eventually stabilizes" is where training ends); "similar
performance, with both ... achieving a similar maximum" as two equivalences, of the final scores
and of the checkpoint scores; "initially ... more erratic" over the first half, without the target
against with it, both with replay (the course's own comparison), on a measure that does not count
learning, and "much more" as more than δ; "experience replay is a critical component ...; the
target network does not have a significant impact" as replay's main effect above δ and the target
network's within ±δ."""
FAMILIES = {
    "course": "the course report's claims, on the four variants",
    "gap": "the confirmed cell against the course's cell, on the same seeds, and against the optimum",
    "collapse": "phase 1's exploratory finding that without replay more runs collapse",
}
POWERED = ("NoReplayEleven", "NoTargetTen", "NoTargetSimilar", "NoTargetSimilarMaximum", "ConfirmedOverCourse",
           "ConfirmedReachesTarget", "ReplayPreventsCollapse")
"""The tests :data:`SEEDS` is sized for. The other four are tested all the same, with the power
``python -m pendulum_dqn design`` prints, and are not powered because the budget cannot pay for
them (from phase 1's spread, ``analysis.phase2_design``):

- "roughly 13": 13 lies above the optimum, so "holds" needs a truth in [12, 12.67]; at 12.5 its
  power is 0.56 at 30 seeds and 0.8 needs 62 (its "does not hold" at 11 has power 1.00).
- "much more erratic": its paired values spread by σ 2.15 in phase 1, so at 2δ (δ beyond its
  margin) its power is 0.34 at 30 seeds, and 0.8 needs 55 of standard and no-target.
- replay "critical": replay's per-seed main effect spreads by σ 1.72, so at 2δ its power is 0.61
  at 30 and 0.8 needs 40 seeds of all four variants (at phase 1's estimate, 2.4, it holds with
  probability 0.94).
- the target network's "no significant impact": σ 1.63, so at 30 seeds "holds" at a true 0 has
  power 0.33 and "does not hold" at 2δ 0.67, and 0.8 needs 47 seeds of all four.

Powering all four would take 74 more runs, 17.9 T multiply-adds, 44% past the budget, and no
other split of the budget powers any of them without dropping the gap family. The cells
one factor away from the confirmed cell are not trained at all: at an effect of 0.3 (phase 1's
largest main effects on the final score were 0.26 and 0.29), with the spread of phase 1's
factorial within its cells, each needs 20 seeds, and the six would cost 37.0 T, about as much as
the rest of phase 2."""


def family_tests(family: str) -> tuple[PlannedTest, ...]:
    if family not in FAMILIES:
        raise ValueError(f"unknown phase-2 family {family!r}; the plan declares {', '.join(FAMILIES)}")
    return tuple(t for t in TESTS if t.family == family)


# ---------------------------------------------------------------------------------------------
# Estimates, declared with the tests and deciding nothing

GAP_CLOSED = ("the share of the course cell's gap to the optimum that the confirmed cell closes, "
              "(confirmed − standard) / (OPTIMUM − standard), mean final scores on the seeds the two share, with a "
              "95% paired percentile bootstrap over those seeds (10,000 resamples)")
COURSE_READOUT_WINDOWS = (10, 100)
"""Where "roughly 13" most likely came from: per run, the highest value over training of a moving
average of its training episodes' discounted returns, over 10 and over 100 episodes (one run's
smoothed training curve at its best, as a course report's figure would show it); the median over
seeds and how many runs reach 12.5 (which rounds to 13), per variant. A description."""
REPLICATION_SIZES = (5, 10, 15, 25)
REPLICATION_DRAWS = 1000
REPLICATION_SEED = 1988
REPLICATION_IQM_RESAMPLES = 1000
REPLICATION_PROTOCOLS = {"estimator": ("mean with its t-interval", "IQM with its percentile bootstrap"),
                         "score": ("final", "checkpoint"), "multiplicity": ("Holm over the course family", "none")}
"""How often a course claim's verdict replicates, a study of the protocol and not a test. The pool
of each variant is its phase-1 runs (seeds 0-24, on their own test states) and its phase-2 runs
on the seeds all four variants share (4000-4029, on theirs): both sets of test states are
samples of the same reset distribution, and each gives its runs one shared offset (a score's
standard error over its states, 0.12 to 0.26), so a claim about a level is judged on a mix of
two. A pool seed is one seed of all four variants, so pairs stay pairs (55 pool seeds). For each
size n, REPLICATION_DRAWS times, two disjoint sets of n pool seeds are drawn without replacement
(for n = 25, 50 of the 55), each decided as a study of its own under each of the 2 × 2 × 2
protocols: the share of pairs whose two verdicts agree (two inconclusive verdicts agree) is how
often two draws of the same study agree, per claim, protocol and size, beside the share of pairs
in which both decided and the share that decided opposite ways; each share has a Wilson
interval, which covers the draws' Monte-Carlo error only, since every draw comes from the same
55 seeds. Beside it, against each protocol's verdict on the whole pool: the share of single
draws that agree with it, that decide the opposite direction, and that are inconclusive (a draw
overlaps the pool it is compared with, which the disjoint pairs do not). The IQM is of the
per-seed values each claim's rule reads (a paired difference, a main effect), with a percentile
bootstrap of REPLICATION_IQM_RESAMPLES resamples in each draw (10,000 on the pool) giving each
direction's p-value (``analysis.robust.decide_iqm_family``, for every rule of the plan). "With
Holm": the claims of the course family adjusted together within each draw; "none": each at
ALPHA. The checkpoint protocol replaces the final score by the checkpoint score in every claim
that reads a score, so "similar" and "similar maximum" become one test, counted once ("more
erratic" reads the validation curve, the same under both). No other seeds join the pool."""

# ---------------------------------------------------------------------------------------------
# Changes after the plan landed

DEVIATIONS: tuple[Deviation, ...] = ()
"""Every change to :data:`PLAN_SOURCES` after the first recorded digest, with when and why, oldest
first; each adds a line to ``phase2_plan.sha256``."""


def source_paths() -> list[Path]:
    """The files of :data:`PLAN_SOURCES`."""
    return [PACKAGE / name for name in PLAN_SOURCES]


def specs_text() -> str:
    """Every run of :func:`specs` as canonical JSON: its group, seed and whole config."""
    return json.dumps([{"group": spec.group, "seed": spec.seed, "config": spec.config.to_dict()} for spec in specs()],
                      sort_keys=True)


def digest() -> str:
    """SHA-256 over :data:`PLAN_SOURCES` (each file's name and bytes, in order) and :func:`specs_text`."""
    hashed = hashlib.sha256()
    for name, path in zip(PLAN_SOURCES, source_paths()):
        hashed.update(name.encode())
        hashed.update(path.read_bytes())
    hashed.update(specs_text().encode())
    return hashed.hexdigest()


def recorded_digests() -> list[str]:
    """The digests of every version of the plan, oldest first (``phase2_plan.sha256``)."""
    lines = [line.split("#", 1)[0].strip() for line in DIGESTS.read_text().splitlines()]
    return [line.split()[0] for line in lines if line]
