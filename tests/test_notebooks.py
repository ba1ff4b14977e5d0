"""The notebooks' declared files and their kernels: each notebook of ``reproduce`` reads and writes
the build files pipeline/notebooks.py declares for it, is given only declared build folders, and
runs on a kernel that does not warn about TCP without encryption."""

import ast
import importlib
import inspect
import json
import re
from pathlib import Path

import jupytext
import pytest

from pendulum_dqn.pipeline import errors, notebooks, report_inputs, study_definition

LOADERS = {"load": "/", "sweep_cells": "/", "load_optimal": "", "load_finite_horizon": "", "load_extension": "/"}
"""Calls whose first argument is a build path the notebook reads: Study.load, sweep_cells and
load_extension read a folder, load_optimal and load_finite_horizon a file."""
READERS = {"read_text", "read_bytes", "open"}
"""Methods of a path that read it."""


def _imported_strings(tree: ast.Module) -> dict[str, str]:
    """The package's string constants a notebook imports (``GROUP``, ``Q_LEARNING``), by local name."""
    values = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pendulum_dqn"):
            module = importlib.import_module(node.module)
            for alias in node.names:
                value = getattr(module, alias.name, None)
                if isinstance(value, str):
                    values[alias.asname or alias.name] = value
    return values


def _text(node: ast.AST, names: dict) -> str | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.Name):
        return names.get(node.id)
    if isinstance(node, ast.JoinedStr):
        parts = [_text(part.value if isinstance(part, ast.FormattedValue) else part, names) for part in node.values]
        return None if None in parts else "".join(parts)
    return None


def _build_path(node: ast.AST, run: notebooks.NotebookRun, names: dict) -> str | None:
    """The build path (relative to the build folder) an expression of the notebook names, if any:
    a path parameter, ``Path(parameter)``, or either ``/`` a string."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "Path" and node.args:
        return _build_path(node.args[0], run, names)
    if isinstance(node, ast.Name):
        return run.folders.get(node.id)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
        folder, name = _build_path(node.left, run, names), _text(node.right, names)
        return None if folder is None or name is None else f"{folder}/{name}"
    return None


WRITERS = {"write_report_inputs": report_inputs.REPORT_FILES, "write_gap_inputs": report_inputs.GAP_FILES}
"""pipeline/report_inputs.py's writers: a call with a results folder writes the files each lists."""


def scanned_files(run: notebooks.NotebookRun) -> tuple[set[str], set[str]]:
    """The build paths a notebook's source reads (by LOADERS and READERS) and writes (every other
    call's argument that names a file or a file stem under a path parameter's folder)."""
    tree = ast.parse((notebooks.NOTEBOOKS / run.source).read_text())
    names = {**_imported_strings(tree), **{k: v for k, v in run.fixed.items() if isinstance(v, str)}}
    reads, writes = set(), set()
    for call in (node for node in ast.walk(tree) if isinstance(node, ast.Call)):
        name = call.func.attr if isinstance(call.func, ast.Attribute) else getattr(call.func, "id", "")
        if name in LOADERS and call.args and (path := _build_path(call.args[0], run, names)) is not None:
            reads.add(path + LOADERS[name])
        elif name in READERS and isinstance(call.func, ast.Attribute) and \
                (path := _build_path(call.func.value, run, names)) is not None:
            reads.add(path)
        elif name == "report_summary" and len(call.args) == 3:  # report_inputs: two results and a baseline
            folder = _build_path(call.args[1], run, names)
            reads.update([*(f"{folder}/{file}" for file in report_inputs.SUMMARY_READS),
                          _build_path(call.args[2], run, names)])
        elif name in WRITERS and call.args and (folder := _build_path(call.args[0], run, names)) is not None:
            writes.update(f"{folder}/{file}" for file in WRITERS[name])  # report_inputs' files, as it lists them
        elif name != "Path":
            for argument in [*call.args, *(keyword.value for keyword in call.keywords)]:
                path = _build_path(argument, run, names)
                if path is not None and "/" in path:  # a file or a stem, not a folder the notebook lists
                    writes.add(path)
    return reads, writes


def _covers(stem: str, path: str) -> bool:
    """Whether ``path`` is the file ``stem`` or one written from it (figures' stem.pdf, policy_figures' stem-*)."""
    return path == stem or path.startswith((f"{stem}.", f"{stem}-"))


@pytest.mark.parametrize("run", notebooks.NOTEBOOK_RUNS, ids=lambda run: run.name)
def test_each_notebook_reads_and_writes_what_the_table_declares(run):
    reads, writes = scanned_files(run)
    assert reads == set(run.reads), f"{run.source} reads {sorted(reads)}; pipeline/notebooks.py declares " \
                                    f"{sorted(run.reads)}"
    assert writes, run.source
    for stem in writes:
        assert any(_covers(stem, path) for path in run.writes), f"{run.source} writes {stem}*, undeclared"
    for path in run.writes:
        assert any(_covers(stem, path) for stem in writes), f"{run.name} is declared to write {path}, which " \
                                                            "its source does not"


@pytest.mark.parametrize("run", notebooks.NOTEBOOK_RUNS, ids=lambda run: run.name)
def test_every_build_folder_a_notebook_declares_is_a_parameter_it_is_given(run):
    """A notebook's parameter whose default is a ../build/ path that reproduce did not set would read
    the repository's build folder, whatever the build reproduce writes."""
    cell, = [cell for cell in jupytext.read(notebooks.NOTEBOOKS / run.source).cells
             if "parameters" in cell.metadata.get("tags", [])]
    defaults = {target.id: node.value.value for node in ast.parse(cell.source).body if isinstance(node, ast.Assign)
                for target in node.targets if isinstance(node.value, ast.Constant)}
    build_paths = {name for name, value in defaults.items() if isinstance(value, str) and value.startswith("../build")}
    assert build_paths == set(run.folders), run.source
    assert set(run.fixed) | set(run.folders) <= set(defaults), run.source


def test_every_path_parameter_of_a_run_is_declared(tmp_path):
    build = tmp_path.resolve()
    for _, name, parameters in notebooks.notebook_runs(build, study_definition.SMOKE):
        reads, writes = notebooks.declared_files(name, parameters, build)
        assert writes, name
        for value in parameters.values():
            if isinstance(value, str) and Path(value).is_relative_to(build):
                folder = Path(value).relative_to(build).as_posix() + "/"
                assert any(path.startswith(folder) for path in reads + writes), (name, value)
    with pytest.raises(errors.PipelineError, match=r"notebook 02_agent: parameter 'secret_dir' .* declares no file "
                                                   r"of secret/"):
        notebooks.declared_files("02_agent", {"figures_dir": str(build / "figures"),
                                              "secret_dir": str(build / "secret")}, build)


NOTEBOOK = """# %% tags=["parameters"]
count = 3

# %%
count * 2
"""


def test_a_notebook_runs_without_the_tcp_encryption_warning(tmp_path, capfd):
    source = tmp_path / "tiny.py"
    source.write_text(NOTEBOOK)
    notebooks.execute_notebook(source, tmp_path / "tiny.ipynb", {"count": 4})
    console = "".join(capfd.readouterr())
    assert "without encryption" not in console, console
    assert "TCP" not in console, console
    executed = jupytext.read(tmp_path / "tiny.ipynb")
    assert executed.cells[-1].outputs[0]["data"]["text/plain"] == "8"
    assert not list(tmp_path.glob("kernel-*")), "IPC sockets left beside the notebook"


def test_a_finished_notebook_s_kernel_is_shut_down_without_an_interrupt(monkeypatch):
    """jupyter_client interrupts a kernel before shutting it down; a SIGINT that lands while the idle
    kernel handles a message prints "KeyboardInterrupt caught in kernel." The notebooks' manager
    skips that interrupt, and only that one."""
    import asyncio

    from jupyter_client.manager import KernelManager

    from pendulum_dqn.pipeline.jupyter_kernel import FinishedNotebookKernelManager

    interrupted = []

    async def interrupt(self):
        interrupted.append(self.shutting_down)

    monkeypatch.setattr(KernelManager, "_async_interrupt_kernel", interrupt)
    manager = FinishedNotebookKernelManager()
    asyncio.run(manager._async_interrupt_kernel())
    manager.shutting_down = True
    asyncio.run(manager._async_interrupt_kernel())  # what shutdown_kernel calls
    assert interrupted == [False]
    assert notebooks.KERNEL_MANAGER == f"{FinishedNotebookKernelManager.__module__}.FinishedNotebookKernelManager"


def test_every_ablation_variant_says_what_it_removes_and_what_to_expect():
    """04_ablation prints its variant's why before its results (the executed notebooks are read by
    tests/test_pipeline.py); every variant has one."""
    from pendulum_dqn.agent.config import VARIANTS
    from pendulum_dqn.analysis.narration import VARIANT_WHY, variant_why

    assert set(VARIANT_WHY) == set(VARIANTS)
    assert all(len(parts) == 4 and all(parts) for parts in VARIANT_WHY.values())
    source = (notebooks.NOTEBOOKS / "04_ablation.py").read_text()
    assert source.index("narration.variant_why(variant)") < source.index("ablation_summaries(study)[variant]")
    assert "What to expect" in variant_why("no-replay") and "Where to look" in variant_why("no-replay")


def test_the_value_bound_sentence_names_overestimation_only_above_the_bound():
    import numpy as np

    from pendulum_dqn.analysis.narration import bound_sentence

    assert "overestimates there" in bound_sentence(np.array([[1.0, 20.79]]), 0.95)
    below = bound_sentence(np.array([[1.0, 12.0]]), 0.95)
    assert "stays below 20" in below and "double DQN" not in below


def test_each_notebook_lists_where_every_sentence_function_it_calls_is_defined():
    """One cell tagged "rules" lists, with its file and line, each sentence function the notebook's other cells
    call, so that a reader can find how a generated sentence chooses its words."""
    from pendulum_dqn.analysis import narration

    for source in sorted(notebooks.NOTEBOOKS.glob("0*.py")):
        cells = [cell for cell in jupytext.read(source).cells if cell.cell_type == "code"]
        rules = [cell.source for cell in cells if "rules" in cell.metadata.get("tags", [])]
        story = "\n".join(cell.source for cell in cells if "rules" not in cell.metadata.get("tags", []))
        called = set(re.findall(r"\b((?:narration|findings|results_page)\.\w+)\(", story))
        called -= {"narration.sentence_index", "narration.sentence_source", "narration.readable",
                   "narration.listed"}  # words, not readings
        assert called, source.name
        assert len(rules) == 1, source.name
        assert sorted(called) == sorted(re.findall(r"\b(?:narration|findings|results_page)\.\w+", rules[0])[1:]), \
            source.name
    line = inspect.getsourcelines(narration.torque_sentence)[1]
    assert narration.sentence_index(narration.torque_sentence) == (
        f"- `narration.torque_sentence` (pendulum_dqn/analysis/narration.py, line {line}): How much of a torque map "
        "(n_thetadot, n_theta) in N·m lies at either limit (where a bang-bang policy mostly is) and at zero.")
    assert "def torque_sentence(" in narration.sentence_source(narration.torque_sentence)


def test_no_notebook_defines_a_function_or_a_class():
    """A notebook narrates and computes in view; what it would define belongs in the package, tested."""
    for source in sorted(notebooks.NOTEBOOKS.glob("0*.py")):
        tree = ast.parse(source.read_text())
        defined = [node.name for node in ast.walk(tree)
                   if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
        assert defined == [], f"{source.name} defines {defined}"


def test_no_notebook_reads_what_a_later_numbered_one_writes():
    """The numbering is the learning path and the order of the data: a notebook reads only the
    training, the baselines and what an earlier-numbered notebook writes."""
    number = {run.name: int(run.name[:2]) for run in notebooks.NOTEBOOK_RUNS}
    assert list(number.values()) == sorted(number.values())
    for reader in notebooks.NOTEBOOK_RUNS:
        for writer in notebooks.NOTEBOOK_RUNS:
            if number[writer.name] > number[reader.name]:
                assert not set(reader.reads) & set(writer.writes), f"{reader.name} reads {writer.name}'s files"


def test_the_build_s_values_replace_the_defaults_in_the_one_parameters_cell(tmp_path):
    """An executed notebook has one parameters cell, with the values its build ran and the source's
    comments: no second, injected cell a reader must know overrides the first."""
    source = tmp_path / "tiny.py"
    source.write_text(NOTEBOOK.replace("count = 3", "count = 3  # how many (θ, θ̇) pairs"))
    notebooks.execute_notebook(source, tmp_path / "tiny.ipynb", {"count": 4})
    cells = json.loads((tmp_path / "tiny.ipynb").read_text())["cells"]
    assert not [cell for cell in cells if "injected-parameters" in cell["metadata"].get("tags", [])]
    parameters, = [cell for cell in cells if "parameters" in cell["metadata"].get("tags", [])]
    assert "".join(parameters["source"]) == "count = 4  # how many (θ, θ̇) pairs"
    outputs, = [cell["outputs"] for cell in cells if "count * 2" in "".join(cell["source"])]
    assert "".join(outputs[0]["data"]["text/plain"]) == "8"  # the rest of the notebook as papermill wrote it


def test_a_parameters_cell_takes_each_value_in_place_with_its_layout_and_comments():
    defaults = ('variant = "standard"\nsizes = [5,\n         10]  # seeds per draw\n\n# rest\nflag = True  # θ\n'
                'kept = 1')
    injected = '# Parameters\nvariant = "no-replay"\nsizes = [5, 10, 15]\nflag = False\nextra = "x"\n'
    assert notebooks.with_values(defaults, injected) == (
        'variant = "no-replay"\nsizes = [5, 10, 15]  # seeds per draw\n\n# rest\nflag = False  # θ\nkept = 1'
        '\nextra = "x"')


def test_the_later_ablation_copies_point_to_the_first_for_the_text_all_four_share():
    copies = [notebooks.ablation_notebook(variant) for variant in notebooks.VARIANTS]
    assert notebooks.shared_text_copy(copies[0]) is None and notebooks.shared_text_copy("05_gap_study") is None
    assert {notebooks.shared_text_copy(name) for name in copies[1:]} == {copies[0]}


def test_abridging_keeps_headings_and_code_and_points_to_the_copy_that_holds_the_text():
    import nbformat

    document = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("## Learning curves\n\nA long explanation.", metadata={"tags": ["shared"]}),
        nbformat.v4.new_markdown_cell("A paragraph with no heading.", metadata={"tags": ["shared"]}),
        nbformat.v4.new_markdown_cell("## Try it\n\nKept: not shared."),
        nbformat.v4.new_code_cell("x = 1", metadata={"tags": ["shared"]})])
    notebooks.abridge_shared_text(document, "04a_ablation-standard")
    first, second, kept, code = (cell.source for cell in document.cells)
    assert first == ("## Learning curves\n\n*Explained in `04a_ablation-standard`, under the same heading: the "
                     "copies share this text.*")
    assert "A paragraph" not in second and "at this point" in second
    assert kept == "## Try it\n\nKept: not shared." and code == "x = 1"


def test_the_ablation_source_tags_its_shared_explanations_and_no_code():
    cells = jupytext.read(notebooks.NOTEBOOKS / "04_ablation.py").cells
    shared = [cell for cell in cells if notebooks.SHARED_TAG in cell.metadata.get("tags", [])]
    assert shared and all(cell.cell_type == "markdown" for cell in shared)
    assert not any("Try it" in cell.source or "Exercises" in cell.source for cell in shared)
