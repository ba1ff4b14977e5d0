"""``nox -s reproduce``: train what is missing, run the baselines, execute every notebook,
build the PDF. Each stage prints a line with its time; nothing stale reaches the report.

Layout under the build folder (``build/``, or ``build/smoke/`` with ``--smoke``):
``runs/`` the ablation's run cache and manifest, ``gap/`` the gap study's factorial, ``confirmation/``
its confirmation runs, ``baselines/``, ``notebooks/`` the executed notebooks, ``figures/``, ``results/``
(summary.json and the LaTeX inputs), ``report/`` the PDF.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

from ..agent.config import VARIANTS, DQNConfig, variant_config
from ..analysis.gap import confirmation_specs, factorial_runs, factorial_specs, predicted_best
from ..analysis.plan import ABLATION_SEEDS, CONFIRMATION_SEEDS, FACTORIAL_REPLICATES
from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_text_atomically
from ..storage.locking import exclusive_lock
from ..storage.store import file_sha256, load_manifest, load_run, save_run, verified_run, write_manifest
from ..storage.study import Study
from ..training.engines import choose_engine
from ..training.native.kernel import SOURCES as NATIVE_SOURCES
from ..training.trainer import RunResult, RunSpec
from .progress import progress_bar

PACKAGE = Path(__file__).resolve().parents[1]
ROOT = PACKAGE.parent
NOTEBOOKS = ROOT / "notebooks"
REPORT = ROOT / "report"
KERNEL_NAME = "pendulum-dqn"
THREADS = 1
"""Intra-op threads per training process; results are bitwise reproducible for a fixed count."""


def package_imports(*roots: str) -> tuple[str, ...]:
    """``roots`` (paths inside the package) and every package module they import, transitively.

    Read from the source with ``ast``, so the cache keys follow the code: a module the
    trainer starts to import is hashed without anyone editing a list.
    """
    seen: set[str] = set()
    pending = list(roots)
    while pending:
        name = pending.pop()
        if name in seen:
            continue
        seen.add(name)
        folder = Path(name).parent
        for node in ast.walk(ast.parse((PACKAGE / name).read_text())):
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                base = folder
                for _ in range(node.level - 1):
                    base = base.parent
                stem = base / Path(*(node.module or "").split("."))
                candidates = [stem.with_suffix(".py")] + [stem / f"{alias.name}.py" for alias in node.names]
                pending += [str(c) for c in candidates if (PACKAGE / c).is_file()]
    return tuple(sorted(seen))


TRAINING_SOURCES = (package_imports("training/trainer.py", "storage/store.py")
                    + tuple(f"training/native/{name}" for name in NATIVE_SOURCES))
"""The files whose content decides a run's numbers (and its file format): the cache key hashes them."""
BASELINE_SOURCES = package_imports("baselines/results.py")
TEX_PACKAGES = "latexmk texlive-latex-recommended texlive-publishers texlive-fonts-recommended"


class PipelineError(RuntimeError):
    """A stage failed; the message says which and why."""


@dataclasses.dataclass(frozen=True)
class Budget:
    """How much of the study a reproduce computes."""

    seeds: int = ABLATION_SEEDS
    """Per variant of the ablation (analysis.plan)."""
    factorial_replicates: int = FACTORIAL_REPLICATES
    """Runs per cell of the gap study's factorial (analysis.plan: 3, so 24 runs at each level)."""
    confirmation_seeds: int = CONFIRMATION_SEEDS
    """Confirmation runs of the configuration the factorial predicts best (analysis.plan: 8)."""
    episodes: int = 1000
    eval_every_episodes: int = 10
    n_eval_states: int = 100
    n_test_states: int = 1000
    resolutions: tuple[int, ...] = (51, 101, 201)
    grid_resolution: int = 101
    visitation_episodes: int = 1000
    agent_notebook: dict = dataclasses.field(default_factory=lambda: {"episodes": 30, "seeds": 2})
    environment_notebook: dict = dataclasses.field(default_factory=lambda: {"n_check_states": 200})

    def config(self) -> DQNConfig:
        return DQNConfig(episodes=self.episodes, eval_every_episodes=self.eval_every_episodes,
                         n_eval_states=self.n_eval_states, n_test_states=self.n_test_states)

    def ablation_specs(self) -> list[RunSpec]:
        """Every variant of the ablation, seeds 0 to ``seeds`` − 1."""
        return [RunSpec(v, s, variant_config(v, self.config())) for v in VARIANTS for s in range(self.seeds)]

    def gap_specs(self) -> list[RunSpec]:
        """Every run of the gap study's factorial, on its fresh seeds (analysis.gap.factorial_specs)."""
        if self.factorial_replicates < 2:
            raise ValueError(f"the factorial's intervals need at least 2 runs per cell, got "
                             f"{self.factorial_replicates}")
        return factorial_specs(self.config(), self.factorial_replicates)

    def confirmation_specs(self, factorial: Study) -> list[RunSpec]:
        """The confirmation runs of the cell that the trained ``factorial`` predicts best."""
        return confirmation_specs(predicted_best(factorial_runs(factorial)), self.config(), self.confirmation_seeds)


FULL = Budget()
SMOKE = Budget(seeds=3, factorial_replicates=2, confirmation_seeds=2, episodes=6, eval_every_episodes=2,
               n_eval_states=10, n_test_states=20, resolutions=(11, 21, 41), grid_resolution=21, visitation_episodes=20,
               agent_notebook={"episodes": 3, "seeds": 1}, environment_notebook={"n_check_states": 10})


def code_version(sources) -> str:
    digest = hashlib.sha256()
    for name in sources:
        digest.update(name.encode())
        digest.update((PACKAGE / name).read_bytes())
    return digest.hexdigest()


def run_key(spec: RunSpec, pendulum: PendulumConfig, code: str) -> str:
    """Hash of everything that decides a run's numbers: config, seed, variant, constants, code."""
    text = json.dumps({"variant": spec.variant, "seed": spec.seed, "config": spec.config.to_dict(),
                       "pendulum": dataclasses.asdict(pendulum), "code": code}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclasses.dataclass
class StudyRuns:
    """One study folder and the runs it should hold, for :func:`ensure_studies`."""

    folder: Path
    specs: list[RunSpec]
    entries: dict[int, dict] = dataclasses.field(default_factory=dict)
    """A spec's index → more fields of its manifest entry."""
    extra: dict = dataclasses.field(default_factory=dict)
    """More fields of the manifest's top level."""


def ensure_runs(folder: Path, specs: list[RunSpec], *, workers: int, log, quiet: bool = False,
                scheduler: str | None = None, entries: dict[int, dict] | None = None,
                extra: dict | None = None) -> int:
    """Train the specs whose cached file is missing or damaged; write the study manifest. Returns #trained.

    :func:`ensure_studies` for one folder.
    """
    return ensure_studies([StudyRuns(folder, specs, entries or {}, extra or {})], workers=workers, log=log,
                          quiet=quiet, scheduler=scheduler)


def cached_runs(study: StudyRuns, paths: list[str], log) -> tuple[dict, dict[str, RunResult], dict[str, dict]]:
    """The study's previous manifest, its runs found intact on disk (path → result) and where each ran.

    The one cached-run path of ``train``, ``sweep`` and ``reproduce``: a file the manifest lists
    is checked against its SHA-256; a file it does not list (saved by a command killed before
    its manifest) is kept when it holds the very spec asked for; anything else is retrained.
    """
    folder, previous = study.folder, {}
    if (folder / "manifest.json").exists():
        try:
            previous = load_manifest(folder)
        except ValueError as reason:  # its runs are unlisted now, so each is retrained
            log(f"  {reason}: retraining the runs it listed")
    listed = {entry["path"]: entry for entry in previous.get("runs", [])}
    results: dict[str, RunResult] = {}
    ran_on = {entry["path"]: entry["ran_on"] for entry in previous.get("runs", []) if "ran_on" in entry}
    for spec, path in zip(study.specs, paths):
        try:
            if path in listed:
                results[path] = verified_run(folder, listed[path])
            elif (folder / path).exists():  # saved by a run whose command ended before the manifest
                result = load_run(folder / path)
                if result.spec != spec:
                    raise ValueError(f"it holds {result.spec.variant} seed {result.spec.seed} of another config")
                results[path] = result
        except (ValueError, OSError) as reason:
            log(f"  recomputing {path}: {reason}")
    return previous, results, ran_on


def ensure_studies(studies: list[StudyRuns], *, workers: int, log, quiet: bool = False,
                   scheduler: str | None = None) -> int:
    """Train every study's missing or damaged runs in one pass of the executor; write each manifest.
    Returns how many runs were trained.

    Each run file is saved as its run arrives and a manifest is written last, so a command
    killed midway keeps the runs that finished: the next call finds them (their file name
    holds their cache key) and trains only the rest. One pass for all the studies keeps
    both cores busy to the end, where a pass per study would leave one idle at each study's
    last batch. A study that trains nothing keeps its recorded ``wall_time_s``; the others
    get the pass's, with ``trained_runs``, how many runs the pass trained (for all of them).
    """
    from ..training.executor import run_specs, scheduler_address

    pendulum, code = PendulumConfig(), code_version(TRAINING_SOURCES)
    paths = [[f"{s.variant}-seed{s.seed}-{run_key(s, pendulum, code)}.npz" for s in study.specs] for study in studies]
    cached = [cached_runs(study, study_paths, log) for study, study_paths in zip(studies, paths)]
    # a spec may be asked for twice (no-target's target_period is 1 whatever a sweep sets), or by two studies
    homes: dict[RunSpec, list[tuple[int, str]]] = {}
    for index, (study, study_paths, (_, results, _)) in enumerate(zip(studies, paths, cached)):
        for spec, path in zip(study.specs, study_paths):
            if path not in results:
                homes.setdefault(spec, []).append((index, path))
    missing = list(homes)
    wall_time_s = float("nan")
    if missing:
        started = time.perf_counter()
        for study in studies:
            study.folder.mkdir(parents=True, exist_ok=True)

        def save(result, where):
            for index, path in homes[result.spec]:
                save_run(studies[index].folder / path, result)
                cached[index][1][path], cached[index][2][path] = result, where

        with progress_bar(total=len(missing), desc=f"training {len(missing)} runs", unit="run", disable=quiet) as bar:
            def progress(report):
                bar.update(report["done"] - bar.n)
                bar.set_postfix(run_steps_per_s=f"{report['run_steps_per_s']:,.0f}")

            run_specs(missing, workers=workers, scheduler=scheduler, threads=THREADS, on_result=save,
                      progress=progress)
        wall_time_s = time.perf_counter() - started
    trained_for = {index for places in homes.values() for index, _ in places}
    for index, (study, study_paths, (previous, results, ran_on)) in enumerate(zip(studies, paths, cached)):
        details = [{**({"ran_on": ran_on[path]} if path in ran_on else {}), **study.entries.get(i, {})}
                   for i, path in enumerate(study_paths)]
        timing = ({"wall_time_s": wall_time_s, "trained_runs": len(missing)} if index in trained_for else
                  {key: previous[key] for key in ("wall_time_s", "trained_runs") if key in previous})
        write_manifest(study.folder, [results[path] for path in study_paths], paths=study_paths, entries=details,
                       extra={"standard_config": variant_config("standard", study.specs[0].config).to_dict(),
                              "engine": choose_engine(study.specs[0].config), "threads": THREADS,
                              "workers": workers, "scheduler": scheduler_address(scheduler) or "local",
                              "code_version": code, "wall_time_s": float("nan"), **timing, **study.extra})
    return len(missing)


def ensure_baselines(folder: Path, budget: Budget, *, log) -> bool:
    """Q-learning and value iteration, unless cached with the same key. Returns whether it computed."""
    from ..baselines.q_learning import QLearningConfig, q_learning
    from ..baselines.results import optimal_controller, save_optimal, save_q_learning

    config = budget.config()
    inputs = {"config": config.to_dict(), "seeds": budget.seeds, "resolutions": list(budget.resolutions),
              "q": dataclasses.asdict(QLearningConfig()), "code": code_version(BASELINE_SOURCES)}
    key = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()
    index = folder / "manifest.json"
    names = ("q-learning.npz", "optimal.npz")
    if index.exists():
        recorded = json.loads(index.read_text())
        if recorded.get("key") == key and all(
                (folder / n).exists() and file_sha256(folder / n) == recorded["sha256"].get(n) for n in names):
            return False
    tabular = q_learning(list(range(budget.seeds)), config=config)
    save_q_learning(folder / "q-learning.npz", tabular, QLearningConfig())
    save_optimal(folder / "optimal.npz", optimal_controller(config=config, resolutions=budget.resolutions,
                                                            progress=lambda line: log(f"  {line}")))
    write_text_atomically(index, json.dumps({"key": key, "sha256": {n: file_sha256(folder / n) for n in names}},
                                            indent=2) + "\n")
    return True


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


def _baselines_job(folder: Path, budget: Budget) -> str:
    computed = ensure_baselines(folder, budget, log=lambda line: print(line, flush=True))
    return "computed" if computed else "cached, nothing computed"


def _notebook_job(source: Path, output: Path, parameters: dict) -> str:
    execute_notebook(source, output, parameters)
    return ""


def analyse(build: Path, budget: Budget, *, workers: int, log) -> None:
    """The baselines and every notebook, ``workers`` at a time in spawned processes.

    The baselines, the notebooks that need only the runs and those that need the baselines
    too form a small graph: the last wait for the baselines, the rest run beside them. Each
    job is single-threaded, so on two cores this halves the stage's wall time. The first
    failure stops the stage: nothing queued starts, and its error is raised.
    """
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from multiprocessing import get_context

    waiting = []  # (name, function, arguments, the jobs it waits for)
    for source, name, parameters in notebook_runs(build, budget):
        needs = {"baselines"} if "baselines_dir" in parameters else set()
        if name == "05_report":
            needs.add("notebook 07_gap")  # it reads gap.json
        waiting.append((f"notebook {name}", _notebook_job,
                        (NOTEBOOKS / source, build / "notebooks" / f"{name}.ipynb", parameters), needs))
    running, finished, workers = {}, set(), max(1, workers)
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        def start(name, function, arguments):
            log(f"[{name}] ...")
            running[pool.submit(function, *arguments)] = (name, time.perf_counter())

        start("baselines", _baselines_job, (build / "baselines", budget))
        try:
            while running or waiting:
                # at most ``workers`` at once, so that each logged start is a real one
                for job in [job for job in waiting if job[3] <= finished][:workers - len(running)]:
                    waiting.remove(job)
                    start(*job[:3])
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    name, started = running.pop(future)
                    outcome = future.result()  # a job's PipelineError surfaces here
                    finished.add(name)
                    log(f"[{name}] done in {time.perf_counter() - started:.1f} s{f': {outcome}' if outcome else ''}")
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def reproduce(build: Path, *, smoke: bool, workers: int, log=print, quiet: bool = False,
              scheduler: str | None = None) -> Path:
    """Every stage in order, under a lock on the build folder; returns the PDF's path."""
    budget = SMOKE if smoke else FULL
    build = build.resolve()  # notebooks run in notebooks/, so every path they get is absolute
    build.mkdir(parents=True, exist_ok=True)
    with exclusive_lock(build / ".lock", f"the build folder {build}"):
        def stage(name, work):
            started = time.perf_counter()
            log(f"[{name}] ...")
            outcome = work()
            log(f"[{name}] done in {time.perf_counter() - started:.1f} s{f': {outcome}' if outcome else ''}")
            return outcome

        studies = [StudyRuns(build / "runs", budget.ablation_specs()), StudyRuns(build / "gap", budget.gap_specs())]

        def train_stage(studies):
            total = sum(len(study.specs) for study in studies)
            trained = ensure_studies(studies, workers=workers, log=log, quiet=quiet, scheduler=scheduler)
            return f"trained {trained} of {total} runs" if trained else f"all {total} runs cached, nothing trained"

        stage("train", lambda: train_stage(studies))  # the ablation and the factorial in one pass of the executor
        # the confirmation's configuration is the one the factorial's runs predict best
        confirmation = StudyRuns(build / "confirmation", budget.confirmation_specs(Study.load(build / "gap")))
        stage("confirm", lambda: train_stage([confirmation]))
        # outputs of an earlier build must not survive a failed one
        shutil.rmtree(build / "results", ignore_errors=True)
        (build / "report" / "main.pdf").unlink(missing_ok=True)
        analyse(build, budget, workers=workers, log=log)
        return stage("report", lambda: build_pdf(build))
