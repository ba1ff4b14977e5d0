"""The ablation table's values (a Summary per variant and score) and its Markdown form, in the form
of Mnih et al. (2015), Extended Data Table 3; the report's LaTeX form is pipeline/latex_tables.py's.
Every Markdown table of the notebooks is written by :func:`markdown` (pipeline/notebook_tables.py).

One column per variant (and per baseline, where given); one row per score. Each cell
is the mean over seeds ± the sample standard deviation, with the 95% t-interval of
the mean beneath it. The optimal controller, one deterministic policy, gives its value and the standard
error over its start states.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..storage.study import Study
from . import numbers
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


def markdown(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table of ``header`` and ``rows`` (cells already written as text)."""
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
                      *("| " + " | ".join(row) + " |" for row in rows)])


def _cell(summary: Summary, digits: int) -> tuple[str, str]:
    if len(summary.values) == 1:  # "± 0.00 [x, x]" would read as a measured spread
        return numbers.plain(summary.mean, digits), "(one run: no spread, no interval)"
    return (f"{numbers.plain(summary.mean, digits)} ± {numbers.plain(summary.std, digits)}",
            numbers.interval((summary.ci_low, summary.ci_high), digits))


def ablation_table_markdown(columns: Mapping[str, Mapping[str, Summary]], digits: int = 2, *,
                            standard_errors: Mapping[str, Mapping[str, float]] | None = None) -> str:
    """``standard_errors``: column → row label → a standard error to print instead of a spread over seeds
    (the optimum: one deterministic controller, whose error is over its start states), as the report's
    table does."""
    names, standard_errors = list(columns), standard_errors or {}

    def cell(name: str, label: str) -> str:
        if label not in columns[name]:
            return "–"
        if name in standard_errors:
            error = numbers.plain(standard_errors[name][label], digits)
            return f"{numbers.plain(columns[name][label].mean, digits)} (s.e. {error} over its start states)"
        return " ".join(_cell(columns[name][label], digits))

    rows = [[label, *(cell(name, label) for name in names)] for _, _, label in ROWS]
    rows.append(["seeds", *("– (not trained)" if name in standard_errors else
                            str(len(next(iter(columns[name].values())).values)) for name in names)])
    return markdown(["score", *names], rows) + "\n"
