"""The literate notebooks: which run with which parameters and which build files each reads and
writes (:data:`NOTEBOOK_RUNS`), and running one with papermill, its parameters checked, its kernel on
Unix sockets, a failure named by notebook and cell."""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..agent.config import VARIANTS
from .errors import PipelineError
from .report_inputs import GAP_FILES, REPORT_FILES
from .run_store import PACKAGE
from .study_definition import Budget

NOTEBOOKS = PACKAGE.parent / "notebooks"
KERNEL_NAME = "pendulum-dqn"


def output_folder(folder) -> Path:
    """``folder`` (a notebook's parameter, relative to notebooks/) as a Path, created if missing: where
    the notebook writes its figures or results."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def checked_parameters(notebook: Path, parameters: dict) -> None:
    """Refuse parameters the notebook does not declare, or of another type than its default.

    papermill only warns about unknown names, and infers types only from annotations;
    here the type is that of the default value in the ``parameters`` cell.
    """
    import papermill

    declared = papermill.inspect_notebook(str(notebook))
    for name, value in parameters.items():
        if name not in declared:
            raise PipelineError(f"{notebook.name}: unknown parameter {name!r}; it declares {sorted(declared)}")
        try:
            default = ast.literal_eval(declared[name]["default"])
        except (ValueError, SyntaxError):
            continue  # a computed default: nothing to compare with
        expected = type(default)
        acceptable = (float, int) if expected is float else (expected,)
        if not isinstance(value, acceptable) or (isinstance(value, bool) and expected is not bool):
            raise PipelineError(f"{notebook.name}: parameter {name!r} must be {expected.__name__} like its "
                                f"default {default!r}, got {value!r}")


def execute_notebook(source: Path, output: Path, parameters: dict, *, kernel_name: str = KERNEL_NAME,
                     shared_text_in: str | None = None) -> None:
    """Run a py:percent notebook with papermill, in the notebook's folder, into ``output`` (.ipynb); with
    ``shared_text_in`` (another executed copy of the same source), its SHARED_TAG cells point there instead."""
    import jupytext
    import papermill

    output.parent.mkdir(parents=True, exist_ok=True)
    notebook = output.with_name(f".{output.stem}.input.ipynb")
    document = jupytext.read(source)
    if shared_text_in:
        abridge_shared_text(document, shared_text_in)
    document.metadata["kernelspec"] = {"name": kernel_name, "display_name": kernel_name, "language": "python"}
    jupytext.write(document, notebook)
    try:
        checked_parameters(notebook, parameters)
        with kernel_sockets() as config:
            papermill.execute_notebook(str(notebook), str(output), parameters=parameters, kernel_name=kernel_name,
                                       cwd=str(source.parent), progress_bar=False, config=config)
        merge_injected_parameters(output)
    except papermill.PapermillExecutionError as error:
        first_line = error.source.strip().splitlines()[0] if error.source.strip() else ""
        raise PipelineError(f"notebook {source.name} failed in code cell {source_cell_number(output, error.cell_index)}"
                            f" (starting {first_line!r}): {error.ename}: {error.evalue}; see {output}") from None
    finally:
        notebook.unlink(missing_ok=True)


SHARED_TAG = "shared"
"""The tag of a markdown cell whose text every executed copy of its notebook would repeat word for word (04's
explanations of each measure): the first copy shows it, the others its heading and a pointer to the first."""


def abridge_shared_text(document, holder: str) -> None:
    """Replace the text of each markdown cell tagged SHARED_TAG in ``document`` (an nbformat notebook) by a
    pointer to the executed copy ``holder``, keeping the cell's heading lines: a reader of several copies
    meets each explanation once, and the copies keep their own generated sentences and outputs."""
    for cell in document.cells:
        if cell.cell_type != "markdown" or SHARED_TAG not in cell.metadata.get("tags", []):
            continue
        headings = [line for line in cell.source.splitlines() if line.startswith("#")]
        where = "under the same heading" if headings else "at this point"
        cell.source = "\n\n".join([*headings, f"*Explained in `{holder}`, {where}: the copies share this text.*"])


def merge_injected_parameters(executed: Path) -> None:
    """Write the values papermill injected into the notebook's own parameters cell, in place of its
    defaults, and drop papermill's cell: a reader meets one parameters cell, with the values this
    build ran and the source's comments (04c_ablation-no-replay's says ``variant = "no-replay"``, not
    the source's default beside a second cell that overrides it). A notebook without a cell tagged
    ``parameters`` keeps papermill's cell, where papermill put it."""
    import nbformat

    from ..storage.atomic import write_text_atomically

    document = nbformat.read(executed, as_version=4)
    tagged = {tag: [cell for cell in document.cells if tag in cell.metadata.get("tags", [])]
              for tag in ("parameters", "injected-parameters")}
    if not tagged["parameters"] or not tagged["injected-parameters"]:
        return
    defaults, injected = tagged["parameters"][0], tagged["injected-parameters"][0]
    defaults.source = with_values(defaults.source, injected.source)
    document.cells = [cell for cell in document.cells if cell is not injected]
    write_text_atomically(executed, nbformat.writes(document))


def with_values(source: str, assignments: str) -> str:
    """``source`` (a parameters cell) with the value of each ``name = value`` it assigns replaced by
    the value ``assignments`` (papermill's injected cell) gives that name; its comments and layout
    kept. A name only ``assignments`` sets is added at the end."""
    values = {node.targets[0].id: ast.get_source_segment(assignments, node.value)
              for node in ast.parse(assignments).body if _assigns_one_name(node)}
    lines = source.encode().splitlines(keepends=True)  # ast's columns count UTF-8 bytes
    for node in reversed(ast.parse(source).body):  # from the end, so earlier positions stay put
        name = node.targets[0].id if _assigns_one_name(node) else None
        if name in values:
            value = node.value
            head, tail = lines[value.lineno - 1][:value.col_offset], lines[value.end_lineno - 1][value.end_col_offset:]
            lines[value.lineno - 1:value.end_lineno] = [head + values.pop(name).encode() + tail]
    merged = b"".join(lines).decode()
    return merged + "".join(f"\n{name} = {value}" for name, value in values.items())


def _assigns_one_name(node: ast.stmt) -> bool:
    return isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)


KERNEL_MANAGER = "pendulum_dqn.pipeline.jupyter_kernel.FinishedNotebookKernelManager"
"""Shuts a finished notebook's kernel down without interrupting it first (jupyter_kernel.py)."""


@contextlib.contextmanager
def kernel_sockets() -> Iterator:
    """The notebook client's configuration (papermill hands it to nbclient, which gives it to the
    KernelManager it starts, of :data:`KERNEL_MANAGER`'s class): the kernel's channels as Unix
    sockets in a new folder only this user can open (mkdtemp makes it 0700), removed with them when
    the kernel is done.

    Over TCP (jupyter_client's default) the kernel's five ports on 127.0.0.1 accept any local user's
    connection (messages without the session's HMAC key are refused, but the code and outputs are not
    encrypted), and ipykernel warns "Kernel is running over TCP without encryption" at every start;
    IPC opens no port, and ipykernel does not warn. The socket names are absolute and per kernel:
    jupyter_client's default, ``kernel-ipc-N`` in the kernel's working folder (here notebooks/), would
    be shared by notebooks run at once. On Windows, where this is untested, the kernel keeps TCP.
    """
    from traitlets.config import Config

    quiet = {"NotebookClient": {"kernel_manager_class": KERNEL_MANAGER}}
    if sys.platform == "win32":
        yield Config(quiet)
        return
    with tempfile.TemporaryDirectory(prefix="pendulum-dqn-kernel-") as folder:
        yield Config({**quiet, "KernelManager": {"transport": "ipc", "ip": str(Path(folder) / "kernel")}})


def source_cell_number(executed: Path, cell_index: int) -> int:
    """The 1-based number, among the source's code cells, of cell ``cell_index`` of the executed
    notebook (which also holds markdown cells and papermill's injected-parameters cell)."""
    import nbformat

    cells = [cell for cell in nbformat.read(executed, as_version=4).cells
             if "papermill-error-cell-tag" not in cell.metadata.get("tags", [])]  # added after the failure
    return sum(cell.cell_type == "code" and "injected-parameters" not in cell.metadata.get("tags", [])
               for cell in cells[: cell_index + 1])


@dataclasses.dataclass(frozen=True)
class NotebookRun:
    """One execution of a notebook, and the build files it reads and writes.

    Every path is relative to the build folder; one ending in ``/`` is a folder and all it holds.
    ``folders`` are its path parameters (each a build folder, given relative to notebooks/ where it runs),
    ``fixed`` its other parameters for this run, ``budget`` the :class:`Budget` fields passed as
    parameters (a dict-valued one passes its items).
    """

    source: str
    name: str
    """Of the executed copy, ``notebooks/NAME.ipynb``."""
    folders: dict[str, str]
    reads: tuple[str, ...]
    writes: tuple[str, ...]
    fixed: dict = dataclasses.field(default_factory=dict)
    budget: tuple[str, ...] = ()


def _figures(*stems: str) -> tuple[str, ...]:
    """figures.save_figure's two files for each stem."""
    return tuple(f"figures/{stem}.{suffix}" for stem in stems for suffix in ("pdf", "png"))


def _policy_figures(stem: str) -> tuple[str, ...]:
    """pipeline.policy_figures's maps, trajectory and animation."""
    return _figures(*(f"{stem}-{kind}" for kind in ("policy", "value", "visitation", "trajectory"))) + (
        f"figures/{stem}-swing.gif",)


def _results(*names: str) -> tuple[str, ...]:
    return tuple(f"results/{name}" for name in names)


TRAINED = ("runs/", "gap/", "phase2/", "confirmation/", "extension/")
"""Written by reproduce's train, confirm and (with --extend) extend stages, before the baselines and
the notebooks start; ``extension/`` may be absent."""
BASELINES = {"q-learning": ("baselines/q-learning/", "baselines/q-learning.json"),
             "optimum": ("baselines/optimal.npz", "baselines/optimum.json"),
             "finite-horizon": ("baselines/finite-horizon.npz", "baselines/finite-horizon.json")}
"""Written by each baseline's job (pipeline.baseline_store.PARTS): its files and its index."""
MAPS = ("grid_resolution", "visitation_episodes")
FIGURES = {"figures_dir": "figures"}
RESULTS = {"results_dir": "results"}

def ablation_notebook(variant: str) -> str:
    """The executed copy of 04_ablation for ``variant``: 04a_ablation-standard, 04b_ablation-no-target, and so on
    in the order of VARIANTS, so that a file browser lists standard first, the copy the others are read against."""
    return f"04{chr(ord('a') + list(VARIANTS).index(variant))}_ablation-{variant}"


NOTEBOOK_RUNS = (
    NotebookRun("01_environment.py", "01_environment", FIGURES, reads=(),
                writes=_figures("env-zero-torque", "env-random") + ("figures/env-zero-torque.gif",),
                budget=("environment_notebook",)),
    NotebookRun("02_agent.py", "02_agent", FIGURES, reads=(), writes=_figures("agent-epsilon", "agent-short-run"),
                budget=("agent_notebook", "try_episodes")),
    NotebookRun("03_baselines.py", "03_baselines", {"baselines_dir": "baselines", **FIGURES},
                reads=("baselines/q-learning/", "baselines/optimal.npz"),
                writes=_policy_figures("optimal") + _policy_figures("q-learning"), budget=MAPS),
    *(NotebookRun("04_ablation.py", ablation_notebook(variant), {"study_dir": "runs", "baselines_dir": "baselines",
                                                             **FIGURES}, reads=("runs/", "baselines/optimal.npz"),
                  writes=_figures(f"{variant}-curves", f"{variant}-loss", f"{variant}-action-values",
                                  f"{variant}-value-estimates")
                  + _policy_figures(variant),
                  fixed={"variant": variant},
                  budget=(*MAPS, "try_episodes"))
      for variant in VARIANTS),
    NotebookRun("05_gap_study.py", "05_gap_study", {"study_dir": "runs", "gap_dir": "gap",
                                                    "confirmation_dir": "confirmation", "baselines_dir": "baselines",
                                                    **FIGURES, **RESULTS},
                reads=("gap/", "confirmation/", "runs/", "baselines/optimal.npz"),
                writes=_figures("gap-effects", "gap-cells", "confirmation-curves")
                + _results(*GAP_FILES)),
    NotebookRun("06_phase2.py", "06_phase2", {"phase2_dir": "phase2", "study_dir": "runs", "gap_dir": "gap",
                                              "confirmation_dir": "confirmation", "baselines_dir": "baselines",
                                              **FIGURES, **RESULTS},
                reads=("phase2/", "runs/", "gap/", "confirmation/", "baselines/optimal.npz",
                       "baselines/finite-horizon.npz"),
                writes=_results("phase2.json", "replication.json") + _figures("replication", "phase2-levels"),
                budget=("phase2_seeds", "replication_sizes", "replication_draws")),
    NotebookRun("07_report.py", "07_report", {"study_dir": "runs", "baselines_dir": "baselines",
                                              "extension_dir": "extension", **FIGURES, **RESULTS},
                reads=("runs/", "baselines/q-learning/", "baselines/optimal.npz", "baselines/finite-horizon.npz",
                       "results/gap.json", "results/phase2.json", "results/replication.json", "extension/"),
                writes=_figures("ablation", "collapse", "diagnostics", "performance-profile", "extension")
                + ("figures/ablation-swing.gif",)
                + _results(*REPORT_FILES)),
)
"""Every notebook execution of ``reproduce``, in the order a reader meets them, which is their numbering:
the environment, the agent, the baselines (the optimum every later map is read against), the ablation,
the gap study, phase 2, the report; the sweep runs apart. No notebook reads what a later-numbered one
writes (tests/test_notebooks.py). reproduce.analyse derives from the reads and writes which waits for
which (07_report after 05_gap_study and 06_phase2)."""


def shared_text_copy(name: str) -> str | None:
    """The executed copy whose SHARED_TAG cells hold the text that copy ``name`` points to: the first ablation
    copy (standard's, which every other is read against) for the other three; None for it and every other
    notebook, which show their text in full."""
    copies = [ablation_notebook(variant) for variant in VARIANTS]
    return copies[0] if name in copies[1:] else None


def notebook_runs(build: Path, budget: Budget) -> list[tuple[str, str, dict]]:
    """(source, output name, parameters) of every notebook execution, in order."""
    runs = []
    for run in NOTEBOOK_RUNS:
        settings = {}
        for field in run.budget:
            value = getattr(budget, field)
            value = list(value) if isinstance(value, tuple) else value  # papermill passes lists, not tuples
            settings.update(value if isinstance(value, dict) else {field: value})
        # relative to the notebooks' folder, where they run: the parameters cell then shows "../build/runs",
        # not the build machine's absolute path
        folders = {name: os.path.relpath(build / folder, NOTEBOOKS) for name, folder in run.folders.items()}
        runs.append((run.source, run.name, {**run.fixed, **settings, **folders}))
    return runs


def declared_files(name: str, parameters: dict, build: Path) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """What the run ``name`` of NOTEBOOK_RUNS reads and writes (nothing for a run it does not list),
    once each parameter that names a path in ``build`` is checked to be declared as one of them."""
    run = next((run for run in NOTEBOOK_RUNS if run.name == name), None)
    reads, writes = (run.reads, run.writes) if run is not None else ((), ())
    for parameter, value in parameters.items():
        if not isinstance(value, str):
            continue
        path = Path(os.path.normpath(NOTEBOOKS / value))  # a relative path is the notebooks' folder's
        if not path.is_relative_to(build):
            continue
        folder = path.relative_to(build).as_posix().rstrip("/") + "/"
        if not any(path == folder or path.startswith(folder) for path in reads + writes):
            raise PipelineError(f"notebook {name}: parameter {parameter!r} is {value}, but pipeline/notebooks.py "
                                f"declares no file of {folder} that it reads or writes")
    return reads, writes
