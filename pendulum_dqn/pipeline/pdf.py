"""The report's PDF: latexmk on report/main.tex with the generated inputs, built aside and renamed
into place, reproducibly (SOURCE_DATE_EPOCH)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

from .errors import PipelineError
from .run_store import PACKAGE

REPORT = PACKAGE.parent / "report"
TEX_PACKAGES = "latexmk texlive-latex-recommended texlive-publishers texlive-fonts-recommended"


def build_pdf(build: Path) -> Path:
    """latexmk on report/main.tex, finding the generated inputs through TEXINPUTS."""
    if shutil.which("latexmk") is None or shutil.which("pdflatex") is None:
        raise PipelineError(f"latexmk and pdflatex are needed for the PDF; on Debian: apt-get install {TEX_PACKAGES}")
    out = build / "report"
    latex = out / "latex"  # pdflatex writes the PDF as it goes: build aside, then rename into place
    latex.mkdir(parents=True, exist_ok=True)
    environment = dict(os.environ, TEXINPUTS=f"{build / 'results'}:{build / 'figures'}:",
                       SOURCE_DATE_EPOCH=os.environ.get("SOURCE_DATE_EPOCH", "0"), FORCE_SOURCE_DATE="1")
    completed = subprocess.run(["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error", f"-outdir={latex}",
                                "main.tex"], cwd=REPORT, env=environment, capture_output=True, text=True)
    if completed.returncode != 0:
        tail = "\n".join(completed.stdout.splitlines()[-25:])
        raise PipelineError(f"latexmk failed (exit {completed.returncode}); log: {latex / 'main.log'}\n{tail}")
    os.replace(latex / "main.pdf", out / "main.pdf")
    return out / "main.pdf"


OVERFULL = re.compile(r"^Overfull \\[hv]box \(([\d.]+)pt too (?:wide|high)\)(.*)$", re.MULTILINE)


def overfull_boxes(log: str, tolerance_pt: float = 1.0) -> list[str]:
    """The overfull boxes of a LaTeX log wider (or higher) than ``tolerance_pt``, each as its log line:
    a table or a line of text that leaves the text block."""
    return [match.group(0) for match in OVERFULL.finditer(log) if float(match.group(1)) > tolerance_pt]
