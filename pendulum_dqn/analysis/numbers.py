"""The one place a number becomes text: the report's macros and tables, docs/results.md, the
README's findings and the notebooks' sentences and Markdown tables all round and write numbers here.

Each function rounds once, the same way, and writes the result in one of two scripts: ``plain``
(Markdown and prose: a Unicode minus, thousands with a comma) or ``tex`` (pdflatex: a ``\\minus``
macro, thousands with ``{,}``). The caller chooses the digits; the rule for them is the reader's,
not the data's: scores to 2 decimals, shares of the optimum as whole percents, p-values to 3.
"""

from __future__ import annotations

import math
import numbers

MINUS = r"\providecommand{\minus}{\ensuremath{-}}"
"""What :func:`tex` writes for a negative sign: a minus in text as in math, not a hyphen."""


def _rounded(value, digits: int) -> str | None:
    """``value`` rounded to ``digits`` decimals with an ASCII sign, thousands marked by ``,``; None for a
    missing or non-finite value."""
    if isinstance(value, bool):
        raise TypeError("a verdict is a string (analysis.verdicts.VERDICTS), not a bool")
    if value is None or (isinstance(value, numbers.Real) and not math.isfinite(value)):
        return None
    if isinstance(value, numbers.Integral):
        return f"{int(value):,}"
    return f"{float(value):.{digits}f}"


PLAIN_FIGURES = 4
"""The most significant digits :func:`plain` writes: a reader's number (11.23, −135.9, 1234), never a
float's full length. The report's macros (:func:`tex`) keep the decimals they ask for."""


def plain(value, digits: int = 2, figures: int = PLAIN_FIGURES) -> str:
    """``value`` for Markdown and prose to ``digits`` decimals, fewer where that would pass ``figures``
    significant digits: 'n/a' when missing, '−0.25' with a Unicode minus,
    '−135.9', '1,000' for a count."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)) and math.isfinite(value) \
            and value:
        digits = max(0, min(digits, figures - 1 - math.floor(math.log10(abs(value)))))
    text = _rounded(value, digits)
    if text is None:
        return "n/a"
    return "−" + text[1:] if text.startswith("-") else text


def significant(value, figures: int = PLAIN_FIGURES, most_decimals: int = 3) -> str:
    """:func:`plain` at up to ``most_decimals`` decimals and ``figures`` significant digits, for prose
    whose numbers vary in size: 12.684 → '12.68', −151.38 → '−151.4', 0.012345 → '0.012'."""
    return plain(value, most_decimals, figures)


def signed(value, digits: int = 2) -> str:
    """An effect for Markdown and prose, its sign always written: '+0.25', '−0.25'."""
    text = plain(value, digits)
    return text if text.startswith(("−", "n/a")) else "+" + text


def setting(value, *, latex: bool = False) -> str:
    r"""A setting as it is written in a config, in its shortest form: 0.5, 15, 1e-05 (for pdflatex a
    negative sign is ``\minus`` and a power of ten is written out, in math mode)."""
    text = f"{value:g}"
    if latex and "e" in text:
        return f"${scientific(value, 0)}$"
    if text.startswith("-"):
        return (r"\minus " if latex else "−") + text[1:]
    return text


def plain_scientific(value: float, digits: int = 1) -> str:
    """A small number for prose: 3.2e-07."""
    return f"{value:.{digits}e}"


def tex(value, digits: int = 2) -> str:
    """``value`` for pdflatex, rounded as :func:`plain`: '\\minus 0.25', '1{,}000'."""
    text = _rounded(value, digits)
    if text is None:
        return "n/a"
    text = text.replace(",", "{,}")
    return r"\minus " + text[1:] if text.startswith("-") else text  # a minus sign in text and math alike


def scientific(value: float, digits: int = 1) -> str:
    """A small positive number for pdflatex's math mode: 3.2e-07 → '3.2\times10^{-7}'."""
    mantissa, exponent = f"{value:.{digits}e}".split("e")
    return rf"{mantissa}\times10^{{{int(exponent)}}}"


def p_clause(value) -> str:
    """'p = 0.012' or 'p < 0.001', for prose."""
    text = p_value(value)
    return f"p {text[0]} {text[1:]}" if text.startswith("<") else f"p = {text}"


def p_value(value) -> str:
    """A p-value: three decimals, or '<0.001' (the same in both scripts)."""
    if value is None:
        return "n/a"
    return "<0.001" if value < 0.001 else f"{value:.3f}"


def percent(share, digits: int = 0, *, latex: bool = False) -> str:
    """A share (0.42) as a percent without its sign ('42'), in either script."""
    value = None if share is None else 100 * share
    return tex(value, digits) if latex else plain(value, digits)


def interval(values, digits: int = 2) -> str:
    """[low, high] for Markdown and prose."""
    low, high = values
    return f"[{plain(low, digits)}, {plain(high, digits)}]"


def effect(estimate, interval, digits: int = 2) -> str:
    """An effect and its interval, every sign written: '+0.12 [−0.30, +0.50]'."""
    low, high = interval
    return f"{signed(estimate, digits)} [{signed(low, digits)}, {signed(high, digits)}]"


def percent_interval(values, digits: int = 0) -> str:
    """[low, high] of two shares, as percents without their sign."""
    low, high = values
    return f"[{percent(low, digits)}, {percent(high, digits)}]"
