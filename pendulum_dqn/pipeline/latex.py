"""Text for pdflatex: macro names and escaped docstrings. Numbers are written by analysis/numbers.py."""

from __future__ import annotations

import re


def macro_name(*parts: str) -> str:
    """'no-replay', 'final_discounted', 'mean' → 'NoReplayFinalDiscountedMean' (letters only)."""
    words = re.split(r"[^A-Za-z0-9]+", " ".join(parts))
    numbers = {"0": "Zero", "1": "One", "2": "Two", "3": "Three", "4": "Four", "5": "Five", "6": "Six",
               "7": "Seven", "8": "Eight", "9": "Nine"}
    name = "".join(w[:1].upper() + w[1:] for w in words if w)
    return "".join(numbers.get(c, c) for c in name)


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
