"""How often a verdict replicates: the replication study that phase 2's plan fixes in prose
(``phase2_plan.REPLICATION_*``), a study of the protocol and not a test.

The pool holds the four variants' runs on the seeds all four share: phase 1's and phase 2's
(55 seeds in the full build). For each size n, REPLICATION_DRAWS times, two disjoint sets of n
pool seeds are drawn without replacement. Each set is decided as a study of its own under each
of the 2 × 2 × 2 protocols:

- the estimator: the mean with its t-interval, or the IQM with its percentile bootstrap;
- the score: the final or the checkpoint score;
- the multiplicity: Holm over the course family, or each test at α.

Two figures come from this, with Wilson intervals that cover only the draws' Monte-Carlo error,
since every draw comes from the same pool:

- how often the two sets' verdicts agree (two inconclusive verdicts agree), beside how often both
  decided and how often they decided opposite ways;
- how often a single set agrees with the protocol's verdict on the whole pool.

Per-seed values are computed once on the pool, and a draw selects seeds from them, so paired
values stay paired.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
from scipy import stats

from ..storage.study import Study
from . import phase2_plan as plan
from .collapse import wilson_interval
from .multiplicity import holm
from .statistics import BOOTSTRAP_SEED
from .verdicts import DOES_NOT_HOLD, HOLDS, INCONCLUSIVE, Equivalence, Exceeds, Rule, adjusted_verdict

ESTIMATORS = ("t", "iqm")
SCORES = ("final", "checkpoint")
MULTIPLICITY = ("holm", "none")
PROTOCOLS = tuple(itertools.product(ESTIMATORS, SCORES, MULTIPLICITY))
"""Every protocol (estimator, score, multiplicity), in the order of REPLICATION_PROTOCOLS."""
POOL_IQM_RESAMPLES = 10_000
"""The IQM's bootstrap resamples on the whole pool (REPLICATION_IQM_RESAMPLES in each draw)."""

CHECKPOINT_VALUES = {
    "StandardThirteen": lambda study: plan.MEASURES["checkpoint"](study, "standard"),
    "NoReplayEleven": lambda study: plan.MEASURES["checkpoint"](study, "no-replay"),
    "NoTargetTen": lambda study: plan.MEASURES["checkpoint"](study, "no-target"),
    "NoTargetSimilar": lambda study: plan.paired(study, "no-target", "standard", "checkpoint"),
    "ReplayCritical": lambda study: plan.main_effect(study, "replay", "checkpoint"),
    "TargetNoImpact": lambda study: plan.main_effect(study, "target", "checkpoint"),
}
"""The course claims that read a score, read on the checkpoint score. "Similar" on the final score
then becomes NoTargetSimilarMaximum's test, so that one is counted once, as NoTargetSimilar, and
"more erratic", which reads the validation curve, is the same under both scores."""


def pool(phase1: Study, phase2: Study) -> Study:
    """The four variants' runs on the seeds all four share in each phase, phase 1's seeds first."""
    results = []
    for source in (phase1, phase2):
        shared = set.intersection(*(set(source.seeds(arm)) for arm in plan.ARMS_2X2))
        for arm in plan.ARMS_2X2:
            results += sorted((run for run in source.runs[arm] if run.spec.seed in shared),
                              key=lambda run: run.spec.seed)
    return Study.from_results(results)


def claims(study: Study, score: str) -> list[tuple[str, Rule, np.ndarray]]:
    """The course family's tests under one score: (id, rule, per-seed values (S,)), in the plan's order."""
    chosen = []
    for test in plan.family_tests("course"):
        if score == "checkpoint" and test.id == "NoTargetSimilarMaximum":
            continue  # the same test as NoTargetSimilar on the checkpoint score
        values = CHECKPOINT_VALUES[test.id](study) if score == "checkpoint" and test.id in CHECKPOINT_VALUES \
            else test.values(study)
        chosen.append((test.id, test.rule, np.asarray(values, dtype=np.float64)))
    return chosen


def _one_sided(distance: np.ndarray, se: np.ndarray, n: int) -> np.ndarray:
    """``verdicts._one_sided`` on arrays: the t-test's p of 'the mean exceeds its boundary by
    ``distance``' (D,), 0 or 1 where the spread is 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        p = stats.t.sf(distance / se, n - 1)
    return np.where(se == 0, np.where(distance > 0, 0.0, 1.0), p)


def rule_p_values(rule: Rule, above, below) -> tuple[np.ndarray, np.ndarray]:
    """(p of 'holds', p of 'does not hold') of ``rule`` from the p-values of 'above a bound' and
    'below a bound' (``above(bound)``, ``below(bound)``), as ``verdicts``' rules combine them:
    TOST for an equivalence, each boundary for Exceeds, 0 for Greater."""
    if isinstance(rule, Equivalence):
        lower, upper = rule.target - rule.margin, rule.target + rule.margin
        return np.maximum(above(lower), below(upper)), np.minimum(below(lower), above(upper))
    if isinstance(rule, Exceeds):
        return above(rule.above), below(rule.below)
    return above(0.0), below(0.0)


def decisions(rule: Rule, lows: np.ndarray, highs: np.ndarray, p_holds: np.ndarray, p_not: np.ndarray
              ) -> list[dict]:
    """Each set's interval verdict, smaller p and the direction it points to."""
    return [{"verdict_unadjusted": rule.verdict(float(low), float(high)), "p": float(min(a, b)),
             "direction": HOLDS if a <= b else DOES_NOT_HOLD} for low, high, a, b in zip(lows, highs, p_holds, p_not)]


def t_decisions(rule: Rule, sets: np.ndarray) -> list[dict]:
    """The t-interval's verdict, p and direction on each set of per-seed values (D, n):
    ``verdicts.decide``'s fields, without its stability resampling, all sets at once."""
    n = sets.shape[1]
    mean, se = sets.mean(axis=1), sets.std(axis=1, ddof=1) / math.sqrt(n)
    half = stats.t.ppf(1 - plan.ALPHA, n - 1) * se
    p_holds, p_not = rule_p_values(rule, lambda bound: _one_sided(mean - bound, se, n),
                                   lambda bound: _one_sided(bound - mean, se, n))
    return decisions(rule, mean - half, mean + half, p_holds, p_not)


COUNT_BLOCK = 1 << 20
"""Elements of (sets, seeds, resamples) that ``iqm_draws`` holds at once: a block stays in cache."""


@functools.cache
def resample_counts(n: int, resamples: int, seed: int) -> np.ndarray:
    """How often each of n seeds appears in each of ``robust.iqm_interval``'s resamples (n, resamples),
    as small integers (they are at most n)."""
    counts = np.zeros((resamples, n), dtype=np.int8 if n < 128 else np.int32)
    np.add.at(counts, (np.arange(resamples)[:, None], np.random.default_rng(seed).integers(0, n, (resamples, n))), 1)
    return np.ascontiguousarray(counts.T)


def iqm_draws(sets: np.ndarray, resamples: int, seed: int = BOOTSTRAP_SEED) -> np.ndarray:
    """The bootstrap IQMs of many sets of per-seed values at once: sets (D, n) → (D, resamples),
    each row what ``robust.iqm_interval`` resamples for that set (the same resampled seeds).

    A resample is the set's values with counts; sorted, it keeps the middle positions [lo, hi) that
    ``scipy.stats.trim_mean`` keeps, so each sorted value weighs the overlap of its run of
    positions with them: no resample is sorted, and the result equals trim_mean's to rounding.
    The weights are integers, computed in blocks of sets (COUNT_BLOCK) in the counts' own type."""
    sets = np.asarray(sets, dtype=np.float64)
    n = sets.shape[1]
    counts = resample_counts(n, resamples, seed)  # (n, resamples)
    lo = int(0.25 * n)
    hi = n - lo
    order = np.argsort(sets, axis=1, kind="stable")  # (D, n)
    ordered = np.take_along_axis(sets, order, axis=1)
    result = np.empty((len(sets), resamples))
    rows = max(1, COUNT_BLOCK // (n * resamples))
    for start in range(0, len(sets), rows):
        block = slice(start, start + rows)
        sorted_counts = counts[order[block]]  # (d, n, resamples): counts in each set's sorted order
        ends = sorted_counts.copy()  # their running sums over the sorted positions: a loop over n is
        for position in range(1, n):  # many times faster than np.cumsum along a middle axis
            np.add(ends[:, position], ends[:, position - 1], out=ends[:, position])
        weights = np.minimum(ends, hi) - np.maximum(ends - sorted_counts, lo)
        np.maximum(weights, 0, out=weights)
        result[block] = np.einsum("drn,dn->dr", weights.transpose(0, 2, 1).astype(np.float64), ordered[block])
    return result / (hi - lo)


def _above(draws: np.ndarray, bound: float) -> np.ndarray:
    """``factorial.one_sided_p_values``' p of 'above ``bound``' for each row of draws (D, B)."""
    return (1 + (draws - bound <= 0).sum(1)) / (draws.shape[1] + 1)


def _below(draws: np.ndarray, bound: float) -> np.ndarray:
    return (1 + (draws - bound >= 0).sum(1)) / (draws.shape[1] + 1)


def iqm_decisions(rule: Rule, draws: np.ndarray) -> list[dict]:
    """The same from each set's bootstrap IQMs (D, B): the percentile interval's verdict and
    ``robust.bootstrap_p_values``' p and direction, all sets at once."""
    lows, highs = np.quantile(draws, [plan.ALPHA, 1 - plan.ALPHA], axis=1)
    p_holds, p_not = rule_p_values(rule, lambda bound: _above(draws, bound), lambda bound: _below(draws, bound))
    return decisions(rule, lows, highs, p_holds, p_not)


def verdicts(tests: list[tuple[str, Rule, np.ndarray]], sets: np.ndarray, estimator: str,
             resamples: int) -> list[dict[str, dict[str, str]]]:
    """Each test decided on each set of seeds (D, n) (indices into the pool), under both
    multiplicities: per set, {multiplicity: {id: verdict}}."""
    decided = []  # per test, per set
    for _, rule, values in tests:
        chosen = values[sets]  # (D, n)
        if estimator == "t":
            decided.append(t_decisions(rule, chosen))
        else:
            decided.append(iqm_decisions(rule, iqm_draws(chosen, resamples)))
    result = []
    for per_set in zip(*decided):
        adjusted = holm([entry["p"] for entry in per_set])
        result.append({"holm": {test[0]: adjusted_verdict(entry, p, plan.ALPHA)
                                for test, entry, p in zip(tests, per_set, adjusted)},
                       "none": {test[0]: adjusted_verdict(entry, entry["p"], plan.ALPHA)
                                for test, entry in zip(tests, per_set)}})
    return result


def share(count: int, total: int) -> dict:
    """A share with its 95% Wilson interval."""
    low, high = wilson_interval(count, total)
    return {"share": count / total, "ci95": [low, high], "count": count, "of": total}


def replication(phase1: Study, phase2: Study, *, sizes=plan.REPLICATION_SIZES, draws: int = plan.REPLICATION_DRAWS,
                seed: int = plan.REPLICATION_SEED, resamples: int = plan.REPLICATION_IQM_RESAMPLES,
                pool_resamples: int = POOL_IQM_RESAMPLES) -> dict:
    """summary.json's ``replication``: the pool, each protocol's verdicts on it and on each phase's
    seeds alone (``phases``: the two draws the study made, decided by the same code), and per size,
    protocol and claim the agreement of disjoint pairs of draws and of single draws with the pool.
    A size whose pair of draws needs more seeds than the pool holds is listed as skipped."""
    pooled = pool(phase1, phase2)
    n_pool = len(pooled.seeds(plan.ARMS_2X2[0]))
    tests = {score: claims(pooled, score) for score in SCORES}
    reference = {}
    whole = np.arange(n_pool)[None]
    for estimator, score in itertools.product(ESTIMATORS, SCORES):
        for multiplicity, decided in verdicts(tests[score], whole, estimator, pool_resamples)[0].items():
            reference[f"{estimator}/{score}/{multiplicity}"] = decided
    n_first = len(set.intersection(*(set(phase1.seeds(arm)) for arm in plan.ARMS_2X2)))
    phases = {}  # each phase's own seeds as one set: the study's draws beside each other
    for name, chosen in (("phase 1", np.arange(n_first)), ("phase 2", np.arange(n_first, n_pool))):
        phases[name] = {}
        for estimator, score in itertools.product(ESTIMATORS, SCORES):
            for multiplicity, decided in verdicts(tests[score], chosen[None], estimator, pool_resamples)[0].items():
                phases[name][f"{estimator}/{score}/{multiplicity}"] = decided
    rng = np.random.default_rng(seed)
    rows, skipped = [], [size for size in sizes if 2 * size > n_pool]
    for size in (size for size in sizes if 2 * size <= n_pool):
        drawn = np.stack([rng.permutation(n_pool)[:2 * size] for _ in range(draws)])  # (draws, 2n): two disjoint sets
        outcome = {}  # protocol → [(verdicts of the first set, of the second)]
        for estimator, score in itertools.product(ESTIMATORS, SCORES):
            first_sets = verdicts(tests[score], drawn[:, :size], estimator, resamples)
            second_sets = verdicts(tests[score], drawn[:, size:], estimator, resamples)
            for multiplicity in MULTIPLICITY:
                outcome[f"{estimator}/{score}/{multiplicity}"] = [(a[multiplicity], b[multiplicity])
                                                                   for a, b in zip(first_sets, second_sets)]
        for protocol, pairs in outcome.items():
            for test_id, pool_verdict in reference[protocol].items():
                first = [a[test_id] for a, _ in pairs]
                second = [b[test_id] for _, b in pairs]
                singles = first + second
                decided = [a != INCONCLUSIVE and b != INCONCLUSIVE for a, b in zip(first, second)]
                rows.append({
                    "size": size, "protocol": protocol, "claim": test_id, "pool_verdict": pool_verdict,
                    "pairs_agree": share(sum(a == b for a, b in zip(first, second)), draws),
                    "pairs_both_decided": share(sum(decided), draws),
                    "pairs_opposite": share(sum(d and a != b for d, a, b in zip(decided, first, second)), draws),
                    "single_agrees_with_pool": share(sum(v == pool_verdict for v in singles), len(singles)),
                    "single_opposite_to_pool": share(sum(v != pool_verdict and INCONCLUSIVE not in (v, pool_verdict)
                                                         for v in singles), len(singles)),
                    "single_inconclusive": share(sum(v == INCONCLUSIVE for v in singles), len(singles))})
    return {"pool_seeds": n_pool, "sizes": [size for size in sizes if size not in skipped], "skipped_sizes": skipped,
            "draws": draws, "seed": seed, "iqm_resamples": resamples, "pool_iqm_resamples": pool_resamples,
            "protocols": [f"{e}/{s}/{m}" for e, s, m in PROTOCOLS], "reference": reference,
            "phase_seeds": {"phase 1": n_first, "phase 2": n_pool - n_first}, "phases": phases, "rows": rows}
