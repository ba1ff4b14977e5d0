"""The gap study's analysis: a 2^(6−2) factorial over six choices, then a confirmation.

The design (``analysis.plan``): six two-level factors (``agent.factors.FACTORS``), the
resolution-IV fraction of generators E = ABC and F = BCD in 16 cells, 3 runs per cell on
fresh seeds, so that every main effect is estimated from all 48 runs (24 at each level) and
is aliased only with three-factor interactions. Two-factor interactions are aliased in
pairs and triples (:meth:`~pendulum_dqn.analysis.factorial.Design.two_factor_chains`); they
are reported as exploratory estimates, not tested.

Three responses: the final test score, the checkpoint's test score, and the collapse
indicator (``analysis.collapse``). Each response's six main effects form one family of the
plan, adjusted by Holm's procedure:

- scores: effect = mean at "+" − mean at "−", 95% interval and one-sided p-values from a
  residual bootstrap within cells (``analysis.factorial``);
- collapse: the difference of the two levels' collapse rates, Newcombe's hybrid score
  interval (method 10 of Newcombe 1998, from Wilson intervals) and Fisher's exact test,
  because a rate near 0 leaves a bootstrap within cells of three runs nothing to resample.

A factor *helps* when its adjusted p-value is below α and its effect points the right way
(a higher score, a lower collapse rate), *hurts* when it points the other, and is otherwise
inconclusive. The configuration the analysis predicts best sets each factor to the level
its main effect on the final score favours; it is confirmed on fresh seeds by the plan's
"reaches 95%" test on its share of the optimum.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import stats

from ..agent.factors import CONFIRMATION_GROUP, FACTORS, cell_group, cell_label
from ..storage.study import Study
from .ablation import group_collapse
from .collapse import collapse_summary, collapsed, wilson_interval
from .factorial import (
    Design,
    effect_estimates,
    one_sided_p_values,
    percentile_intervals,
    within_cell_resamples,
    within_cell_residuals,
)
from .multiplicity import holm
from .plan import (
    ALPHA,
    COLLAPSE_MARGIN,
    FACTORIAL_GENERATORS,
    FAMILY_OF_RESPONSE,
    GAP_RESPONSES,
    MINIMAL_EFFECTS,
    TARGET_POWER,
    TARGET_SHARE,
)
from .power import collapse_effect_power, factorial_effect_power, fisher_p_values, greater_power
from .robust import joint_share_interval, main_effects_prediction, pooled_t_effects, pooled_t_verdicts
from .verdicts import HELPS, HURTS, INCONCLUSIVE, Greater, adjusted_verdict, decide


def gap_design() -> Design:
    """The plan's 2^(6−2) fraction over :data:`~pendulum_dqn.agent.factors.FACTORS`."""
    return Design.regular(len(FACTORS), FACTORIAL_GENERATORS)


@dataclasses.dataclass(frozen=True)
class FactorialRuns:
    """The factorial's runs as arrays: N runs, K factors."""

    levels: np.ndarray
    """(N, K) ±1: each run's cell."""
    cell: np.ndarray
    """(N,) each run's cell index into the design's cells."""
    seeds: np.ndarray
    """(N,)"""
    final: np.ndarray
    """(N,) final test score."""
    best: np.ndarray
    """(N,) the checkpoint's test score."""
    curves: np.ndarray
    """(N, V) validation scores."""
    episodes: np.ndarray
    """(V,)"""

    @property
    def collapse(self) -> np.ndarray:
        """(N,) 1.0 where the run collapsed, else 0.0."""
        return collapsed(self.final, self.best, COLLAPSE_MARGIN).astype(np.float64)

    def response(self, name: str) -> np.ndarray:
        return self.collapse if name == "collapse" else getattr(self, name)


def factorial_runs(study: Study, design: Design | None = None) -> FactorialRuns:
    """The runs of every cell of ``design`` (default: the plan's) from ``study``, checked: each cell
    holds as many runs as every other, and each run's config sets the factors as its cell says."""
    design = design or gap_design()
    rows = []
    for levels in design.cells:
        group = cell_group(levels)
        runs = study.runs.get(group, [])
        for run in runs:
            for factor, level in zip(FACTORS, levels):
                if getattr(run.spec.config, factor.field) != (factor.high if level > 0 else factor.low):
                    raise ValueError(f"{group} seed {run.spec.seed} has {factor.field} = "
                                     f"{getattr(run.spec.config, factor.field)!r}, not its cell's level")
        rows.append(runs)
    counts = {len(runs) for runs in rows}
    if len(counts) != 1 or 0 in counts:
        raise ValueError(f"a factorial needs the same number of runs (at least one) in every cell, got "
                         f"{[len(runs) for runs in rows]}")
    runs = [run for cell_runs in rows for run in cell_runs]
    cell = np.repeat(np.arange(len(design.cells)), counts.pop())
    scores = {score: np.concatenate([Study.from_results(r).scores(r[0].spec.group, score) for r in rows])
              for score in ("final", "best")}
    return FactorialRuns(levels=design.cells[cell].astype(np.int8), cell=cell,
                         seeds=np.array([run.spec.seed for run in runs]), final=scores["final"], best=scores["best"],
                         curves=np.stack([run.eval_discounted_return.mean(-1) for run in runs]),
                         episodes=runs[0].eval_episodes)


def newcombe_interval(x_high: int, n_high: int, x_low: int, n_low: int) -> tuple[float, float]:
    """Newcombe's hybrid score interval of rate(+) − rate(−) from the two Wilson intervals."""
    p1, p2 = x_high / n_high, x_low / n_low
    l1, u1 = wilson_interval(x_high, n_high)
    l2, u2 = wilson_interval(x_low, n_low)
    difference = p1 - p2
    return (difference - float(np.hypot(p1 - l1, u2 - p2)), difference + float(np.hypot(u1 - p1, p2 - l2)))


def _verdict(direction_positive: bool, decided: bool, response: str) -> str:
    if not decided:
        return INCONCLUSIVE
    better = direction_positive if response != "collapse" else not direction_positive
    return HELPS if better else HURTS


def main_effects(runs: FactorialRuns, response: str) -> list[dict]:
    """The six main effects on ``response`` as one Holm family: [{factor, score, estimate, ci95,
    p, p_holm, verdict}], in the order of FACTORS."""
    y = runs.response(response)
    estimates = effect_estimates(runs.levels, y)
    if response == "collapse":
        high = runs.levels > 0
        counts = [(int(y[high[:, k]].sum()), int(high[:, k].sum()), int(y[~high[:, k]].sum()), int((~high[:, k]).sum()))
                  for k in range(len(FACTORS))]
        tables = [fisher_p_values(n_high, n_low) for _, n_high, _, n_low in counts]
        p_positive = np.array([greater[x, z] for (greater, _), (x, _, z, _) in zip(tables, counts)])
        p_negative = np.array([less[x, z] for (_, less), (x, _, z, _) in zip(tables, counts)])
        intervals = np.array([newcombe_interval(*count) for count in counts])
    else:
        draws = effect_estimates(runs.levels, within_cell_resamples(y, runs.cell))
        p_positive, p_negative = one_sided_p_values(draws)
        intervals = percentile_intervals(draws)
    p = np.minimum(p_positive, p_negative)
    entries = []
    for k, (factor, p_holm) in enumerate(zip(FACTORS, holm(p))):
        positive = bool(p_positive[k] <= p_negative[k])
        entries.append({"factor": factor.name, "label": factor.label, "score": response,
                        "family": FAMILY_OF_RESPONSE[response], "estimate": float(estimates[k]),
                        "ci95": [float(v) for v in intervals[k]], "p": float(p[k]), "p_holm": float(p_holm),
                        "verdict": _verdict(positive, p_holm < ALPHA, response),
                        "verdict_unadjusted": _verdict(positive, p[k] < ALPHA, response)})
    return entries


def interactions(runs: FactorialRuns, design: Design, response: str = "final") -> list[dict]:
    """Exploratory: each two-factor alias chain's contrast on ``response`` with its bootstrap
    interval, untested. [{chain: ['AB', 'CE'], names, estimate, ci95}]"""
    chains = design.two_factor_chains()
    columns = np.stack([design.column(chain[0])[runs.cell] for chain in chains], axis=1)
    y = runs.response(response)
    estimates = effect_estimates(columns, y)
    intervals = percentile_intervals(effect_estimates(columns, within_cell_resamples(y, runs.cell)))
    names = dict(zip(design.names, (factor.name for factor in FACTORS)))
    return [{"chain": chain, "names": [" × ".join(names[letter] for letter in effect) for effect in chain],
             "score": response, "estimate": float(estimate), "ci95": [float(v) for v in interval]}
            for chain, estimate, interval in zip(chains, estimates, intervals)]


def predicted_best(runs: FactorialRuns) -> np.ndarray:
    """The cell the main-effects model predicts best on the final score: each factor at the level
    its main effect favours (a tie keeps the course's level); (K,) ±1."""
    effects = effect_estimates(runs.levels, runs.final)
    return np.where(effects > 0, 1, -1).astype(np.int8)


def design_entry(design: Design, runs: FactorialRuns) -> dict:
    """``gap.design``: the factors, cells, generators, defining relation, resolution and aliases."""
    letters = design.names
    per_cell = len(runs.cell) // len(design.cells)
    return {"factors": [{"letter": letter, "name": f.name, "field": f.field, "low": f.low, "high": f.high,
                         "label": f.label} for letter, f in zip(letters, FACTORS)],
            "cells": [{"levels": [int(v) for v in levels], "group": cell_group(levels), "label": cell_label(levels),
                       "seeds": [int(s) for s in runs.seeds[runs.cell == c]]} for c, levels in enumerate(design.cells)],
            "generators": design.generators, "defining_relation": design.defining_relation(),
            "resolution": design.resolution(),
            "aliases": {"main": {letter: [a for a in design.aliases(letter) if len(a) <= 3] for letter in letters},
                        "two_factor_chains": design.two_factor_chains()},
            "seeds_per_cell": per_cell, "runs": len(runs.cell)}


def design_power(runs: FactorialRuns, pilot: Study) -> dict:
    """Per response: the power of each main-effect test at the plan's effect and its MDE, at
    Bonferroni's level α/6, with the pilot's runs (the ablation's standard variant, the
    factorial's base configuration on other seeds) as the spread."""
    level = ALPHA / len(FACTORS)
    column = runs.levels[:, :1]  # every column is balanced the same way: one power serves all six
    result = {}
    for response in GAP_RESPONSES:
        effect = MINIMAL_EFFECTS[FAMILY_OF_RESPONSE[response]]
        if response == "collapse":
            flags = group_collapse(pilot, "standard")
            power, mde = collapse_effect_power(flags["rate"], len(runs.cell) // 2, effect, level)
            pilot_spread = {"rate": flags["rate"], "count": flags["count"]}
        else:
            values = pilot.scores("standard", response)
            power, mde = factorial_effect_power(values, column, runs.cell, effect, level)
            pilot_spread = {"sd": float(values.std(ddof=1))}
        result[response] = {"effect": effect, "design_power": power, "mde": mde, "level": level,
                            "pilot": {"variant": "standard", "seeds": pilot.seeds("standard"), **pilot_spread}}
    return result


def rates(collapse: dict) -> dict:
    """A collapse summary without its per-run flags, as summary.json keeps it per group."""
    return {key: collapse[key] for key in ("rate", "ci95", "n", "count", "episodes")}


def cell_summaries(runs: FactorialRuns, design: Design, ceiling: float) -> list[dict]:
    """Per cell: its label, mean final and checkpoint scores and shares, and its collapse rate."""
    rows = []
    for c, levels in enumerate(design.cells):
        mine = runs.cell == c
        collapse = collapse_summary(runs.final[mine], runs.best[mine], runs.curves[mine], runs.episodes,
                                    COLLAPSE_MARGIN)
        rows.append({"group": cell_group(levels), "label": cell_label(levels), "levels": [int(v) for v in levels],
                     "final": float(runs.final[mine].mean()), "best": float(runs.best[mine].mean()),
                     "final_share": float(runs.final[mine].mean() / ceiling), "final_values": runs.final[mine].tolist(),
                     "collapse": rates(collapse)})
    return rows


def confirmation_entry(confirmation: Study, runs: FactorialRuns, levels: np.ndarray, ceiling: float) -> dict:
    """``gap.confirmation``: the predicted configuration's share of the optimum on fresh seeds, the
    "reaches 95%" verdict (a family of one), and its design power at the plan's effect with the
    factorial's within-cell residuals as the spread."""
    expected = {f.field: f.high if level > 0 else f.low for f, level in zip(FACTORS, levels)}
    if any(getattr(run.spec.config, field) != value for run in confirmation.runs[CONFIRMATION_GROUP]
           for field, value in expected.items()):
        raise ValueError(f"the confirmation runs are not of the configuration the factorial predicts best "
                         f"({cell_label(levels)}): rerun `reproduce` to train them")
    final = confirmation.scores(CONFIRMATION_GROUP, "final")
    shares = final / ceiling
    test = decide(Greater(), shares - TARGET_SHARE)
    residuals = within_cell_residuals(runs.final, runs.cell)[1] / ceiling
    power, mde = greater_power(residuals, len(final), MINIMAL_EFFECTS["confirmation"], ALPHA, centred=True)
    collapse = group_collapse(confirmation, CONFIRMATION_GROUP)
    return {"config": expected, "levels": [int(v) for v in levels],
            "label": cell_label(levels), "seeds": confirmation.seeds(CONFIRMATION_GROUP),
            "final": float(final.mean()), "final_values": final.tolist(), "share": float(shares.mean()),
            "ci95": [v + TARGET_SHARE for v in test["ci95"]], "p": test["p"], "p_holm": test["p"],
            "verdict": adjusted_verdict(test, test["p"]), "design_power": power, "mde": mde,
            "minimal_effect": MINIMAL_EFFECTS["confirmation"],
            "collapse": rates(collapse)}


def least_squares_effects(runs: FactorialRuns) -> dict[str, list[dict]]:
    """A declared robustness check: each score's main effects by least squares with the pooled
    within-cell t (N − C df, ``analysis.robust.pooled_t_effects``) as one Holm family, beside the
    residual bootstrap; each with the MDE the design had at its own spread, (t(1 − α/6) + t(0.8))·se
    (a description after the data). {response: [{factor, estimate, ci95, p_holm, verdict, mde, ...}]}"""
    result = {}
    for response in ("final", "best"):
        entries = pooled_t_verdicts(pooled_t_effects(runs.levels, runs.cell, runs.response(response)))
        for factor, entry in zip(FACTORS, entries):
            quantiles = stats.t.ppf(1 - ALPHA / len(FACTORS), entry["df"]) + stats.t.ppf(TARGET_POWER, entry["df"])
            entry.update(factor=factor.name, label=factor.label, score=response, mde=float(quantiles * entry["se"]))
        result[response] = entries
    return result


def confirmation_prediction(runs: FactorialRuns, levels: np.ndarray, confirmation: Study, entry: dict,
                            ceiling_per_state: np.ndarray | None) -> dict:
    """Exploratory: the main-effects model's prediction for the confirmed cell beside what its
    runs scored, and the share's interval with the test states resampled jointly for the runs and
    the optimum (``analysis.robust.joint_share_interval``), beside the plan's t-interval over seeds."""
    prediction = main_effects_prediction(runs.levels, runs.cell, runs.final, levels, len(entry["seeds"]))
    result = {"predicted_final": prediction, "observed_final": entry["final"]}
    if ceiling_per_state is not None:
        per_state = np.stack([run.test_discounted_return[0] for run in confirmation.runs[CONFIRMATION_GROUP]])
        result["share_joint_bootstrap"] = joint_share_interval(per_state, ceiling_per_state, target=TARGET_SHARE)
    return result


def gap_summary(factorial: Study, confirmation: Study, pilot: Study, ceiling: float, best,
                ceiling_per_state: np.ndarray | None = None) -> dict:
    """Everything the report says of the gap study, as plain JSON-able numbers.

    Args:
        factorial: the runs of every cell (``agent.factors.cell_group`` names them).
        confirmation: the confirmation runs (``agent.factors.CONFIRMATION_GROUP``).
        pilot: the ablation's standard runs, the spread the design power is computed with.
        ceiling: the optimal controller's mean discounted return on the same test states.
        best: (K,) ±1, the cell :func:`predicted_best` chose once the factorial was trained, as
            ``reproduce`` recorded it (pipeline.study_definition.confirmation_cell), whose runs
            ``confirmation`` must hold.
        ceiling_per_state: (T,) its return from each of those states, for the share's interval that
            resamples them.
    """
    if not ceiling > 0:
        raise ValueError(f"the optimum's return must be > 0 to take shares of it, got {ceiling}")
    design = gap_design()
    runs = factorial_runs(factorial, design)
    power = design_power(runs, pilot)
    effects = [{**entry, **{k: power[response][k] for k in ("design_power", "mde")}}
               for response in GAP_RESPONSES for entry in main_effects(runs, response)]
    best = np.asarray(best, dtype=np.int8)
    confirmed = confirmation_entry(confirmation, runs, best, ceiling)
    return {"design": design_entry(design, runs), "effects": effects, "power": power,
            "least_squares": least_squares_effects(runs),
            "interactions": interactions(runs, design), "cells": cell_summaries(runs, design, ceiling),
            "predicted_best": {"levels": [int(v) for v in best], "label": cell_label(best)},
            "confirmation": confirmed, "ceiling": ceiling, "target_share": TARGET_SHARE,
            "confirmation_prediction": confirmation_prediction(runs, best, confirmation, confirmed, ceiling_per_state),
            "collapsed_runs": int(runs.collapse.sum())}
