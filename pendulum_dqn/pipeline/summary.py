"""``summary.json``: everything the report states, as plain JSON-able numbers computed from the
saved runs and baselines (the contract other tools read)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..agent.streams import evaluation_states
from ..analysis.ablation import ablation_effects, effect_decomposition, group_collapse
from ..analysis.claims import (
    decide_claims,
    decide_claims_iqm,
    decide_worded_claims,
    erratic_with_replay,
    verdict_robustness,
)
from ..analysis.diagnostics import collapse_changes, group_diagnostics
from ..analysis.evaluation import constant_policy, random_policy, rollouts
from ..analysis.extension import continuation, long_runs
from ..analysis.plan import COLLAPSE_MARGIN, COLLAPSE_ROBUSTNESS_MARGINS, MARGIN, deviations, history, plan_summary
from ..analysis.readouts import swing_ups
from ..analysis.statistics import bootstrap_ci, probabilities_of_improvement, probability_of_improvement, summarize
from ..analysis.tables import ROWS, ablation_summaries
from ..analysis.verdicts import CONFIDENCE
from ..baselines.ceiling import truncation_bound
from ..baselines.results import OptimalResult, optimal_columns, optimal_standard_errors
from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_text_atomically
from ..storage.study import TAIL_FRACTION, Study


def finite(value):
    """``value`` for JSON: NaN and ±inf (a degenerate spread, an unreachable seed count) become None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [finite(item) for item in value]
    return value


def load_extension(folder: str | Path, study: Study) -> Study | None:
    """The extension's runs (``reproduce --extend``) when ``folder`` holds them and they were
    trained by the code that trained ``study``; None otherwise (the report then says it is absent)."""
    folder = Path(folder)
    if not (folder / "manifest.json").is_file():
        return None
    extension = Study.load(folder)
    return extension if extension.manifest.get("code_version") == study.manifest.get("code_version") else None


def summary(study: Study, q_learning: Study | None, optimal: OptimalResult | None, gap: dict | None = None,
            extension: Study | None = None) -> dict:
    """Everything the report states, as plain JSON-able numbers (the contract other tools read).

    ``q_learning``: the tabular runs (the baselines' ``q-learning`` study folder), scored as the variants are.
    ``gap``: the gap study's summary (``analysis.gap_study.gap_summary``, as gap.json holds it), kept
    under ``gap`` with its cells' and confirmation's collapse rates added to ``collapse``.
    ``extension``: the extension's runs (:func:`load_extension`), or None: ``extension`` is then None.
    """
    config = study.runs[study.groups[0]][0].spec.config
    result = {"agents": agent_scores(study, q_learning, optimal), "variants": study.groups,
              "evaluation": {"validation_states": config.n_eval_states, "validation_seed": config.eval_seed,
                             "test_states": config.n_test_states, "test_seed": config.test_seed,
                             "tail_fraction": TAIL_FRACTION,
                             "scores": {SCORE_KEYS[label]: label for *_, label in ROWS}},
              "thresholds": {"margin": MARGIN, "confidence": CONFIDENCE, "collapse_margin": COLLAPSE_MARGIN},
              "plan": plan_summary(), "plan_history": history(), "deviations": deviations()}
    if q_learning is not None:
        result["q_learning"] = q_learning.runs[q_learning.groups[0]][0].spec.tabular.to_dict()
    if optimal is not None:
        result["optimal"] = optimal_record(optimal)
    result["calibration"] = calibration(config, result["optimal"]["test_discounted"] if optimal is not None else None)
    # the extension (exploratory; None without it): the continued runs, and the two cells' long runs
    result["continuation"] = continuation(study, extension) if extension is not None else None
    result["extension"] = {"long_runs": long_runs(extension)} if extension is not None else None
    result.update(claim_records(study))
    result.update(collapse_records(study))
    if gap is not None:
        result["gap"] = gap
        result["collapse"].update({cell["group"]: cell["collapse"] for cell in gap["cells"]})
        result["collapse"]["gap-confirmation"] = gap["confirmation"]["collapse"]
    finals = {v: study.scores(v, "final") for v in study.groups}
    result["probability_of_improvement"] = {
        f"{a} > {b}": {"value": probability_of_improvement(finals[a], finals[b]),
                       "ci95": list(bootstrap_ci(probabilities_of_improvement, finals[a], finals[b]))}
        for a in study.groups for b in study.groups if a != b}
    result["study"] = study_record(study)
    return finite(result)


SCORE_KEYS = {label: f"{score}_{'discounted' if discounted else 'undiscounted'}" for score, discounted, label in ROWS}
"""Each row of the ablation table (analysis.tables.ROWS) by its key in summary.json's ``agents``."""


def agent_scores(study: Study, q_learning: Study | None, optimal: OptimalResult | None) -> dict:
    """summary.json's ``agents``: per group (and the optimal controller), every score's summary, its
    seeds, each score's evaluation noise over the start states, and the final score's share of the
    optimal controller's test return."""
    scored = [study] + ([q_learning] if q_learning is not None else [])
    columns = {name: column for source in scored for name, column in ablation_summaries(source).items()}
    if optimal is not None:
        columns["optimal"] = optimal_columns(optimal)
    agents = {}
    for name, column in columns.items():
        entry = {SCORE_KEYS[label]: s.to_dict() for label, s in column.items()}
        entry["seeds"] = len(next(iter(column.values())).values)
        agents[name] = entry
    for source in scored:  # the evaluation noise of one run's score, averaged over seeds
        for group in source.groups:
            for score, discounted, label in ROWS:
                agents[group][SCORE_KEYS[label]]["evaluation_se"] = float(
                    source.evaluation_se(group, score, discounted=discounted).mean())
    if optimal is not None:
        ceiling = float(optimal.test_discounted_return.mean())
        for entry in agents.values():
            share = summarize(np.asarray(entry["final_discounted"]["values"]) / ceiling)
            entry["fraction_of_optimum"] = {"mean": share.mean, "ci95": [share.ci_low, share.ci_high]}
    return agents


def optimal_record(optimal: OptimalResult) -> dict:
    """summary.json's ``optimal``: the infinite-horizon check E[V*(s0)] by grid, and the optimal
    controller's returns on the test and validation states."""
    extrapolated = optimal.extrapolated()
    return {"expected_start_value": extrapolated.limit if extrapolated else optimal.expected_start_value[-1],
            "expected_start_value_grid_error": extrapolated.error if extrapolated else float("nan"),
            "expected_start_value_order": extrapolated.order if extrapolated else float("nan"),
            "expected_start_value_by_grid": optimal.expected_start_value,
            "quadrature_error": max(optimal.quadrature_error),
            "truncation_bound": truncation_bound(optimal.gamma, PendulumConfig().horizon),
            "test_discounted": float(optimal.test_discounted_return.mean()),
            "test_discounted_se": optimal_standard_errors(optimal)[ROWS[0][2]],  # ROWS[0]: final, discounted
            "test_undiscounted": float(optimal.test_return.mean()),
            "test_lookahead_discounted_by_grid": optimal.test_lookahead_discounted,
            "validation_discounted": float(optimal.eval_discounted_return.mean()),
            "resolutions": optimal.resolutions, "refinement_changes": optimal.refinement_changes()}


def claim_records(study: Study) -> dict:
    """Phase 1's tests of the course's claims, the course-worded family, the IQM and margin robustness,
    and the 2 × 2 effects."""
    result = {"claims": decide_claims(study), "claims_worded": decide_worded_claims(study),
              "claims_iqm": decide_claims_iqm(study),  # a robustness check (plan: deviations)
              "verdict_robustness": verdict_robustness(study)}
    if {"standard", "no-target"} <= set(study.groups):  # exploratory: the course's own comparison
        result["erratic_with_replay"] = erratic_with_replay(study)
    if {"standard", "no-target", "no-replay", "no-replay-no-target"} <= set(study.groups):
        result["ablation"] = {"effects": ablation_effects(study), "decomposition": effect_decomposition(study)}
    return result


def collapse_records(study: Study) -> dict:
    """Phase 1's collapse per variant and at other margins, what each run estimated around its collapse
    (exploratory), and whether each seed's final policy swings up from rest (descriptive)."""
    diagnostics = {variant: group_diagnostics(study, variant, horizon=PendulumConfig().horizon)
                   for variant in study.groups}
    swing_up = {}
    for variant in study.groups:
        steps = swing_ups(study, variant)
        reached = [step for step in steps if step is not None]
        swing_up[variant] = {"count": len(reached), "n": len(steps), "steps": steps,
                             "median_step": float(np.median(reached)) if reached else None}
    return {"collapse": {variant: group_collapse(study, variant) for variant in study.groups},
            "collapse_robustness": {f"{margin:g}": {variant: group_collapse(study, variant, margin)
                                                     for variant in study.groups}
                                    for margin in COLLAPSE_ROBUSTNESS_MARGINS},
            "collapse_diagnostics": diagnostics, "collapse_changes": collapse_changes(diagnostics),
            "swing_up": swing_up}


def study_record(study: Study) -> dict:
    """summary.json's ``study``: the seeds, commit, versions, machine, engine and hardware the runs
    record. No wall times: summary.json holds only what the inputs decide (see :func:`timing`)."""
    manifest = study.manifest
    return {"seeds": {v: len(study.runs[v]) for v in study.groups},
            "commit": manifest.get("commit"), "versions": manifest.get("versions"),
            "machine": manifest.get("machine"), "engine": manifest.get("engine"),
            "threads": manifest.get("threads"), "config": manifest.get("standard_config"),
            "hardware": hardware(manifest)}


CALIBRATION_SEED = 7
"""The random policy's own stream of actions."""


def calibration(config, ceiling: float | None) -> dict:
    """Two reference policies on the same test states, to calibrate a share of the optimum: zero
    torque (action 15) and uniformly random actions. {policy: {discounted, share}}."""
    pendulum = PendulumConfig()
    states = evaluation_states(config.n_test_states, config.test_seed, pendulum)
    result = {}
    for name, policy in (("zero_torque", constant_policy(pendulum.n_actions // 2)),
                         ("random", random_policy(CALIBRATION_SEED, pendulum.n_actions))):
        discounted = float(rollouts(policy, states, pendulum).returns(config.gamma).mean())
        result[name] = {"discounted": discounted, "share": discounted / ceiling if ceiling else None}
    return result


def hardware(manifest: dict) -> list[str]:
    """Each distinct machine and kernel build the runs record (``ran_on``), in words."""
    runs = manifest.get("runs") or []
    described = set()
    for run in runs.values() if isinstance(runs, dict) else runs:
        ran_on = run.get("ran_on") or {}
        kernel = ran_on.get("kernel")
        simd = ", ".join(f for f in ("avx512f", "avx2", "fma", "neon", "asimd") if f in ran_on.get("cpu_simd", []))
        build = (f"the {kernel['target']} kernel build ({kernel['vector_width']}-float vectors, "
                 f"{'hardware' if kernel['hardware_fma'] else 'software'} FMA)" if kernel else "the torch engine")
        described.add(f"{ran_on.get('machine', 'unknown')} ({simd or 'no SIMD recorded'}), {build}, "
                      f"{ran_on.get('compiler', 'unknown compiler')}")
    return sorted(described)


def timing(study: Study) -> dict:
    """How long training took, as the manifest records it: from the first run sent to the last
    saved (per run, only its batch's time is known, and batches run side by side)."""
    return {"training_wall_time_s": float(study.manifest.get("wall_time_s", float("nan")))}


def write_summary(path: str | Path, data: dict) -> None:
    write_text_atomically(path, json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")
