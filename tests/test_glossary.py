"""The README's glossary stays true: each word names one thing, which exists.

For every row of the table under "Words that name one thing each": every file, module, symbol or
attribute it cites (in what the word means and in what it does not) exists, and no module of the
package or the tests is named by the word itself (``tables.py`` for *table*) outside the things the
word means, so that the word in a file name cannot mean the other thing.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pendulum_dqn"
SOURCE = "\n".join(path.read_text() for path in sorted(PACKAGE.rglob("*.py")))


def glossary() -> list[tuple[list[str], str, str]]:
    """(the words, what they mean, what they do not) of each row of the README's glossary."""
    text = (ROOT / "README.md").read_text()
    table = text.split("Words that name one thing each:", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| *")]
    entries = []
    for row in rows:
        word, means, not_ = (cell.strip() for cell in row.strip("|").split("|"))
        entries.append((re.findall(r"\*([^*]+)\*", word), means, not_))
    return entries


def cited(text: str) -> list[str]:
    return re.findall(r"`([^`]+)`", text)


def exists(name: str) -> bool:
    """Whether a cited path (agent/reference.py, training/native/), dotted name (agent.config.VARIANTS)
    or attribute (RunSpec.group, Kernel.parameter_blocks) names something in the repository."""
    if "/" in name or name.endswith(".py"):
        return any((base / name).exists() for base in (ROOT, PACKAGE))
    parts = name.split(".")
    if parts[0][:1].isupper():  # Class.attribute
        return bool(re.search(rf"^class {parts[0]}\b", SOURCE, re.M)) and bool(re.search(rf"\b{parts[1]}\b", SOURCE))
    for split in range(len(parts), 0, -1):
        try:
            value = importlib.import_module("pendulum_dqn." + ".".join(parts[:split]))
        except ImportError:
            continue
        try:
            for attribute in parts[split:]:
                value = getattr(value, attribute)
        except AttributeError:
            return False
        return True
    return False


def dotted(name: str) -> str:
    """agent/reference.py, training/native/ and agent.factors.FACTORS as dotted names."""
    return name.removesuffix(".py").strip("/").replace("/", ".")


ENTRIES = glossary()


def test_the_glossary_is_there():
    words = {word for entry in ENTRIES for word in entry[0]}
    assert {"kernel", "reference", "table", "layout", "variant", "phase 2"} <= words, words


@pytest.mark.parametrize("words, means, not_", ENTRIES, ids=[", ".join(entry[0]) for entry in ENTRIES])
def test_every_word_names_one_thing_that_exists(words, means, not_):
    missing = [name for name in cited(means) + cited(not_) if not exists(name) and not re.fullmatch(r"[\w-]+", name)]
    assert not missing, f"the glossary cites what is not there: {missing}"
    homes = [dotted(name) for name in cited(means)]
    for word in words:
        stems = {word.replace(" ", "_"), word.replace(" ", "_") + "s"}
        named = [dotted(str(path.relative_to(PACKAGE if base == PACKAGE else ROOT)))
                 for base in (PACKAGE, ROOT / "tests") for path in base.rglob("*.py") if path.stem in stems]
        strays = [module for module in named
                  if not any(home == module or home.startswith(module + ".") or module.startswith(home + ".")
                             for home in homes)]
        assert not strays, f"{strays} are named *{word}* but are not what the glossary says it means ({means})"
