"""The ablation table in the form of Mnih et al. (2015), Extended Data Table 3.

One column per variant (and per baseline, where given); one row per score. Each cell
is the mean over seeds ± the sample standard deviation, with the 95% t-interval of
the mean beneath it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..storage.study import Study
from .statistics import Summary, summarize

ROWS = (("final", True, "final weights, test states, discounted"),
        ("best", True, "checkpoint chosen on validation, test states, discounted"),
        ("tail", True, "last 10% of validation evaluations, discounted"),
        ("final", False, "final weights, test states, undiscounted"))
"""(score, discounted, label) of each row; the scores are :data:`storage.study.SCORES`:
'final' and 'best' scored on the held-out test states, 'tail' on the validation states,
each a mean over the states, then over seeds."""


def ablation_summaries(study: Study) -> dict[str, dict[str, Summary]]:
    """column (variant) → row label → :class:`Summary` over seeds."""
    return {variant: {label: summarize(study.scores(variant, score, discounted=discounted))
                      for score, discounted, label in ROWS}
            for variant in study.groups}


def _cell(summary: Summary, digits: int) -> tuple[str, str]:
    return (f"{summary.mean:.{digits}f} ± {summary.std:.{digits}f}",
            f"[{summary.ci_low:.{digits}f}, {summary.ci_high:.{digits}f}]")


def ablation_table_markdown(columns: Mapping[str, Mapping[str, Summary]], digits: int = 2) -> str:
    names = list(columns)
    lines = ["| score | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for _, _, label in ROWS:
        cells = [" ".join(_cell(columns[name][label], digits)) if label in columns[name] else "–" for name in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    seeds = [str(len(next(iter(columns[name].values())).values)) for name in names]
    lines.append("| seeds | " + " | ".join(seeds) + " |")
    return "\n".join(lines) + "\n"


SHORT_LABELS = {"final weights, test states, discounted": "final",
                "checkpoint chosen on validation, test states, discounted": "checkpoint",
                "last 10% of validation evaluations, discounted": "last 10\\%",
                "final weights, test states, undiscounted": "final, undiscounted"}
"""The LaTeX table's row names; its caption says what each score is."""


def ablation_table_latex(columns: Mapping[str, Mapping[str, Summary]], digits: int = 2, *,
                         standard_errors: Mapping[str, Mapping[str, float]] | None = None,
                         ceiling: float | None = None) -> str:
    """A ``tabular`` (booktabs) for the report; ± and intervals in math mode.

    ``standard_errors``: column → row label → a standard error to print instead of a spread over
    seeds (the optimum: one deterministic controller, whose error is over the test states).
    ``ceiling``: the optimum's final score; adds rows for the IQM of the final score (with its
    bootstrap interval) and the mean share of the optimum (with its t-interval)."""
    names, standard_errors = list(columns), standard_errors or {}
    lines = [r"\begin{tabular}{l" + "c" * len(names) + "}", r"\toprule",
             "score & " + " & ".join(rf"\textsf{{{name}}}" for name in names) + r" \\", r"\midrule"]

    def row(label: str, cell) -> None:
        tops, bottoms = zip(*(cell(name) for name in names))
        lines.append(f"{label} & " + " & ".join(tops) + r" \\")
        lines.append(" & " + " & ".join(bottoms) + r" \\[2pt]")

    def score_cell(label: str):
        def cell(name: str) -> tuple[str, str]:
            if label not in columns[name]:
                return "--", ""
            summary = columns[name][label]
            if name in standard_errors:
                return f"${summary.mean:.{digits}f}$", f"\\scriptsize s.e.\\ {standard_errors[name][label]:.{digits}f}"
            return (f"${summary.mean:.{digits}f} \\pm {summary.std:.{digits}f}$",
                    f"\\scriptsize $[{summary.ci_low:.{digits}f}, {summary.ci_high:.{digits}f}]$")
        return cell

    for _, _, label in ROWS:
        row(SHORT_LABELS[label], score_cell(label))
    final = ROWS[0][2]
    if ceiling is not None:
        def iqm_cell(name: str) -> tuple[str, str]:
            summary = columns[name][final]
            if name in standard_errors:
                return "--", ""
            interval = f"[{summary.iqm_low:.{digits}f}, {summary.iqm_high:.{digits}f}]"
            return f"${summary.iqm:.{digits}f}$", f"\\scriptsize ${interval}$"

        def share_cell(name: str) -> tuple[str, str]:
            if name in standard_errors:
                return "100", ""
            share = summarize(np.asarray(columns[name][final].values) / ceiling)
            return (f"${100 * share.mean:.1f}$",
                    f"\\scriptsize $[{100 * share.ci_low:.1f}, {100 * share.ci_high:.1f}]$")
        row("IQM, final", iqm_cell)
        row("\\% of optimum, final", share_cell)
    seeds = [str(len(next(iter(columns[name].values())).values)) if name not in standard_errors else "--"
             for name in names]
    lines += [r"\midrule", "seeds & " + " & ".join(seeds) + r" \\", r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"
