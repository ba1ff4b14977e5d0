"""A full build's executed notebooks, read as a student opens them (tests/notebook_outputs.py), and
the reader itself on small cases."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .notebook_outputs import notebook_problems, significant_digits

ROOT = Path(__file__).resolve().parents[1]
EXECUTED = sorted((ROOT / "build" / "notebooks").glob("0*.ipynb"))


@pytest.mark.skipif(not EXECUTED, reason="no build here: `nox -s reproduce` writes build/notebooks")
@pytest.mark.parametrize("path", EXECUTED, ids=lambda path: path.stem)
def test_an_executed_notebook_shows_no_error_warning_path_or_long_float(path):
    assert notebook_problems(path) == []


def test_significant_digits():
    assert [significant_digits(*text.split(".")) for text in ("12.345", "0.0123", "100.00", "0.50", "0.0")] == \
        [5, 3, 5, 2, 1]


def test_the_reader_finds_each_problem(tmp_path):
    def cell(source="", outputs=()):
        return {"cell_type": "code", "source": source, "outputs": list(outputs)}

    notebook = {"cells": [
        cell('study_dir = "/tmp/build/runs"'),
        cell(outputs=[{"output_type": "error", "ename": "ValueError", "evalue": "bad"}]),
        cell(outputs=[{"output_type": "stream", "name": "stderr", "text": "UserWarning: careful"}]),
        cell(outputs=[{"output_type": "display_data", "data": {"text/markdown": "the mean is 12.3456"}}]),
        cell(outputs=[{"output_type": "stream", "name": "stdout", "text": "torch 2.13.0, score 12.34, p 0.012"}]),
        {"cell_type": "markdown", "source": "/tmp/ in prose is the author's"},
    ]}
    path = tmp_path / "n.ipynb"
    path.write_text(json.dumps(notebook))
    problems = notebook_problems(path)
    assert [problem.split(":")[0] for problem in problems] == ["n.ipynb cell 0", "n.ipynb cell 1", "n.ipynb cell 2",
                                                               "n.ipynb cell 3"], problems
