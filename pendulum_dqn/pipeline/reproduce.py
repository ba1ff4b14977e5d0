"""``nox -s reproduce``: train what is missing, run the baselines, execute every notebook,
build the PDF. Each stage prints a line with its time; nothing stale reaches the report.

Layout under the build folder (``build/``, or ``build/smoke/`` with ``--smoke``):
``runs/`` the ablation's run cache and manifest, ``gap/`` the gap study's factorial, ``confirmation/``
its confirmation runs, ``baselines/``, ``notebooks/`` the executed notebooks, ``figures/``, ``results/``
(summary.json and the LaTeX inputs), ``report/`` the PDF.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from ..storage.locking import exclusive_lock
from ..storage.study import Study
from .baseline_store import ensure_baselines
from .notebooks import NOTEBOOKS, execute_notebook, notebook_runs
from .pdf import build_pdf
from .run_store import StudyRuns, ensure_studies
from .study_definition import FULL, SMOKE, Budget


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
