"""The analysis plan: every test, family, margin, score, design, seed and level, fixed in code.

What the studies will be asked and how each answer is decided is written here before the
runs it decides are analysed, and printed in the report as a table with the commit at which
this file last changed (:func:`plan_commit`). Every change made after some data were seen is
listed in :data:`DEVIATIONS`, which the report prints as its "Deviations from the plan".

Conventions shared by every test:

- Each test has two directions ("holds" and "does not hold"; for an effect, "helps" and
  "hurts"), each a one-sided test at level :data:`ALPHA`; its p-value is the smaller of the two.
  With a 95% interval, a direction is taken exactly when the interval clears its boundary.
- Within a family, p-values are adjusted by Holm's procedure (``analysis.multiplicity``); a
  test is decided when its adjusted p-value is below :data:`ALPHA`, and is otherwise
  inconclusive, whatever its raw interval says.
- Design power is the chance of a decision at an effect named here, not at the estimate
  (``analysis.power``); it is taken at Bonferroni's level ALPHA/m, which is a lower bound
  on the power under Holm's procedure.
"""

from __future__ import annotations

import dataclasses
import functools
import subprocess
from pathlib import Path

ALPHA = 0.025
"""Each one-sided test's level; two-sided 95% intervals."""
MARGIN = 1.0
"""δ of the course report's equivalence claims ("roughly", "about", "similar"), in discounted
return: a twentieth of the largest possible return, 1/(1 − γ) = 20."""
ROBUSTNESS_MARGINS = (0.5, 1.0, 1.5)
SCORE = "final"
"""The score every test is decided on: the final weights' mean discounted return on the test states."""
ROBUSTNESS_SCORES = ("final", "best", "tail")
COLLAPSE_MARGIN = 1.0
"""Δ: a run collapses when its final test score is more than Δ below its checkpoint's (``analysis.collapse``)."""
TARGET_POWER = 0.8
"""The power the minimal detectable effect (MDE) is the effect for."""

ABLATION_SEEDS = 25
"""Seeds 0 to 24 of each of the four variants; seed k of every variant shares its random streams."""
FACTORIAL_GENERATORS = {"E": "ABC", "F": "BCD"}
"""The gap study's 2^(6−2) fraction, resolution IV (I = ABCE = BCDF = ADEF); the factors A to F
are ``agent.factors.FACTORS`` in order: Huber loss, double Q, Adam, clipping, learning rate, buffer."""
FACTORIAL_REPLICATES = 3
"""Runs per cell: 16 cells × 3 = 48 runs, 24 at each level of each factor."""
FACTORIAL_FIRST_SEED = 100
"""The factorial's seeds: run r of cell c has seed 100 + 16·r + c (100 to 147), seeds that no
pilot (0 to 5, 21 to 24), sweep (0 to 4) or ablation run (0 to 24) has used."""
CONFIRMATION_SEEDS = 8
CONFIRMATION_FIRST_SEED = 200
"""The confirmation runs' seeds: 200 to 207, fresh again."""
EXTENSION_FACTOR = 2
"""The extension (``reproduce --extend``, exploratory, declared after the data) trains its runs for
twice the study's episodes: the same seed's first half is the study's run, bit for bit."""
CONTINUED_COLLAPSED = {"standard": None, "no-target": None, "no-replay-no-target": 8}
"""Per variant, how many of its collapsed seeds are continued (None: all; the lowest seeds first),
each beside as many seeds of the same variant that did not collapse (the lowest again)."""
LONG_RUN_SEEDS = 8
LONG_RUN_FIRST_SEED = 300
"""The course's cell and the confirmed cell, each at twice the episodes on seeds 300 to 307, fresh."""
TARGET_SHARE = 0.95
"""The share of the optimum the confirmed configuration is asked to exceed."""
GAP_RESPONSES = ("final", "best", "collapse")
"""The factorial's responses: the final and checkpoint test scores, and the collapse indicator."""


@dataclasses.dataclass(frozen=True)
class Family:
    """A family of tests whose p-values Holm's procedure adjusts together."""

    name: str
    tests: tuple[str, ...]
    what: str
    method: str
    minimal_effect: str
    """The effect at which the design power is reported, in words."""


FAMILIES = (
    Family("course", ("StandardThirteen", "NoReplayEleven", "NoTargetTen", "NoTargetSimilar", "TargetErratic",
                      "ReplayOverTarget"),
           "the course report's six claims, on the 25-seed ablation",
           "95% Student-t interval of the per-seed mean; equivalence inside [x − δ, x + δ]",
           "none: the smallest margin each interval lies inside, or the MDE (a deviation)"),
    Family("course-worded", ("NoTargetSimilarMaximum", "TargetErraticEarly", "ReplayOverTargetMagnitude"),
           "three course claims measured as the course words them (a deviation): \"similar maximum\" on the "
           "checkpoint score, \"initially ... more erratic\" over the first half, \"matters more\" as |R| > |T|",
           "as course; the last by a paired percentile bootstrap over seeds (10,000 resamples)",
           "none, as course"),
    Family("gap-final", ("huber", "double", "adam", "clip", "lr", "buffer"),
           "main effect of each factor on the final test score",
           "mean at the + level minus mean at the − level; residual bootstrap within cells (10,000 resamples)",
           "an effect of 0.5"),
    Family("gap-best", ("huber", "double", "adam", "clip", "lr", "buffer"),
           "main effect of each factor on the checkpoint's test score",
           "as gap-final", "an effect of 0.5"),
    Family("gap-collapse", ("huber", "double", "adam", "clip", "lr", "buffer"),
           "main effect of each factor on the collapse rate",
           "difference of rates, Newcombe's interval, Fisher's exact test",
           "a rate 0.25 above the pilot's"),
    Family("confirmation", ("ReachesTarget",),
           "the predicted best configuration's share of the optimum exceeds 95%, on 8 fresh seeds",
           "95% Student-t interval of the per-seed share", "a true share of 97%"),
)
MINIMAL_EFFECTS = {"gap-final": 0.5, "gap-best": 0.5, "gap-collapse": 0.25, "confirmation": 0.02}
"""The effect each family's design power is computed at; the course families have none (their
claims report what the design could detect instead, ``analysis.claims.detectable_effect``)."""
COLLAPSE_ROBUSTNESS_MARGINS = (0.5, 1.0, 2.0)
"""The Δ at which the collapse rates are shown beside the plan's Δ = 1 (a robustness check, declared after the data)."""
FAMILY_OF_RESPONSE = {"final": "gap-final", "best": "gap-best", "collapse": "gap-collapse"}


def family(name: str) -> Family:
    for candidate in FAMILIES:
        if candidate.name == name:
            return candidate
    raise ValueError(f"unknown family {name!r}; the plan declares {', '.join(f.name for f in FAMILIES)}")


@dataclasses.dataclass(frozen=True)
class Deviation:
    """A change made after some data were seen."""

    what: str
    when: str
    why: str


DEVIATIONS = (
    Deviation("The equivalence rule changed from \"the interval meets [x − δ, x + δ]\" to \"lies inside it\".",
              "after the 10-seed pilot (commit a936d74) had been analysed",
              "\"meets\" lets a wide interval hold: it had judged no-replay's [4.01, 10.16] to be \"about 11\"."),
    Deviation("δ = 1 was fixed with the pilot's spread in view (about twice standard DQN's σ of 0.53 there).",
              "after the 10-seed pilot",
              "it is also a twentieth of the largest return; the robustness table shows δ = 0.5 and 1.5."),
    Deviation("The ablation's 25 seeds were sized by the pilot's observed power and the time budget; the "
              "pilot's σ for standard DQN (0.53) was a third of the 25-seed study's at 71e23bd (1.54), because "
              "runs collapse.",
              "before the 25-seed study", "the design power reported now uses the spread the study met."),
    Deviation("Holm's correction, design power (replacing observed power), the 2 × 2 effects and the collapse "
              "analysis with Δ = 1 were added.",
              "after the 25-seed ablation's unadjusted verdicts had been published",
              "a review found them missing; the unadjusted p-values are reported beside the adjusted ones."),
    Deviation("\"Replay matters more\" is read as the difference of the 2 × 2's main effects (replay − target).",
              "after the 25-seed ablation", "it is the same per-seed value as before, no-target − no-replay."),
    Deviation("The course claims' design power resamples this study's own centred per-seed values.",
              "after the 25-seed ablation",
              "the pilot's runs are seeds 0-9 of this study and understated the spread; the power is at "
              "effects the plan names, not at the estimates."),
    Deviation("The gap study's learning-rate and buffer levels were chosen in a 6-seed pilot (seeds 0-5) by "
              "validation score, and that pilot's test-state shares of five candidates were printed.",
              "before the factorial", "the factorial runs on fresh seeds, but on the same 1,000 test states."),
    Deviation("The one-at-a-time gap study (4 seeds per arm, seeds 21-24) became the factorial's pilot; its "
              "arms were dropped.",
              "after its results had been seen (every gain inconclusive, one collapsed standard run)",
              "it could not decide its questions; the factorial estimates every main effect from all 48 runs."),
    Deviation("The factorial's design power is computed from the ablation's 25 standard runs (its base "
              "configuration on other seeds), not from the 4-seed pilot.",
              "before the factorial was run", "four seeds per arm cannot describe a heavy-tailed spread."),
    Deviation("The full rebuild's time budget rose from 10 to 12 minutes.", "before the factorial was run",
              "to fit 48 factorial and 8 confirmation runs beside the ablation's 100."),
    Deviation("The plan's module was first committed after the factorial's first full run, and this entry was added "
              "then; nothing else in it changed between that run and the commit.",
              "after the factorial's and the confirmation's results had been seen",
              "the commit the report prints is therefore later than the plan's content."),
    Deviation("Every run was trained again once, with the CPU kernel's new arithmetic: the same plan, seeds and "
              "configs, new bits. The kernel is now written so that its bits do not depend on the CPU (explicit "
              "fused multiply-adds, no approximate reciprocal, no hardware flush of denormals; the same on "
              "every target tested); the earlier bits depended on whether the CPU had AVX-512. The factorial's design "
              "power is recomputed from the re-run's standard runs (σ 0.95 where the earlier runs had 1.54).",
              "after every result of the release at 71e23bd had been seen",
              "the report names each verdict that moved from that release."),
    Deviation("The course claims' design power was replaced by what the design could detect: the smallest "
              "margin each equivalence interval lies inside, and each one-sided claim's MDE in its own units. "
              "Power at a target above the ceiling (\"roughly 13\") and a return-scale effect (0.5) on the "
              "instability measure are no longer reported.",
              "after the re-run's results had been seen, on a review",
              "power at a named effect computed from the study's own spread only restates its interval's width."),
    Deviation("A second family, course-worded, tests three claims as the course words them: \"a similar "
              "maximum return\" on the checkpoint score, \"initially struggles ... more erratic\" over the first "
              "half of training, and \"replay matters more\" as |replay's effect| > |the target's|. The six "
              "declared tests stay as they were.",
              "after the re-run's results had been seen, on a review",
              "the declared scores did not match the course's words; a changed test is added beside, not swapped in."),
    Deviation("Robustness checks were added: the course claims on the interquartile mean with a percentile "
              "bootstrap; the factorial's main effects by least squares with the pooled within-cell t (32 df); "
              "the collapse rates at Δ = 0.5 and 2; the confirmation's prediction from the main-effects model and "
              "its share with the test states resampled jointly for the runs and the optimum.",
              "after the re-run's results had been seen, on a review",
              "collapsing runs make heavy tails, and the within-cell bootstrap has 2 degrees of freedom per cell."),
    Deviation("An extension, run by nox -s extend and reported when present: collapsed runs of standard, "
              "no-target and no-replay-no-target continued to twice the episodes beside as many that kept their "
              "policy, and the course's and the confirmed cell trained for twice the episodes on seeds 300 to 307. "
              "Exploratory: it describes, it decides nothing.",
              "after the re-run's results had been seen, on a review",
              "to ask whether collapsed runs come back, and whether the higher learning rate raises the asymptote."),
    Deviation("Every run records, at each evaluation, its greedy values (its largest Q-value at each validation "
              "state) and its weights' norm (every run trained again, to the same bits in every earlier record); with "
              "the TD loss and the shares of greedy and of training steps that spin, read off the returns, they are "
              "shown around each collapse. "
              "Exploratory: it describes, it decides nothing.",
              "after the re-run's and the extension's results had been seen, on a review",
              "to look for the mechanism of collapse rather than only its rate."),
    Deviation("\"More erratic\" is also estimated with replay only (no-target against standard, paired by "
              "seed, in each half), the comparison the course's words make. Exploratory: an interval, not a test.",
              "after the re-run's results had been seen, on a review",
              "because both declared tests average the target's effect over with and without replay."),
)


@dataclasses.dataclass(frozen=True)
class PlanPart:
    """When a part of the plan was first fixed in the repository, and what had been seen by then."""

    part: str
    commit: str
    """The earliest commit that holds it (``git log -S`` on its code)."""
    seen: str


HISTORY = (
    PlanPart("the course claims as tests with the 95% interval rule, δ = 1, 25 seeds per variant", "acaf071",
             "after the 10-seed pilot (deviations 1 to 3)"),
    PlanPart("the 95% target share of the optimum", "c088784",
             "with the first gap study's code; whether any of its runs had been seen is not recorded"),
    PlanPart("the factorial: factors, fraction, 3 runs a cell, seeds; the confirmation's 8 seeds", "a1796bf",
             "after a pilot chose two factors' levels and the one-at-a-time gap study's results (deviations 7, 8)"),
    PlanPart("the families, Holm's procedure, the effects of design power, Δ = 1 for collapse", "c905e63",
             "after the ablation's results and the factorial's first run (deviations 4, 11)"),
    PlanPart("the re-run with new bits, the course-worded family, the robustness checks, MDEs for power, "
             "the extension, the collapse diagnostics, \"more erratic\" with replay only",
             "this release", "after every result of the release at 71e23bd (deviations 12 to 18)"),
)
"""Each part of the plan with the earliest commit that fixed it: none was fixed before any of the
study's data had been seen, since the pilot came first; this says what had been seen by then."""


@dataclasses.dataclass(frozen=True)
class PreviousRelease:
    """The verdicts a release published, to say which moved when the same plan ran again."""

    commit: str
    machine: str
    confirmation_label: str
    """The configuration its confirmation trained: the cell its factorial predicted best."""
    verdicts: dict[str, str]
    """'claim:ID', 'gap:FACTOR:RESPONSE' (RESPONSE 'final', 'best' (the checkpoint's score) or 'collapse')
    and 'confirmation' → verdict."""


PREVIOUS_RELEASE = PreviousRelease(
    commit="71e23bd", machine="Intel Xeon with AVX-512 (the earlier kernel, whose bits depended on the CPU)",
    confirmation_label="Huber loss, double Q, Adam, clip at 10, lr 3e-4",
    verdicts={
        "claim:StandardThirteen": "does not hold", "claim:NoReplayEleven": "inconclusive",
        "claim:NoTargetTen": "inconclusive", "claim:NoTargetSimilar": "inconclusive",
        "claim:TargetErratic": "inconclusive", "claim:ReplayOverTarget": "holds",
        **{f"gap:{factor}:final": "helps" if factor == "lr" else "inconclusive"
           for factor in family("gap-final").tests},
        **{f"gap:{factor}:best": verdict for factor, verdict in (
            ("huber", "helps"), ("double", "inconclusive"), ("adam", "inconclusive"), ("clip", "inconclusive"),
            ("lr", "helps"), ("buffer", "hurts"))},
        **{f"gap:{factor}:collapse": "inconclusive" for factor in family("gap-collapse").tests},
        "confirmation": "inconclusive",
    })
"""The verdicts of the release at 71e23bd, as its README and report printed them."""


@functools.cache
def plan_commit() -> str | None:
    """The commit at which this file last changed, or None outside a git checkout or when the
    file has uncommitted changes (then the plan printed is not a committed one)."""
    here = Path(__file__)
    try:
        dirty = subprocess.run(["git", "status", "--porcelain", "--", here.name], cwd=here.parent,
                               capture_output=True, text=True, check=True).stdout.strip()
        commit = subprocess.run(["git", "log", "-1", "--format=%H", "--", here.name], cwd=here.parent,
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return None if dirty or not commit else commit


def plan_summary() -> dict:
    """``summary.json``'s ``plan``: the commit, the level, every family and its tests, the margins."""
    return {"commit": plan_commit(), "alpha": ALPHA, "margin": MARGIN, "collapse_margin": COLLAPSE_MARGIN,
            "score": SCORE, "target_power": TARGET_POWER, "target_share": TARGET_SHARE,
            "families": {f.name: {"tests": list(f.tests), "what": f.what, "method": f.method,
                                  "minimal_effect": MINIMAL_EFFECTS.get(f.name),
                                  "minimal_effect_text": f.minimal_effect, "correction": "Holm"}
                         for f in FAMILIES}}


def history() -> list[dict]:
    """``summary.json``'s ``plan_history``: {part, commit, seen} each."""
    return [dataclasses.asdict(part) for part in HISTORY]


def deviations() -> list[dict]:
    """``summary.json``'s ``deviations``: {what, when, why} each."""
    return [dataclasses.asdict(d) for d in DEVIATIONS]
