"""The literate notebooks: which run with which parameters, and running one with papermill,
its parameters checked and a failure named by notebook and cell."""

from __future__ import annotations

import ast
from pathlib import Path

from ..agent.config import VARIANTS
from .errors import PipelineError
from .run_store import PACKAGE
from .study_definition import Budget

NOTEBOOKS = PACKAGE.parent / "notebooks"
KERNEL_NAME = "pendulum-dqn"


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


def execute_notebook(source: Path, output: Path, parameters: dict, *, kernel_name: str = KERNEL_NAME) -> None:
    """Run a py:percent notebook with papermill, in the notebook's folder, into ``output`` (.ipynb)."""
    import jupytext
    import papermill

    output.parent.mkdir(parents=True, exist_ok=True)
    notebook = output.with_name(f".{output.stem}.input.ipynb")
    document = jupytext.read(source)
    document.metadata["kernelspec"] = {"name": kernel_name, "display_name": kernel_name, "language": "python"}
    jupytext.write(document, notebook)
    try:
        checked_parameters(notebook, parameters)
        papermill.execute_notebook(str(notebook), str(output), parameters=parameters, kernel_name=kernel_name,
                                   cwd=str(source.parent), progress_bar=False)
    except papermill.PapermillExecutionError as error:
        first_line = error.source.strip().splitlines()[0] if error.source.strip() else ""
        raise PipelineError(f"notebook {source.name} failed in code cell {source_cell_number(output, error.cell_index)}"
                            f" (starting {first_line!r}): {error.ename}: {error.evalue}; see {output}") from None
    finally:
        notebook.unlink(missing_ok=True)


def source_cell_number(executed: Path, cell_index: int) -> int:
    """The 1-based number, among the source's code cells, of cell ``cell_index`` of the executed
    notebook (which also holds markdown cells and papermill's injected-parameters cell)."""
    import nbformat

    cells = [cell for cell in nbformat.read(executed, as_version=4).cells
             if "papermill-error-cell-tag" not in cell.metadata.get("tags", [])]  # added after the failure
    return sum(cell.cell_type == "code" and "injected-parameters" not in cell.metadata.get("tags", [])
               for cell in cells[: cell_index + 1])


def notebook_runs(build: Path, budget: Budget) -> list[tuple[str, str, dict]]:
    """(source, output name, parameters) of every notebook execution, in order."""
    folders = {"figures_dir": str(build / "figures")}
    runs = [("01_environment.py", "01_environment", {**budget.environment_notebook, **folders}),
            ("02_agent.py", "02_agent", {**budget.agent_notebook, **folders})]
    maps = {"grid_resolution": budget.grid_resolution, "visitation_episodes": budget.visitation_episodes}
    for variant in VARIANTS:
        runs.append(("03_ablation.py", f"03_ablation-{variant}",
                     {"variant": variant, "study_dir": str(build / "runs"), **folders, **maps}))
    runs.append(("04_baselines.py", "04_baselines", {"baselines_dir": str(build / "baselines"), **folders, **maps}))
    runs.append(("07_gap.py", "07_gap", {"study_dir": str(build / "runs"), "gap_dir": str(build / "gap"),
                                         "confirmation_dir": str(build / "confirmation"),
                                         "baselines_dir": str(build / "baselines"), **folders,
                                         "results_dir": str(build / "results")}))
    # the report's notebook reads gap.json, so it comes after the gap study's (analyse waits for it)
    runs.append(("05_report.py", "05_report", {"study_dir": str(build / "runs"),
                                               "baselines_dir": str(build / "baselines"), **folders,
                                               "results_dir": str(build / "results")}))
    return runs
