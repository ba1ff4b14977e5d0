"""The report's LaTeX tables from ``summary.json``: the claims, their robustness, the plan, its
deviations and the hyperparameters."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from ..agent.config import DQNConfig
from ..analysis import numbers
from ..analysis.statistics import Summary, summarize
from ..analysis.tables import ROWS
from .latex import latex_escape


def booktabs(columns: str, header: list[str], rows: list[str]) -> str:
    """A booktabs ``tabular`` of ``columns``: the ``header`` lines, a rule, then ``rows`` (each a line
    of cells joined by ``&``, without its ``\\\\``)."""
    lines = [rf"\begin{{tabular}}{{{columns}}}", r"\toprule", *(line + r" \\" for line in header), r"\midrule",
             *(row + r" \\" for row in rows), r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def claims_table_latex(claims: list[dict], later: list[dict] = ()) -> str:
    """The claims in one tabular: the plan's family, then the family ``later`` added after the data
    under a rule of its own. Each claim's name, the measurement and interval, raw and Holm-adjusted p,
    the verdict before and after the adjustment, and what the design could detect (for equivalence
    the smallest margin its interval lies inside, otherwise the MDE)."""
    def row(claim: dict) -> str:
        low, high = (numbers.tex(v) for v in claim["ci95"])
        detectable = (rf"$\delta \geq {numbers.tex(claim['smallest_margin'])}$" if claim.get("smallest_margin")
                      is not None else numbers.tex(claim.get("mde")))
        return (rf"\raggedright {latex_escape(claim['name'])} & \raggedright\scriptsize "
                rf"{latex_escape(claim['measure'])} & "
                rf"${numbers.tex(claim['measured'])}$ \scriptsize $[{low}, {high}]$ & "
                rf"{numbers.p_value(claim['p'])} & {numbers.p_value(claim['p_holm'])} & "
                rf"{claim['verdict_unadjusted']} & "
                rf"\textbf{{{claim['verdict']}}} & {detectable}")

    rows = [row(claim) for claim in claims]
    if later:
        rows += [r"\midrule \multicolumn{8}{@{}l}{\emph{a second family, added after the data: the claims as the "
                 r"course words them}}", *(row(claim) for claim in later)]
    return booktabs(r"p{0.16\textwidth}p{0.24\textwidth}rrrllr",
                    [r"claim & measured & estimate [95\% CI] & $p$ & $p_\mathrm{Holm}$ & unadjusted & "
                     r"\textbf{verdict} & detectable"], rows)


def quotes_table_latex(claims: list[dict]) -> str:
    """Each claim with the course report's own words and the score it is tested on, and why."""
    rows = [rf"\raggedright {latex_escape(c['name'])} & \raggedright\emph{{``{latex_escape(c['course_quote'])}''}} "
            rf"& \raggedright\arraybackslash {latex_escape(c['score'])}" for c in claims]
    return booktabs(r"p{0.15\textwidth}p{0.5\textwidth}p{0.27\textwidth}",
                    [r"claim & the course report's words & tested on, and why"], rows)


def robustness_table_latex(rows: list[dict], names: dict[str, str], iqm: dict[str, str] | None = None,
                            equivalences: set[str] | None = None) -> str:
    """Each claim's Holm-adjusted verdict at every δ of the plan's robustness list (final score),
    for every score (the plan's δ), and, given ``iqm`` (id → verdict), on the seeds' IQM. A claim not
    in ``equivalences`` (when given) has no margin: its δ columns read n/a."""
    margins, scores = list(rows[0]["margins"]), list(rows[0]["scores"])
    short = {"holds": "holds", "does not hold": "does not hold", "inconclusive": "inconc."}
    score_names = {"final": "final", "best": "checkpoint", "tail": "last 10\\%"}
    header = [" & " + rf"\multicolumn{{{len(margins)}}}{{c}}{{$\delta$ (final score)}} & "
              + rf"\multicolumn{{{len(scores)}}}{{c}}{{score ($\delta = 1$)}}" + (" & IQM" if iqm else ""),
              "claim & " + " & ".join(margins) + " & " + " & ".join(score_names.get(s, s) for s in scores)
              + (" & final" if iqm else "")]
    lines = []
    for row in rows:
        has_margin = equivalences is None or row["id"] in equivalences
        cells = [short[row["margins"][m]] if has_margin else "n/a" for m in margins]
        cells += [short[row["scores"][s]] for s in scores]
        cells += [short[iqm[row["id"]]]] if iqm else []
        lines.append(latex_escape(names[row["id"]]) + " & " + " & ".join(cells))
    return booktabs("l" + "c" * (len(margins) + len(scores) + (1 if iqm else 0)), header, lines)


def plan_table_latex(plan: dict) -> str:
    """The analysis plan's families: what each tests, how, and the effect its power is computed at."""
    rows = [rf"\texttt{{{name}}} & \raggedright {latex_escape(family['what'])} & "
            rf"\raggedright {latex_escape(family['method'])} & {len(family['tests'])} & "
            rf"\raggedright\arraybackslash {latex_escape(family['minimal_effect_text'])}"
            for name, family in plan["families"].items()]
    return booktabs(r"lp{0.28\textwidth}p{0.28\textwidth}rp{0.16\textwidth}",
                    [r"family & tests & method & $m$ & power at"], rows)


def plan_history_latex(history: list[dict]) -> str:
    """Each part of the plan, the earliest commit that fixed it, and what had been seen by then."""
    rows = [rf"\raggedright {latex_escape(p['part'])} & \texttt{{{latex_escape(p['commit'])}}} & "
            rf"\raggedright\arraybackslash {latex_escape(p['seen'])}" for p in history]
    return booktabs(r"@{}p{0.37\columnwidth}lp{0.33\columnwidth}@{}", [r"part of the plan & commit & fixed"], rows)


def deviations_latex(deviations: list[dict]) -> str:
    """The plan's deviations as a numbered list: what changed, when, and why."""
    lines = [r"\begin{enumerate}\setlength{\itemsep}{0pt}"]
    lines += [rf"\item {latex_escape(d['what'])} \emph{{When:}} {latex_escape(d['when'])}. "
              rf"\emph{{Why:}} {latex_escape(d['why'])}" for d in deviations]
    lines.append(r"\end{enumerate}")
    return "\n".join(lines) + "\n"


HIDDEN_FIELDS = ("device",)
"""Config fields the report's table leaves out: where a run trains is not a hyperparameter."""


def hyperparameter_table_latex(config: DQNConfig) -> str:
    """The config's fields and values, in two pairs of columns to keep the table short (their sources
    are the config's docstrings, which the notebooks and the README quote)."""
    cells = []
    for field in dataclasses.fields(config):
        if field.name in HIDDEN_FIELDS:
            continue
        value = getattr(config, field.name)
        text = numbers.setting(value, latex=True) if isinstance(value, float) else str(value)
        cells.append(rf"\texttt{{{field.name.replace('_', chr(92) + '_')}}} & \texttt{{{text}}}")
    half = (len(cells) + 1) // 2
    rows = [left + " & " + (cells[half + k] if half + k < len(cells) else " & ")
            for k, left in enumerate(cells[:half])]
    return booktabs("@{}lr@{\\quad}lr@{}", ["field & value & field & value"], rows)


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
            mean, spread, low, high = (numbers.tex(value, digits) for value in
                                       (summary.mean, summary.std, summary.ci_low, summary.ci_high))
            if name in standard_errors:
                return f"${mean}$", rf"\scriptsize s.e.\ {numbers.tex(standard_errors[name][label], digits)}"
            return rf"${mean} \pm {spread}$", rf"\scriptsize $[{low}, {high}]$"
        return cell

    for _, _, label in ROWS:
        row(SHORT_LABELS[label], score_cell(label))
    final = ROWS[0][2]
    if ceiling is not None:
        def iqm_cell(name: str) -> tuple[str, str]:
            summary = columns[name][final]
            if name in standard_errors:
                return "--", ""
            interval = f"[{numbers.tex(summary.iqm_low, digits)}, {numbers.tex(summary.iqm_high, digits)}]"
            return f"${numbers.tex(summary.iqm, digits)}$", rf"\scriptsize ${interval}$"

        def share_cell(name: str) -> tuple[str, str]:
            if name in standard_errors:
                return "100", ""
            share = summarize(np.asarray(columns[name][final].values) / ceiling)
            low, high = (numbers.percent(v, 1, latex=True) for v in (share.ci_low, share.ci_high))
            return f"${numbers.percent(share.mean, 1, latex=True)}$", rf"\scriptsize $[{low}, {high}]$"
        row("IQM, final", iqm_cell)
        row("\\% of optimum, final", share_cell)
    seeds = [str(len(next(iter(columns[name].values())).values)) if name not in standard_errors else "--"
             for name in names]
    lines += [r"\midrule", "seeds & " + " & ".join(seeds) + r" \\", r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"
