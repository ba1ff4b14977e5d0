"""What an executed notebook must not show a student: an error or a warning, a path of the machine
that built it, or a float printed with more digits than it means.

Not a test module (no ``test_`` prefix): tests/test_pipeline.py holds the smoke build's notebooks
to it, tests/test_executed_notebooks.py a full build's.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ABSOLUTE_PATH = re.compile(r"(?<![\w.~])/(?:tmp|home|root|work|check|usr|var|opt|mnt|srv)/")
"""A path from the root of a machine's file system, as papermill's injected parameters once showed."""
FLOAT = re.compile(r"(?<![\w.])[-−]?(\d+)\.(\d+)(?![\w.])")
"""A decimal in text (not a version like 2.13.0, nor a part of a name)."""
SIGNIFICANT_DIGITS = 4


def significant_digits(whole: str, fraction: str) -> int:
    """Of a decimal written whole.fraction: 12.345 → 5, 0.0123 → 3, 100.00 → 5."""
    digits = (whole + fraction).lstrip("0")
    return len(digits) if digits else 1


def texts(cell: dict) -> list[str]:
    """What a code cell shows as text: streams, Markdown and plain-text results (not images, not HTML)."""
    shown = []
    for output in cell.get("outputs", []):
        if output.get("output_type") == "stream":
            shown.append("".join(output.get("text", "")))
        for kind in ("text/markdown", "text/plain"):
            value = output.get("data", {}).get(kind)
            if value is not None and not (kind == "text/plain" and "text/markdown" in output.get("data", {})):
                shown.append("".join(value))
    return shown


def notebook_problems(path: Path) -> list[str]:
    """Every problem of the executed notebook at ``path``, as 'cell N: what'."""
    problems = []
    cells = json.loads(Path(path).read_text())["cells"]
    for index, cell in enumerate(cells):
        if cell["cell_type"] != "code":
            continue
        where = f"{path.name} cell {index}"
        source = "".join(cell.get("source", ""))
        if ABSOLUTE_PATH.search(source):
            problems.append(f"{where}: an absolute path in its source: {ABSOLUTE_PATH.search(source).group(0)}")
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                problems.append(f"{where}: {output.get('ename')}: {output.get('evalue')}")
            if output.get("output_type") == "stream" and output.get("name") == "stderr":
                problems.append(f"{where}: writes to stderr: {''.join(output.get('text', ''))[:200]!r}")
        for text in texts(cell):
            if ABSOLUTE_PATH.search(text):
                problems.append(f"{where}: shows an absolute path: {text[:120]!r}")
            long = [match.group(0) for match in FLOAT.finditer(text)
                    if significant_digits(match.group(1), match.group(2)) > SIGNIFICANT_DIGITS]
            if long:
                problems.append(f"{where}: floats with more than {SIGNIFICANT_DIGITS} significant digits: {long[:5]}")
    return problems
