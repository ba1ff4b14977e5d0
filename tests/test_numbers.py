"""One module writes numbers for readers (analysis/numbers.py): its rounding and scripts, and no
format spec of a number left in the modules and notebooks that write the report, the results page
and the notebooks' sentences and tables."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from pendulum_dqn.analysis import numbers

ROOT = Path(__file__).resolve().parents[1]
READER_TEXT = [*(ROOT / "pendulum_dqn" / "pipeline" / name for name in (
    "macros.py", "latex_tables.py", "phase2_latex.py", "gap_study_report.py", "findings.py", "results_page.py",
    "notebook_tables.py")),
    *(ROOT / "pendulum_dqn" / "analysis" / name for name in ("narration.py", "predictions.py", "tables.py",
                                                                    "sensitivity.py")),
    *sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))]
"""Every module that writes numbers into the report, docs/results.md, the README or a notebook's
Markdown. Not here: figures' tick labels (matplotlib's), progress lines, and the plan's own modules
(analysis/phase2_plan.py, verdicts.py), whose text the plan's digest fixes."""


def format_specs(path: Path) -> list[str]:
    """Each f-string field of ``path`` with a format spec ({x:.2f}), as 'line: source'."""
    tree = ast.parse(path.read_text())
    return [f"{node.lineno}: {ast.unparse(node)}" for node in ast.walk(tree)
            if isinstance(node, ast.FormattedValue) and node.format_spec is not None]


@pytest.mark.parametrize("path", READER_TEXT, ids=lambda path: path.name)
def test_numbers_for_readers_go_through_the_one_formatter(path):
    assert format_specs(path) == [], f"{path.name} formats numbers itself; use analysis/numbers.py"


def test_a_plans_words_read_without_code_names_roles_or_long_decimals():
    from pendulum_dqn.analysis.narration import readable

    text = ("replay's main effect (main_effect), the runs that collapse (``collapses_without_replay``), "
            "as :func:`paired` pairs them (see fluctuation_share), bound 12.0584")
    assert readable(text) == ("replay's main effect, the runs that collapse, as paired pairs them "
                              "(see fluctuation_share), bound 12.06")


def test_both_scripts_round_alike():
    for value, digits in ((-0.255, 2), (1.3456, 3), (0.0, 1), (-3.0, 0), (123.4, 1)):  # within 4 figures
        plain, tex = numbers.plain(value, digits), numbers.tex(value, digits)
        assert plain.replace("−", "-") == tex.replace(r"\minus ", "-") == f"{value:.{digits}f}"
    assert (numbers.plain(12345), numbers.tex(12345)) == ("12,345", "12{,}345")
    assert numbers.plain(np.int64(7)) == "7" and numbers.plain(np.float32(0.5)) == "0.50"


def test_missing_and_non_finite_values_read_n_a():
    for value in (None, math.nan, math.inf, np.float64("nan")):
        assert numbers.plain(value) == numbers.tex(value) == "n/a"
    assert numbers.p_value(None) == "n/a"
    with pytest.raises(TypeError, match="verdict"):
        numbers.plain(True)


def test_signs_percents_intervals_and_settings():
    assert (numbers.signed(0.1), numbers.signed(-0.256), numbers.signed(None)) == ("+0.10", "−0.26", "n/a")
    assert numbers.effect(0.12, (-0.3, 0.5)) == "+0.12 [−0.30, +0.50]"
    assert numbers.interval((-1.0, 2.0)) == "[−1.00, 2.00]"
    assert (numbers.percent(0.4567), numbers.percent(0.4567, 1, latex=True)) == ("46", "45.7")
    assert numbers.percent_interval((0.1, 0.25)) == "[10, 25]"
    assert (numbers.p_value(0.0004), numbers.p_value(0.0123)) == ("<0.001", "0.012")
    assert (numbers.setting(0.5), numbers.setting(1e-5), numbers.setting(1e-5, latex=True)) == \
        ("0.5", "1e-05", r"$1\times10^{-5}$")
    assert numbers.scientific(3.24e-7) == r"3.2\times10^{-7}"


def test_analysis_returns_values_not_latex():
    """LaTeX is written in pipeline/; analysis/numbers.py only renders a number in pdflatex's script."""
    marks = (r"\begin{", r"\textbf", r"\scriptsize", r"\emph", r"\midrule", r"\newcommand")
    for path in sorted((ROOT / "pendulum_dqn" / "analysis").glob("*.py")):
        found = [mark for mark in marks if mark in path.read_text()]
        assert not found, f"{path.name} writes LaTeX ({found}); move it to pipeline/"


def test_plain_numbers_keep_four_significant_digits():
    assert [numbers.plain(v) for v in (11.234, -135.904, 0.123, 1234.5, 1234, None)] == \
        ["11.23", "−135.9", "0.12", "1234", "1,234", "n/a"]
    assert numbers.tex(-135.904) == r"\minus 135.90"  # the report's macros keep the decimals they ask for


def test_significant_digits_for_prose():
    assert [numbers.significant(v) for v in (12.684, -151.38, 0.012345, 0.0, 5.365, None)] == \
        ["12.68", "−151.4", "0.012", "0.000", "5.365", "n/a"]
    assert (numbers.significant(0.001044), numbers.p_clause(0.0004), numbers.p_clause(0.0123)) == \
        ("0.001", "p < 0.001", "p = 0.012")
