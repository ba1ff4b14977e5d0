"""Each variant's stated expectation, read against its runs.

04_ablation states what to expect of a variant before its results (``narration.VARIANT_WHY``).
Here each expectation is a list of comparisons with another variant on a per-seed measure, and
each is read by the 95% interval of its paired difference (variant − other, over the seeds both
share): wholly on the predicted side, "as predicted"; wholly on the other, "the opposite"; else
"undecided". The rule was written with the expectations, before they were read; it is a reading,
not a test (no multiplicity correction): the tests are 06's and 07's.
"""

from __future__ import annotations

import numpy as np

from ..storage.study import Study
from . import numbers
from .ablation import group_collapse
from .phase2_plan import arm_fluctuation
from .statistics import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, t_interval

AS_PREDICTED, OPPOSITE, UNDECIDED = "as predicted", "the opposite", "undecided"

MEASURES = {
    "final": "final score (discounted return)",
    "spread": "σ of the final scores",
    "collapse": "share of seeds that collapse (percentage points)",
    "fluctuation": "fluctuation of the validation curve (discounted return)",
}
"""What each comparison measures per seed; the spread and the collapse share are of the seeds."""

PREDICTIONS = {
    "standard": [("spread", other, "lower") for other in ("no-target", "no-replay", "no-replay-no-target")]
    + [("collapse", other, "lower") for other in ("no-target", "no-replay", "no-replay-no-target")],
    "no-target": [("fluctuation", "standard", "higher"), ("final", "standard", "lower")],
    "no-replay": [("spread", "standard", "higher"), ("collapse", "standard", "higher"),
                  ("final", "standard", "lower")],
    "no-replay-no-target": [("final", other, "lower") for other in ("standard", "no-target", "no-replay")]
    + [("collapse", other, "higher") for other in ("standard", "no-target", "no-replay")],
}
"""Per variant, its expectation as (measure, the other variant, the predicted side of the variant's value)."""


def per_seed(study: Study, measure: str, variant: str) -> np.ndarray:
    """The per-seed values (S,) a measure compares, in the study's seed order."""
    if measure == "fluctuation":
        return arm_fluctuation(study, variant)
    if measure == "collapse":
        return np.asarray(group_collapse(study, variant)["collapsed"], dtype=np.float64)
    return study.scores(variant, "final")


def paired_values(study: Study, measure: str, variant: str, other: str) -> tuple[np.ndarray, np.ndarray]:
    """Both variants' per-seed values on the seeds they share, paired (S,) each."""
    shared = sorted(set(study.seeds(variant)) & set(study.seeds(other)))
    values = []
    for name in (variant, other):
        by_seed = dict(zip(study.seeds(name), per_seed(study, measure, name)))
        values.append(np.array([by_seed[seed] for seed in shared]))
    return values[0], values[1]


def difference_interval(measure: str, mine: np.ndarray, theirs: np.ndarray) -> tuple[float, float, float]:
    """The difference (mine − theirs) and its 95% interval: the t-interval of the paired differences,
    or for the spread a paired percentile bootstrap of σ(mine) − σ(theirs) (seeds resampled together)."""
    if measure != "spread":
        differences = mine - theirs
        return (float(differences.mean()), *t_interval(differences))
    seeds = np.random.default_rng(BOOTSTRAP_SEED).integers(0, len(mine), (BOOTSTRAP_RESAMPLES, len(mine)))
    draws = mine[seeds].std(1, ddof=1) - theirs[seeds].std(1, ddof=1)
    low, high = np.quantile(draws, [0.025, 0.975])
    return float(mine.std(ddof=1) - theirs.std(ddof=1)), float(low), float(high)


def reading(side: str, low: float, high: float) -> str:
    """The rule: an interval wholly on the predicted side, wholly on the other, or across 0."""
    if (low > 0 and side == "higher") or (high < 0 and side == "lower"):
        return AS_PREDICTED
    if (low > 0 and side == "lower") or (high < 0 and side == "higher"):
        return OPPOSITE
    return UNDECIDED


def prediction_rows(study: Study, variant: str) -> list[dict]:
    """Each comparison of the variant's expectation that the study can make: measure, other, side,
    the difference with its interval, and the reading."""
    rows = []
    for measure, other, side in PREDICTIONS[variant]:
        if other not in study.groups:
            continue
        difference, low, high = difference_interval(measure, *paired_values(study, measure, variant, other))
        rows.append({"measure": measure, "other": other, "side": side, "difference": difference, "low": low,
                     "high": high, "reading": reading(side, low, high)})
    return rows


def reading_counts(rows: list[dict]) -> dict[str, int]:
    """How many of ``prediction_rows``' comparisons came out as predicted, the opposite way and undecided."""
    return {word: sum(row["reading"] == word for row in rows) for word in (AS_PREDICTED, OPPOSITE, UNDECIDED)}


def prediction_table(study: Study, variant: str) -> str:
    """The expectation read against the runs, as Markdown: one row a comparison, then a count."""
    return prediction_markdown(prediction_rows(study, variant))


def prediction_markdown(rows: list[dict]) -> str:
    """``prediction_rows``' comparisons as a Markdown table, then their count by reading."""
    lines = ["| expected | difference (this − other), 95% interval | reading |", "|---|---|---|"]
    for row in rows:
        share = row["measure"] == "collapse"  # a share of seeds: in percentage points
        value = (numbers.signed(100 * row["difference"], 0) + " points" if share else numbers.signed(row["difference"]))
        interval = (f"[{numbers.signed(100 * row['low'], 0)}, {numbers.signed(100 * row['high'], 0)}]" if share
                    else f"[{numbers.signed(row['low'])}, {numbers.signed(row['high'])}]")
        lines.append(f"| {MEASURES[row['measure']]} {row['side']} than {row['other']}'s | {value} {interval} | "
                     f"{row['reading']} |")
    counts = reading_counts(rows)
    summary = (f"Of the {len(rows)} comparisons the expectation makes, {counts[AS_PREDICTED]} came out as predicted, "
               f"{counts[OPPOSITE]} the opposite way and {counts[UNDECIDED]} undecided (the interval spans 0).")
    return "\n".join(lines) + "\n\n" + summary
