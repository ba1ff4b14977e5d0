"""Three declared robustness checks: the plan's questions asked with other estimators.

None of them decides anything the plan (``analysis.plan``) decides; each asks whether an
answer survives a different, reasonable choice of estimator:

- :func:`iqm_interval` / :func:`decide_iqm_family`: the course claims on the interquartile mean
  of the seeds, with a percentile bootstrap, instead of the mean with its t-interval: a
  collapsed seed or two cannot move it;
- :func:`pooled_t_effects`: the factorial's main effects with a normal-theory t-interval on the
  pooled within-cell (pure-error) variance, instead of the residual bootstrap within cells;
- :func:`replay_over_target_abs`: "replay matters more than the target network" read on the
  magnitudes of the two main effects. Exploratory, declared after the data were seen.

Every bootstrap here draws a (B, S) index matrix from a fixed seed, so it is vectorised and
the same on every rebuild.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

from .factorial import effect_estimates, one_sided_p_values, within_cell_residuals
from .multiplicity import holm
from .plan import ALPHA
from .statistics import BOOTSTRAP_SEED, interquartile_mean
from .verdicts import DOES_NOT_HOLD, HELPS, HOLDS, HURTS, INCONCLUSIVE, Equivalence, Exceeds, Rule, adjusted_verdict

ROBUST_RESAMPLES = 10_000
"""As the factorial's bootstrap (``analysis.factorial.EFFECT_RESAMPLES``): enough for p ≈ 1e-4."""


def _per_seed(name: str, values) -> np.ndarray:
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or len(values) < 2:
        raise ValueError(f"{name} must be a 1-D array of at least 2 per-seed values, got shape {values.shape}")
    return values


def _indices(seeds: int, resamples: int, seed: int) -> np.ndarray:
    """(resamples, seeds) seed indices drawn with replacement: one row per bootstrap resample."""
    return np.random.default_rng(seed).integers(0, seeds, (resamples, seeds))


def _interval(draws: np.ndarray, confidence: float) -> tuple[float, float]:
    low, high = np.quantile(draws, [(1 - confidence) / 2, (1 + confidence) / 2])
    return float(low), float(high)


def iqm_interval(values, *, null: float = 0.0, resamples: int = ROBUST_RESAMPLES, seed: int = BOOTSTRAP_SEED,
                 confidence: float = 0.95) -> dict:
    """The IQM of per-seed ``values`` (S,) with its percentile-bootstrap interval over seeds.

    The IQM is the mean of the middle 50% (``statistics.interquartile_mean``). The bootstrap is
    Agarwal et al.'s (2021) stratified bootstrap in its single-task case: the one stratum is the
    one task, so it resamples the S seeds with replacement (B = ``resamples`` rows of S).

    Returns {iqm, ci95: [low, high], p_above, p_below, draws (B,)}: ``p_above`` is the one-sided
    bootstrap p-value of 'the IQM exceeds ``null``', (1 + #draws ≤ null)/(B + 1), and ``p_below``
    that of 'it is below', as ``factorial.one_sided_p_values`` counts them.
    """
    values = _per_seed("values", values)
    draws = interquartile_mean(values[_indices(len(values), resamples, seed)], axis=1)
    p_above, p_below = one_sided_p_values(draws[:, None] - null)
    low, high = _interval(draws, confidence)
    return {"iqm": float(interquartile_mean(values)), "ci95": [low, high], "p_above": float(p_above[0]),
            "p_below": float(p_below[0]), "draws": draws}


def bootstrap_p_values(rule: Rule, draws: np.ndarray) -> tuple[float, float]:
    """(p of 'holds', p of 'does not hold') from resampled estimates (B,), the bootstrap twin of
    ``rule.p_values``: for an equivalence, the larger of the tests 'above x − δ' and 'below x + δ'
    (TOST), and the smaller of 'below x − δ' and 'above x + δ'; for Exceeds, 'above its upper
    boundary' and 'below its lower one'."""
    if isinstance(rule, Equivalence):
        bounds = np.array([rule.target - rule.margin, rule.target + rule.margin])
        above, below = one_sided_p_values(draws[:, None] - bounds)  # (2,) each: at the lower and upper bound
        return float(max(above[0], below[1])), float(min(below[0], above[1]))
    if isinstance(rule, Exceeds):  # above its upper boundary, or below its lower one
        above, below = one_sided_p_values(draws[:, None] - np.array([rule.above, rule.below]))
        return float(above[0]), float(below[1])
    above, below = one_sided_p_values(draws[:, None])
    return float(above[0]), float(below[0])


def decide_iqm_family(tests: Sequence[tuple[str, Rule, np.ndarray]], *, resamples: int = ROBUST_RESAMPLES,
                      seed: int = BOOTSTRAP_SEED) -> list[dict]:
    """Each (id, rule, per-seed values (S,)) decided on the IQM as one Holm family, by the plan's rule.

    The verdict follows from the 95% bootstrap interval as ``verdicts.decide`` follows from the
    t-interval, then from the Holm-adjusted min-direction p as ``verdicts.adjusted_verdict``.
    Every test resamples with the same seed: tests on the same seeds draw the same seeds
    (Holm's procedure holds whatever their dependence). Entries: {id, iqm, ci95, p_holds,
    p_does_not_hold, p, direction, verdict_unadjusted, p_holm, verdict, seeds}.
    """
    entries = []
    for test_id, rule, values in tests:
        result = iqm_interval(values, resamples=resamples, seed=seed)
        p_holds, p_not = bootstrap_p_values(rule, result["draws"])
        entries.append({"id": test_id, "iqm": result["iqm"], "ci95": result["ci95"], "p_holds": p_holds,
                        "p_does_not_hold": p_not, "p": min(p_holds, p_not), "seeds": len(values),
                        "direction": HOLDS if p_holds <= p_not else DOES_NOT_HOLD,
                        "verdict_unadjusted": rule.verdict(*result["ci95"])})
    for entry, p_holm in zip(entries, holm([e["p"] for e in entries]) if entries else []):
        entry.update(p_holm=float(p_holm), verdict=adjusted_verdict(entry, p_holm))
    return entries


def pooled_t_effects(levels, cell, responses, confidence: float = 0.95) -> list[dict]:
    """Main effects of a replicated two-level design with t-intervals on the pure-error variance.

    Args:
        levels: (N, K) ±1, each run's cell; balanced and orthogonal (levelsᵀ·levels = N·I).
        cell: (N,) int, each run's cell; at least 2 runs in every cell, all of one level row.
        responses: (N,) one response per run.

    The effect of factor k is mean(+) − mean(−) = 2β_k of the OLS fit of [1, levels]: with
    XᵀX = N·I, var(β̂) = s²/N, so se = 2s/√N. s² is the pooled within-cell variance
    Σ (y − cell mean)²/(N − C) on N − C degrees of freedom: the pure error, which does not
    assume the main-effects model is right (interactions would bias a residual-from-the-fit s²).

    Returns per factor, in column order: {estimate, se, ci95, df, p_helps (> 0), p_hurts (< 0), p}.
    """
    levels, cell = np.asarray(levels, dtype=np.float64), np.asarray(cell)
    y = np.asarray(responses, dtype=np.float64)
    if levels.ndim != 2 or cell.shape != (len(levels),) or y.shape != (len(levels),):
        raise ValueError(f"levels (N, K), cell (N,) and responses (N,) must agree, got {levels.shape}, "
                         f"{cell.shape} and {y.shape}")
    if not np.all(np.abs(levels) == 1):
        raise ValueError("levels must all be -1 or +1")
    n = len(y)
    if not np.array_equal(levels.T @ levels, n * np.eye(levels.shape[1])) or np.any(levels.sum(0)):
        raise ValueError("levels must be a balanced orthogonal design (levels.T @ levels = N·I)")
    if not np.issubdtype(cell.dtype, np.integer) or cell.min() < 0:
        raise ValueError("cell must hold non-negative integer cell indices")
    counts = np.bincount(cell)[np.unique(cell)]
    if np.any(counts < 2):
        raise ValueError(f"every cell needs at least 2 runs for a within-cell variance, got counts {counts}")
    if any(np.any(levels[cell == c] != levels[cell == c][0]) for c in np.unique(cell)):
        raise ValueError("the runs of a cell must share its levels")
    variance, df = pooled_variance(y, cell)
    se = 2 * np.sqrt(variance) / np.sqrt(n)
    estimates = effect_estimates(levels, y)
    half = stats.t.ppf((1 + confidence) / 2, df) * se
    if se > 0:
        p_helps, p_hurts = stats.t.sf(estimates / se, df), stats.t.sf(-estimates / se, df)
    else:  # no spread within any cell: a direction is certain when the effect points that way (verdicts._one_sided)
        p_helps, p_hurts = np.where(estimates > 0, 0.0, 1.0), np.where(estimates < 0, 0.0, 1.0)
    return [{"estimate": float(e), "se": float(se), "ci95": [float(e - half), float(e + half)], "df": int(df),
             "p_helps": float(ph), "p_hurts": float(pu), "p": float(min(ph, pu))}
            for e, ph, pu in zip(estimates, p_helps, p_hurts)]


def pooled_variance(responses, cell) -> tuple[float, int]:
    """The pure-error variance s² of runs grouped in cells, Σ (y − cell mean)²/(N − C), and its df."""
    y, cell = np.asarray(responses, dtype=np.float64), np.asarray(cell)
    means, _ = within_cell_residuals(y, cell)
    df = len(y) - len(np.unique(cell))
    if df < 1:
        raise ValueError("a pooled variance needs a cell with at least 2 runs")
    return float(np.sum((y - means) ** 2) / df), df


def main_effects_prediction(levels, cell, responses, at, n_new: int, confidence: float = 0.95) -> dict:
    """The main-effects model's prediction of the mean of ``n_new`` new runs at the cell ``at``
    (K,) ±1, which need not be one of the design's, with its prediction interval.

    ŷ = ȳ + Σ_k at_k·effect_k/2. For a balanced ±1 design var(ŷ) = s²(1 + K)/N, and a mean of
    n_new new runs adds s²/n_new: ŷ ± t(N − C)·s·√((1 + K)/N + 1/n_new), s² the pooled within-cell
    variance. It assumes the interactions (aliased, unmodelled) are zero at ``at`` and that the
    new cell's runs spread as the design's do. Returns {prediction, ci95, se, df}."""
    levels, at = np.asarray(levels, dtype=np.float64), np.asarray(at, dtype=np.float64)
    y = np.asarray(responses, dtype=np.float64)
    if at.shape != (levels.shape[1],) or not np.all(np.abs(at) == 1):
        raise ValueError(f"at must be ({levels.shape[1]},) of ±1, got {at}")
    if n_new < 1:
        raise ValueError(f"n_new must be at least 1, got {n_new}")
    variance, df = pooled_variance(y, cell)
    prediction = float(y.mean() + at @ effect_estimates(levels, y) / 2)
    se = float(np.sqrt(variance * ((1 + len(at)) / len(y) + 1 / n_new)))
    half = float(stats.t.ppf((1 + confidence) / 2, df)) * se
    return {"prediction": prediction, "ci95": [prediction - half, prediction + half], "se": se, "df": df}


def joint_share_interval(per_state, ceiling_per_state, *, target: float, resamples: int = ROBUST_RESAMPLES,
                         seed: int = BOOTSTRAP_SEED, confidence: float = 0.95) -> dict:
    """The share of the optimum mean(runs' returns)/mean(optimum's returns) with a bootstrap that
    resamples the seeds and, jointly for the runs and the optimum, the test states they share.

    Args:
        per_state: (S, T) each run's return from each test state.
        ceiling_per_state: (T,) the optimal controller's return from the same states.
        target: the share a one-sided p-value is computed against ('the share exceeds target').

    The optimum and the runs are played from the same states, so their errors correlate: resampling
    the states jointly keeps that, where treating the denominator as independent would not. Each
    draw takes multinomial counts over the T states (one row of weights for runs and optimum alike)
    and S seeds with replacement. Returns {share, ci95, p_above (one-sided, (k + 1)/(B + 1))}.
    """
    runs = np.asarray(per_state, dtype=np.float64)
    ceiling = np.asarray(ceiling_per_state, dtype=np.float64)
    if runs.ndim != 2 or ceiling.shape != (runs.shape[1],) or len(runs) < 2:
        raise ValueError(f"per_state must be (S ≥ 2, T) and ceiling_per_state (T,), got {runs.shape} and "
                         f"{ceiling.shape}")
    n_seeds, n_states = runs.shape
    rng = np.random.default_rng(seed)
    weights = rng.multinomial(n_states, np.full(n_states, 1 / n_states), size=resamples) / n_states  # (B, T)
    run_means, ceilings = runs @ weights.T, weights @ ceiling  # (S, B), (B,)
    seeds = rng.integers(0, n_seeds, size=(resamples, n_seeds))  # (B, S)
    draws = run_means[seeds, np.arange(resamples)[:, None]].mean(1) / ceilings  # (B,)
    share = float(runs.mean() / ceiling.mean())
    return {"share": share, "ci95": list(_interval(draws, confidence)),
            "p_above": float((np.sum(draws <= target) + 1) / (resamples + 1))}


def pooled_t_verdicts(effects: list[dict], alpha: float = ALPHA) -> list[dict]:
    """The entries of :func:`pooled_t_effects` (a score, higher better) as one Holm family, as
    ``gap_study.main_effects`` decides them: the direction of the smaller p, decided when its Holm-adjusted
    p is below ``alpha``. Adds {p_holm, verdict, verdict_unadjusted}: 'helps', 'hurts', 'inconclusive'."""
    def verdict(entry: dict, p: float) -> str:
        return INCONCLUSIVE if not p < alpha else HELPS if entry["p_helps"] <= entry["p_hurts"] else HURTS
    return [{**e, "p_holm": float(p), "verdict": verdict(e, p), "verdict_unadjusted": verdict(e, e["p"])}
            for e, p in zip(effects, holm([e["p"] for e in effects]))]


def replay_over_target_abs(standard, no_target, no_replay, no_replay_no_target, *,
                           resamples: int = ROBUST_RESAMPLES, seed: int = BOOTSTRAP_SEED,
                           confidence: float = 0.95) -> dict:
    """|E R| − |E T| of the 2 × 2 ablation, with a paired percentile bootstrap over seeds.

    Args: the four variants' per-seed scores (S,) each, seed-aligned (seed k shares its streams).

    Per seed, replay's main effect R = ((standard + no_target) − (no_replay + neither))/2 and the
    target network's T = ((standard + no_replay) − (no_target + neither))/2. The plan's
    ReplayOverTarget tests E(R − T) > 0; this reads "matters more" as |E R| > |E T|, which
    differs when T < 0 (removing the target helps): then R − T exceeds |R| − |T|. Exploratory,
    declared after the data were seen; |·| is not smooth at 0, so near T = 0 the bootstrap of
    |mean T| is biased upwards and the interval is approximate. Resampling seed indices
    jointly for the four arms keeps their pairing.

    Returns {statistic, ci95, p_greater (> 0), p_less (< 0), replay, target, difference
    (mean R − T, the plan's), seeds}.
    """
    names = ("standard", "no_target", "no_replay", "no_replay_no_target")
    s, nt, nr, nn = arms = [_per_seed(name, v) for name, v in zip(names, (standard, no_target, no_replay,
                                                                          no_replay_no_target))]
    if len({len(arm) for arm in arms}) != 1:
        raise ValueError(f"the four arms must be seed-aligned, of one length (S,), got {[len(a) for a in arms]}")
    replay, target = ((s + nt) - (nr + nn)) / 2, ((s + nr) - (nt + nn)) / 2
    index = _indices(len(s), resamples, seed)
    draws = np.abs(replay[index].mean(1)) - np.abs(target[index].mean(1))  # (B,): one index row for both
    p_greater, p_less = one_sided_p_values(draws[:, None])
    return {"statistic": float(abs(replay.mean()) - abs(target.mean())), "ci95": list(_interval(draws, confidence)),
            "p_greater": float(p_greater[0]), "p_less": float(p_less[0]), "replay": float(replay.mean()),
            "target": float(target.mean()), "difference": float((replay - target).mean()), "seeds": len(s)}
