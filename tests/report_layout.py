"""The report's layout, read from a built PDF and LaTeX's own records (.aux and .log): the page
limits, the blank pages, where each float lands against its first citation, the printed size of
every figure's text, the abstract's length and the references' order. ``layout_problems`` lists
every breach, for the smoke build and for a full one alike."""

from __future__ import annotations

import re
import subprocess
import tempfile
import zlib
from pathlib import Path

import numpy as np

MAX_BODY_PAGES = 8
"""The body, up to the page where the appendices begin."""
MAX_PAGES = 11
MAX_BLANK = 0.40
"""No page but the last may be more than this share blank."""
MAX_FLOAT_DRIFT = 1
"""Pages a float may land after its first citation; none may land before it."""
MIN_TEXT_PT = 7.0
"""The smallest text any figure may print, in points, at the width LaTeX gives it."""
MAX_ABSTRACT_WORDS = 200


def page_texts(pdf: Path) -> list[str]:
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True, text=True, check=True).stdout
    return text.split("\f")[:-1]  # pdftotext ends every page with a form feed


def blank_run_share(empty_rows: np.ndarray, min_run: int) -> float:
    """The share of rows that lie in runs of at least ``min_run`` consecutive empty rows."""
    blank, run = 0, 0
    for empty in [*empty_rows, False]:
        if empty:
            run += 1
        else:
            blank += run if run >= min_run else 0
            run = 0
    return blank / len(empty_rows)


def blank_shares(pdf: Path, pages: int) -> list[float]:
    """Per page, the share of the text block's height (both columns averaged) left blank: rows
    without ink in runs taller than two lines of text (so the space between lines does not
    count), from a 40 dpi greyscale rendering (pdftoppm)."""
    from PIL import Image

    shares = []
    with tempfile.TemporaryDirectory() as folder:
        subprocess.run(["pdftoppm", "-r", "40", "-gray", "-png", str(pdf), f"{folder}/page"], check=True)
        for path in sorted(Path(folder).glob("page-*.png"))[:pages]:
            ink = np.asarray(Image.open(path).convert("L")) < 200  # (H, W)
            height, width = ink.shape
            top, bottom = int(0.07 * height), int(0.92 * height)  # IEEEtran's text block on US letter
            left, middle, right = int(0.07 * width), width // 2, int(0.93 * width)
            columns = [ink[top:bottom, left:middle], ink[top:bottom, middle:right]]
            shares.append(float(np.mean([blank_run_share(~column.any(axis=1), min_run=14) for column in columns])))
    return shares


def labels(aux: str) -> dict[str, tuple[str, int]]:
    """Each label → (its number as printed, its page), from the .aux file, in the document's order."""
    return {label: (number, int(page)) for label, number, page in
            re.findall(r"\\newlabel\{([\w:-]+)\}\{\{([^}]*)\}\{(\d+)\}", aux)}


def pdf_font_sizes(path: Path) -> tuple[float, list[float]]:
    """A one-page PDF's width in points and the size of every font it sets text in (``Tf``), read
    from its content streams (matplotlib writes each text with its own ``Tf``)."""
    data = path.read_bytes()
    box = re.search(rb"/MediaBox\s*\[\s*([\d.-]+)\s+([\d.-]+)\s+([\d.-]+)\s+([\d.-]+)\s*\]", data)
    width = float(box.group(3)) - float(box.group(1))
    sizes = []
    for stream in re.finditer(rb"stream\r?\n(.*?)\r?\nendstream", data, re.S):
        try:
            content = zlib.decompress(stream.group(1))
        except zlib.error:
            content = stream.group(1)
        sizes += [float(size) for size in re.findall(rb"([\d.]+)\s+Tf\b", content)]
    return width, sizes


def figure_text_sizes(log: str, figures: Path) -> dict[str, float]:
    """Each figure the report includes → its smallest text in points as printed: the smallest font
    size in its PDF times the width LaTeX printed it at (the log's FIGURE-WIDTH lines, which the
    report's \\figurefile writes) over the PDF's own width."""
    printed = {}
    for name, width in re.findall(r"FIGURE-WIDTH (\S+) ([\d.]+)pt", log):
        natural, sizes = pdf_font_sizes(figures / name)
        printed_bp = float(width) * 72 / 72.27  # LaTeX's points are 1/72.27 in, the PDF's 1/72 in
        printed[name] = min(sizes) * printed_bp / natural if sizes else float("inf")
    return printed


def abstract_words(first_page: str) -> int:
    """The abstract's words on the first page, from 'Abstract—' to the introduction's heading. The
    abstract sits in the left column, so the page is read without its layout."""
    match = re.search(r"Abstract\W+(.*?)\n\s*I\.\s+I\s?NTRODUCTION", first_page, flags=re.S)
    return len(match.group(1).split()) if match else -1


def citation_order_problems(aux: str) -> list[str]:
    """The references must be numbered in the order of their first citation."""
    cited = list(dict.fromkeys(key for group in re.findall(r"\\citation\{([^}]*)\}", aux)
                               for key in group.split(",")))
    numbers = dict(re.findall(r"\\bibcite\{([^}]*)\}\{(\d+)\}", aux))
    return [f"reference {key} is [{numbers.get(key)}], cited {rank}th"
            for rank, key in enumerate(cited, 1) if numbers.get(key) != str(rank)]


def layout_problems(build: Path) -> list[str]:
    """Every breach of the report's layout in a build's PDF (build/report/main.pdf and its latex/)."""
    pdf = build / "report" / "main.pdf"
    latex = build / "report" / "latex"
    aux, log = (latex / "main.aux").read_text(), (latex / "main.log").read_text(errors="replace")
    texts = page_texts(pdf)
    problems = [f"{len(texts)} pages, more than {MAX_PAGES}"] if len(texts) > MAX_PAGES else []
    found = labels(aux)
    appendix = next((page for label, (_, page) in found.items() if label.startswith("app:")), None)
    if appendix is None or appendix > MAX_BODY_PAGES:
        problems.append(f"the appendices begin on page {appendix}: the body is more than {MAX_BODY_PAGES} pages")
    problems += [f"page {page} is {100 * share:.0f}% blank" for page, share in
                 enumerate(blank_shares(pdf, len(texts) - 1), 1) if share > MAX_BLANK]
    floats = {label: entry for label, entry in found.items() if label.startswith(("fig:", "tab:"))}
    if len(floats) < 5:
        problems.append(f"only {len(floats)} floats found in the .aux")
    for label, (number, page) in floats.items():
        # a figure's caption begins "Fig. N." on its own page; a table's reads "TABLE N" (text says "Table N")
        pattern = rf"Fig\. {number}(?!\d)" if label.startswith("fig") else rf"Table {number}(?![IVX\d])"
        mentions = [len(re.findall(pattern, text)) - (label.startswith("fig") and p == page)
                    for p, text in enumerate(texts, 1)]
        cited = [p for p, count in enumerate(mentions, 1) if count > 0]
        if not cited:
            problems.append(f"{label} is never cited")
        elif not 0 <= page - cited[0] <= MAX_FLOAT_DRIFT:
            problems.append(f"{label} is on page {page}, first cited on page {cited[0]}")
    problems += [f"{name} prints text at {size:.1f} pt" for name, size in
                 figure_text_sizes(log, build / "figures").items() if size < MIN_TEXT_PT - 1e-6]
    raw_first = subprocess.run(["pdftotext", "-l", "1", str(pdf), "-"], capture_output=True, text=True,
                               check=True).stdout
    words = abstract_words(raw_first)
    if not 0 < words <= MAX_ABSTRACT_WORDS:
        problems.append(f"the abstract has {words} words (at most {MAX_ABSTRACT_WORDS})")
    return problems + citation_order_problems(aux)
