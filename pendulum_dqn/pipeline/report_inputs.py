"""The files the report's LaTeX reads, written from summary.json (and from gap.json for the gap
study): the macros and every table. Notebooks 05 and 07 call these in one collapsed plumbing cell,
so that no cell of their story writes a file."""

from __future__ import annotations

import json
from pathlib import Path

from ..agent.config import DQNConfig
from ..analysis import phase2_plan
from ..storage.atomic import write_text_atomically
from . import gap_study_report, latex_tables, macros, phase2_latex
from .summary import write_summary

GAP_FILES = ("gap.json", "gap-macros.tex", "gap-effects-table.tex")
"""What :func:`write_gap_inputs` writes into the results folder (pipeline/notebooks.py declares them)."""
REPORT_FILES = ("summary.json", "macros.tex", "ablation-table.tex", "claims-table.tex", "confirmatory-table.tex",
                "protocol-table.tex", "phase2-quotes-table.tex", "quotes-table.tex", "robustness-table.tex",
                "plan-table.tex", "deviations.tex", "plan-history-table.tex", "hyperparameters.tex")
"""What :func:`write_report_inputs` writes into the results folder."""


SUMMARY_READS = ("phase2.json", "replication.json")
"""What :func:`report_summary` reads from the results folder, beside the finite-horizon file it is given."""


def report_summary(phase1: dict, results_dir: Path, finite_horizon: Path) -> dict:
    """Phase 1's summary (pipeline.summary.summary) with what the earlier notebooks wrote and the
    report reads beside it: phase 2's tests (06's phase2.json), the replication study (06's
    replication.json) with the earlier training's verdicts, and the 100-step optimum of phase 2's
    test states beside the number its plan fixed from the same computation."""
    from ..baselines.finite_horizon import finite_horizon_summary, load_finite_horizon

    summary = dict(phase1)
    phase2, replication = (json.loads((results_dir / name).read_text()) for name in SUMMARY_READS)
    summary["phase2"], summary["replication"] = phase2, replication
    # the third draw of the same tests: the verdicts phase 1's earlier training published, where its plan
    # had the same rule
    summary["replication"]["earlier_training"] = phase2_latex.earlier_verdicts()
    summary["optimum"] = {**finite_horizon_summary(load_finite_horizon(finite_horizon)),
                          "plan_optimum": phase2_plan.OPTIMUM, "plan_error_bound": phase2_plan.OPTIMUM_BOUND}
    return summary


def write_gap_inputs(results_dir: Path, summary: dict) -> list[str]:
    """:data:`GAP_FILES` from the gap study's summary; their names."""
    write_summary(results_dir / "gap.json", summary)
    write_text_atomically(results_dir / "gap-macros.tex", gap_study_report.gap_macros(summary))
    write_text_atomically(results_dir / "gap-effects-table.tex", gap_study_report.gap_effects_table_latex(summary))
    return list(GAP_FILES)


def write_report_inputs(results_dir: Path, summary: dict, columns: dict, optimal_errors: dict, timing: dict
                        ) -> list[str]:
    """:data:`REPORT_FILES`: summary.json, macros.tex and every table the report inputs; their names.

    ``columns``: the ablation table's Summary per column and row; ``optimal_errors``: the optimum's
    standard errors over the start states (one controller, no spread over seeds); ``timing``: the
    study's training time (summary.timing)."""
    claims = summary["claims"]
    tables = {
        "macros.tex": macros.latex_macros(summary, timing),
        "ablation-table.tex": latex_tables.ablation_table_latex(  # the one optimum, of these states
            columns, standard_errors={"optimal": optimal_errors}, ceiling=phase2_plan.PILOT_OPTIMUM),
        "claims-table.tex": latex_tables.claims_table_latex(claims, summary["claims_worded"]),
        "confirmatory-table.tex": phase2_latex.confirmatory_table_latex(summary),
        "protocol-table.tex": phase2_latex.protocol_table_latex(summary),
        "phase2-quotes-table.tex": phase2_latex.quotes_table_latex(summary),
        "quotes-table.tex": latex_tables.quotes_table_latex(claims),
        "robustness-table.tex": latex_tables.robustness_table_latex(
            summary["verdict_robustness"], {c["id"]: c["name"] for c in claims},
            {c["id"]: c["verdict"] for c in summary["claims_iqm"]}, {c["id"] for c in claims if "margin" in c}),
        "plan-table.tex": latex_tables.plan_table_latex(summary["plan"]),
        "deviations.tex": latex_tables.deviations_latex(summary["deviations"]),
        "plan-history-table.tex": latex_tables.plan_history_latex(summary["plan_history"]),
        "hyperparameters.tex": latex_tables.hyperparameter_table_latex(DQNConfig(**summary["study"]["config"])),
    }
    write_summary(results_dir / "summary.json", summary)
    for name in REPORT_FILES[1:]:  # a table listed there and not made here fails, before the report does
        write_text_atomically(results_dir / name, tables[name])
    return list(REPORT_FILES)
