"""Numbers and text for the report and the results page: macro names, p-values, signed numbers and
escaped docstrings for pdflatex, and the same numbers for Markdown (``format_plain``), rounded alike."""

from __future__ import annotations

import math
import re


def macro_name(*parts: str) -> str:
    """'no-replay', 'final_discounted', 'mean' → 'NoReplayFinalDiscountedMean' (letters only)."""
    words = re.split(r"[^A-Za-z0-9]+", " ".join(parts))
    numbers = {"0": "Zero", "1": "One", "2": "Two", "3": "Three", "4": "Four", "5": "Five", "6": "Six",
               "7": "Seven", "8": "Eight", "9": "Nine"}
    name = "".join(w[:1].upper() + w[1:] for w in words if w)
    return "".join(numbers.get(c, c) for c in name)


MINUS = r"\providecommand{\minus}{\ensuremath{-}}"
"""What format_number writes for a negative sign: a minus in text as in math, not a hyphen."""


def format_p(value) -> str:
    """A p-value for the text: three decimals, or '< 0.001'."""
    if value is None:
        return "n/a"
    return "<0.001" if value < 0.001 else f"{value:.3f}"


def format_number(value, digits: int = 2) -> str:
    if isinstance(value, bool):
        raise TypeError("a verdict is a string (analysis.verdicts.VERDICTS), not a bool")
    if isinstance(value, int):
        return f"{value:,}".replace(",", "{,}")
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{digits}f}"
    return r"\minus " + text[1:] if text.startswith("-") else text  # a minus sign in text and math alike


def format_plain(value, digits: int = 2) -> str:
    """``format_number``'s rounding for Markdown: a Unicode minus, thousands with a comma."""
    if isinstance(value, int) and not isinstance(value, bool):
        return f"{value:,}"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{digits}f}"
    return "−" + text[1:] if text.startswith("-") else text


def plain_interval(values, digits: int = 2) -> str:
    """[low, high] for Markdown."""
    low, high = values
    return f"[{format_plain(low, digits)}, {format_plain(high, digits)}]"


LATEX_REPLACEMENTS = {"\\": r"\textbackslash{}", "_": r"\_", "%": r"\%", "&": r"\&", "#": r"\#", "$": r"\$",
                      "^": r"\^{}", "θ̇": r"$\dot\theta$", "θ": r"$\theta$", "γ": r"$\gamma$", "ε": r"$\varepsilon$",
                      "τ": r"$\tau$", "π": r"$\pi$", "α": r"$\alpha$", "β": r"$\beta$", "δ": r"$\delta$",
                      "σ": r"$\sigma$", "Δ": r"$\Delta$", "√": r"$\surd$",
                      "·": r"$\cdot$", "≥": r"$\geq$", "≤": r"$\leq$", "→": r"$\to$", "±": r"$\pm$",
                      "×": r"$\times$", "–": "--", "—": "---", "−": "$-$",
                      "“": "``", "”": "''", "’": "'"}


def latex_escape(text: str) -> str:
    """``text`` for pdflatex: specials escaped, the Greek and symbols of the docstrings in math mode."""
    text = re.sub(r":\w+:`([^`]+)`", r"\1", text)  # a docstring's Sphinx role (:func:`name`) reads as the name
    text = re.sub(r"``([^`]+)``", r"\1", text)  # reST literals read as plain words here
    text = re.sub(r'"([^"]*)"', r"``\1''", text)  # straight double quotes as TeX's opening and closing ones
    pattern = "|".join(re.escape(key) for key in sorted(LATEX_REPLACEMENTS, key=len, reverse=True))
    escaped = re.sub(pattern, lambda match: LATEX_REPLACEMENTS[match.group(0)], text)
    leftover = sorted({c for c in escaped if ord(c) > 127})
    if leftover:
        raise ValueError(f"no LaTeX for {leftover} in {text!r}: add them to LATEX_REPLACEMENTS")
    return escaped
