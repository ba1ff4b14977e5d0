"""The ablation table in the form of Mnih et al. (2015), Extended Data Table 3.

One column per variant (and per baseline, where given); one row per score. Each cell
is the mean over seeds ± the sample standard deviation, with the 95% bootstrap CI of
the mean beneath it.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..storage.study import Study
from .statistics import Summary, summarize

ROWS = (("final", True, "final greedy return, discounted"),
        ("best", True, "best greedy return, discounted"),
        ("final", False, "final greedy return, undiscounted"),
        ("best", False, "best greedy return, undiscounted"))
"""(which, discounted, label) of each row. 'final' is the last evaluation, 'best' the
best one during training, each a mean over the evaluation states, then over seeds."""


def ablation_summaries(study: Study) -> dict[str, dict[str, Summary]]:
    """column (variant) → row label → :class:`Summary` over seeds."""
    scores = {"final": study.final_scores, "best": study.best_scores}
    return {variant: {label: summarize(scores[which](variant, discounted=discounted))
                      for which, discounted, label in ROWS}
            for variant in study.variants}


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


def ablation_table_latex(columns: Mapping[str, Mapping[str, Summary]], digits: int = 2) -> str:
    """A ``tabular`` (booktabs) for the report; ± and intervals in math mode."""
    names = list(columns)
    lines = [r"\begin{tabular}{l" + "c" * len(names) + "}", r"\toprule",
             "score & " + " & ".join(rf"\textsf{{{name}}}" for name in names) + r" \\", r"\midrule"]
    for _, _, label in ROWS:
        means, intervals = [], []
        for name in names:
            if label not in columns[name]:
                means.append("--")
                intervals.append("")
                continue
            summary = columns[name][label]
            means.append(f"${summary.mean:.{digits}f} \\pm {summary.std:.{digits}f}$")
            intervals.append(f"\\scriptsize $[{summary.ci_low:.{digits}f}, {summary.ci_high:.{digits}f}]$")
        lines.append(f"{label} & " + " & ".join(means) + r" \\")
        lines.append(" & " + " & ".join(intervals) + r" \\[2pt]")
    seeds = [str(len(next(iter(columns[name].values())).values)) for name in names]
    lines += [r"\midrule", "seeds & " + " & ".join(seeds) + r" \\", r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"
