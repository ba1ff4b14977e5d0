"""The package's layout: one subpackage per part, imports that run one way, a small public face."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pendulum_dqn"
PARTS = ("env", "agent", "training", "storage", "analysis", "baselines", "pipeline")
"""The parts in the order the notebooks tell them; a part may import only the parts before it."""


def part_of(module: str) -> str | None:
    """The part of a dotted module name inside the package (``training.native.bindings`` → ``training``)."""
    head = module.split(".")[0]
    return head if head in PARTS else None


def imported_modules(path: Path, root: Path) -> list[tuple[int, str]]:
    """(line, dotted module relative to the package) of every package import in ``path``,
    relative or absolute, at the top level or inside a function."""
    package = path.relative_to(root).parts[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(package[: len(package) - (node.level - 1)])
                target = base + (node.module.split(".") if node.module else [])
                if node.module is None:  # from . import x, y: each name is a module
                    found += [(node.lineno, ".".join(target + [alias.name])) for alias in node.names]
                    continue
                found.append((node.lineno, ".".join(target)))
            elif node.module and node.module.startswith("pendulum_dqn."):
                found.append((node.lineno, node.module.removeprefix("pendulum_dqn.")))
        elif isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.removeprefix("pendulum_dqn."))
                      for alias in node.names if alias.name.startswith("pendulum_dqn.")]
    return found


def upward_imports(root: Path = PACKAGE) -> list[str]:
    """Every import from a part into a part listed after it, as 'file:line: a → b'."""
    problems = []
    for path in sorted(root.rglob("*.py")):
        source = part_of(".".join(path.relative_to(root).parts))
        if source is None:  # the package's own __init__ and __main__ sit above every part
            continue
        for line, module in imported_modules(path, root):
            target = part_of(module)
            if target is not None and PARTS.index(target) > PARTS.index(source):
                problems.append(f"{path.relative_to(root)}:{line}: {source} → {target} ({module})")
    return problems


def test_imports_run_downward_only():
    assert upward_imports() == []


def test_the_checker_sees_an_upward_import(tmp_path):
    """The rule itself: a file in env that imports analysis is reported, with its line."""
    (tmp_path / "env").mkdir()
    (tmp_path / "env" / "bad.py").write_text("import math\n\n\ndef f():\n    from ..analysis import statistics\n")
    (tmp_path / "analysis").mkdir()
    (tmp_path / "analysis" / "fine.py").write_text("from ..env.bad import f\nfrom . import statistics\n")
    assert upward_imports(tmp_path) == ["env/bad.py:5: env → analysis (analysis)"]


def test_top_level_holds_only_the_package_files_and_one_folder_per_part():
    modules = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert modules == ["__init__.py", "__main__.py"]
    folders = sorted(p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__")
    assert folders == sorted(PARTS)


@pytest.mark.parametrize("part", PARTS)
def test_each_part_says_what_it_holds(part):
    docstring = ast.get_docstring(ast.parse((PACKAGE / part / "__init__.py").read_text()))
    assert docstring and len(docstring.split()) >= 15, f"{part}/__init__.py needs a docstring of what it holds"


def test_public_face():
    from pendulum_dqn import DQNConfig, RunSpec, Study, load_policy, train, variant_config

    assert variant_config("no-target", DQNConfig()).target_period == 1
    assert RunSpec("standard", 0, DQNConfig()).seed == 0
    assert callable(load_policy) and callable(train) and hasattr(Study, "load")


def listed_modules(docstring: str) -> set[str]:
    """The modules a package docstring lists: every ``name`` at the head of a '- ' line, before its colon."""
    names = set()
    for line in docstring.splitlines():
        if line.startswith("- ") and ":" in line:
            head = line[2:].split(":", 1)[0]
            names |= {part.strip().strip("`") for part in head.split(",")}
    return names


def package_contents(folder: Path) -> set[str]:
    """A package folder's modules by stem, its subpackages as 'name/', its C sources by file name
    (an editor's backup or a build product is not a module)."""
    contents = set()
    for path in folder.iterdir():
        if path.is_dir() and (path / "__init__.py").exists():
            contents.add(f"{path.name}/")
        elif path.suffix == ".py" and path.name != "__init__.py":
            contents.add(path.stem)
        elif path.suffix in (".c", ".h"):
            contents.add(path.name)
    return contents


PACKAGES = sorted(str(p.parent.relative_to(PACKAGE)) for p in PACKAGE.glob("*/**/__init__.py"))


def test_every_subpackage_is_checked():
    assert set(PARTS) <= set(PACKAGES) and "training/native" in PACKAGES


@pytest.mark.parametrize("package", PACKAGES)
def test_each_package_docstring_lists_exactly_its_modules(package):
    """So the lists cannot go stale: a module added, removed or renamed fails here until its line is."""
    docstring = ast.get_docstring(ast.parse((PACKAGE / package / "__init__.py").read_text())) or ""
    assert listed_modules(docstring) == package_contents(PACKAGE / package)


def test_the_module_list_reader(tmp_path):
    (tmp_path / "a.py").write_text("")
    (tmp_path / "a.py~").write_text("")
    (tmp_path / "b.c").write_text("")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "__init__.py").write_text("")
    (tmp_path / "__pycache__").mkdir()
    assert package_contents(tmp_path) == {"a", "b.c", "sub/"}
    assert listed_modules("Intro: ``not``.\n\n- ``a``, ``b.c``: two\n- ``sub/``: one, with ``x``: no") == {
        "a", "b.c", "sub/"}


@pytest.mark.parametrize("part", ["pipeline", "analysis"])
def test_no_function_of_the_reporting_half_is_over_60_lines(part):
    """The reporting half is read section by section: a function that grows past a screen is split."""
    long = [f"{path.name}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)"
            for path in sorted((PACKAGE / part).glob("*.py")) for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno >= 60]
    assert not long, long
