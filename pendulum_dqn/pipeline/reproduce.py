"""``nox -s reproduce``: train what is missing, run the baselines, execute every notebook,
build the PDF. Each stage prints a line with its time; nothing stale reaches the report.

Layout under the build folder (``build/``, or ``build/smoke/`` with ``--smoke``):
``runs/`` the ablation's run cache and manifest, ``gap/`` the gap study's factorial, ``confirmation/``
its confirmation runs, ``phase2/`` phase 2's runs (analysis.phase2_plan), ``baselines/``,
``notebooks/`` the executed notebooks, ``figures/``, ``results/`` (summary.json and the LaTeX inputs),
``report/`` the PDF.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

from ..storage.atomic import write_text_atomically
from ..storage.locking import exclusive_lock
from ..storage.study import Study
from . import results_page
from .baseline_store import ensure_baseline
from .errors import PipelineError
from .notebooks import BASELINES, NOTEBOOKS, TRAINED, declared_files, execute_notebook, notebook_runs, shared_text_copy
from .pdf import build_pdf
from .run_store import StudyRuns, TrainingPass, ensure_studies
from .study_definition import FULL, SMOKE, Budget, choose_confirmation_cell

CHECKOUT = Path(__file__).resolve().parents[2]
"""The repository the package runs from (installed editable, as nox does): a full build writes its
docs/results.md and README.md's findings there."""


def _baseline_job(folder: Path, budget: Budget, part: str) -> str:
    computed = ensure_baseline(folder, budget, part, log=lambda line: print(line, flush=True))
    return "computed" if computed else "cached, nothing computed"


def _notebook_job(source: Path, output: Path, parameters: dict) -> str:
    execute_notebook(source, output, parameters, shared_text_in=shared_text_copy(output.stem))
    return ""


def _provides(written: str, read: str) -> bool:
    """Whether writing ``written`` gives (some of) ``read``: the same path, or one in the other, a folder."""
    return written == read or (written.endswith("/") and read.startswith(written)) or (
        read.endswith("/") and written.startswith(read))


def job_needs(files: dict[str, tuple[tuple[str, ...], tuple[str, ...]]],
              existing: tuple[str, ...] = TRAINED) -> dict[str, list[str]]:
    """Each job's needs, from the build files each reads and writes (``files``: job → (reads, writes),
    paths relative to the build folder, a folder ending in /): a job needs every other job that
    writes a file it reads. ``existing`` is there before any job starts. In the order of ``files``
    where it allows, a job after its needs. A read that no job and nothing existing provides, a
    file two jobs write, or a cycle is a PipelineError naming the jobs and the file.
    """
    writers = [(path, job) for job, (_, writes) in files.items() for path in writes]
    for index, (path, job) in enumerate(writers):
        for other_path, other in writers[index + 1:]:
            if other != job and _provides(path, other_path):
                raise PipelineError(f"{job} and {other} both declare they write {other_path} (pipeline/notebooks.py)")
    needs = {}
    for job, (reads, _) in files.items():
        needs[job] = set()
        for read in reads:
            providers = {writer for path, writer in writers if _provides(path, read)}
            if not providers and not any(_provides(path, read) for path in existing):
                raise PipelineError(f"{job} reads {read}, which no earlier step declares it writes "
                                    "(pipeline/notebooks.py)")
            needs[job] |= providers - {job}
    ordered: dict[str, list[str]] = {}
    path: list[str] = []

    def visit(job: str) -> None:
        if job in path:
            raise PipelineError("the declared reads and writes form a cycle: "
                                + " → ".join([*path[path.index(job):], job]) + " (pipeline/notebooks.py)")
        if job not in ordered:
            path.append(job)
            for need in (other for other in files if other in needs[job]):
                visit(need)
            path.pop()
            ordered[job] = [other for other in files if other in needs[job]]

    for job in files:
        visit(job)
    return ordered


def start_order(needs: dict[str, list[str]]) -> list[str]:
    """The jobs in the order the analysis stage prefers them when several can start: first those that head
    the longest chain of jobs waiting on them (the critical path, in jobs), then, of equal chains,
    those behind the longest chain of needs (such as the report's notebook, which waits on most and
    gates the end), then in ``needs``' order. So the last jobs to run are short ones that nothing
    waits for, and no core idles behind one long job at the end."""
    waiting = {job: [other for other, before in needs.items() if job in before] for job in needs}
    after, before = _chain_lengths(waiting), _chain_lengths(needs)
    position = {job: index for index, job in enumerate(needs)}
    return sorted(needs, key=lambda job: (-after[job], -before[job], position[job]))


def _chain_lengths(links: dict[str, list[str]]) -> dict[str, int]:
    """Per job, the jobs in the longest chain that starts at it and follows ``links`` (job → next jobs)."""
    lengths: dict[str, int] = {}

    def length(job: str) -> int:
        if job not in lengths:
            lengths[job] = 1 + max((length(other) for other in links[job]), default=0)
        return lengths[job]

    return {job: length(job) for job in links}


def _timed(function, arguments: tuple) -> tuple[float, str]:
    """Run ``function(*arguments)``; its wall time and outcome."""
    started = time.perf_counter()
    outcome = function(*arguments)
    return time.perf_counter() - started, outcome


def analyse(build: Path, budget: Budget, *, workers: int, log) -> None:
    """The baselines and every notebook as tasks of the Dask executor's local cluster,
    ``workers`` at a time.

    The baselines and the notebooks form a small graph, derived by :func:`job_needs` from the
    build files each declares it reads and writes (pipeline/notebooks.py): each task names the
    jobs it waits for. A job goes to the cluster when its needs are done and a worker is free: of
    the jobs that can start, the first in :func:`start_order`, so the order does not rest on how
    Dask spreads tasks it already holds. Each job is single-threaded, so on two cores this halves the
    stage's wall time. The first failure stops the stage: the rest is cancelled, and its error is raised.
    The cluster is always local: the notebooks read and write this machine's build folder.
    """
    from distributed import as_completed

    from ..training.executor import dask_client

    jobs = {f"baselines {part}": (_baseline_job, (build / "baselines", budget, part)) for part in BASELINES}
    files = {f"baselines {part}": ((), written) for part, written in BASELINES.items()}
    for source, name, parameters in notebook_runs(build, budget):
        jobs[f"notebook {name}"] = (_notebook_job, (NOTEBOOKS / source, build / "notebooks" / f"{name}.ipynb",
                                                    parameters))
        files[f"notebook {name}"] = declared_files(name, parameters, build)
    needs = job_needs(files)  # before any cluster starts: an undeclared read or a cycle fails at once
    executed = {f"{name}.ipynb" for _, name, _ in notebook_runs(build, budget)}
    for stale in (build / "notebooks").glob("*.ipynb"):  # an earlier build's, e.g. under an old numbering
        if stale.name not in executed:
            stale.unlink()
    with dask_client(None, max(1, workers)) as client:
        preferred, done, running, finished = start_order(needs), set(), {}, as_completed()

        def start_ready() -> None:  # fill the free workers with the preferred jobs whose needs are done
            for name in preferred:
                if len(running) < max(1, workers) and name not in done and name not in running.values() \
                        and all(need in done for need in needs[name]):
                    function, arguments = jobs[name]
                    future = client.submit(_timed, function, arguments, pure=False,
                                           key=f"{name.replace(' ', '-')}-{time.time_ns()}")
                    running[future] = name
                    finished.add(future)

        try:
            start_ready()
            for future in finished:
                seconds, outcome = future.result()  # a job's PipelineError surfaces here
                name = running.pop(future)
                done.add(name)
                log(f"[{name}] done in {seconds:.1f} s{f': {outcome}' if outcome else ''}")
                start_ready()
        except BaseException:
            client.cancel(list(running))
            raise


def training_efficiency(passes: list[TrainingPass]) -> tuple[str, dict | None]:
    """The training's multiply-adds, the bound of this machine's cores (measured now), its wall time
    and its share of the bound, as a line and a record; or why there is no share (and no record). Where
    every pass trained on the kernel, also its share of the bound its batches' cores measured beside them
    (``beside_bound``, ``beside_share``): a VM's rate can move within a training of a quarter of an hour,
    and the bound measured at its end then misstates the whole. The line ends on the lower of the two shares,
    the one against the higher bound: a rate measured in a slow minute would overstate a share."""
    from ..storage.store import current_commit
    from ..training.executor import where_it_ran
    from ..training.native.build import NativeBuildError
    from ..training.native.throughput import beside_bound, default_kernel, efficiency_line, fma_bound, run_multiply_adds

    if any(one.local_workers is None for one in passes):
        return ("efficiency: not measured (the runs trained on a Dask scheduler's workers, not this machine's "
                "cores)"), None
    cores = max(one.local_workers for one in passes)
    seconds = sum(one.wall_time_s for one in passes)
    try:
        multiply_adds = run_multiply_adds(spec for one in passes for spec in one.specs)
        built = default_kernel()
        bound = fma_bound(cores, built)["all_cores"]
    except NativeBuildError as error:
        return f"efficiency: not measured ({error})", None
    record = {"runs": sum(len(one.specs) for one in passes), "multiply_adds": multiply_adds, "seconds": seconds,
              "bound": bound, "cores": cores, "share": multiply_adds / bound / seconds,
              "commit": passes[0].commit or current_commit(), "machine": where_it_ran(built)}
    line = "efficiency: " + efficiency_line(multiply_adds, seconds, bound, cores)
    if all(one.batches for one in passes):
        batches = [batch for one in passes for batch in one.batches]
        beside = beside_bound(batches, cores)
        record.update(beside_bound=beside, beside_share=multiply_adds / beside / seconds, batches=batches)
        line += (f"; against the {beside / 1e9:.1f} G/s its batches' cores measured beside them, "
                 f"{record['beside_share']:.0%}")
        # the VM's rate once halved in the minute after a pass, which then read 93%
        line += f". The lower, {min(record['share'], record['beside_share']):.0%}, is the share to quote"
    return line, record


def reproduce(build: Path, *, smoke: bool, workers: int, log=print, quiet: bool = False,
              scheduler: str | None = None, extend: bool = False) -> Path:
    """Every stage in order, under a lock on the build folder; returns the PDF's path. With ``extend``,
    the extension's runs too (``extension/``: exploratory, twice the episodes; Budget.extension_specs),
    which the report includes when they are there and were trained by this code."""
    budget = SMOKE if smoke else FULL
    # absolute, but through any link: notebooks run in notebooks/ and get their folders relative to it, so a
    # build/ that links elsewhere still shows as "../build/runs"
    build = Path(os.path.abspath(build))
    build.mkdir(parents=True, exist_ok=True)
    with exclusive_lock(build / ".lock", f"the build folder {build}"):
        def stage(name, work):
            started = time.perf_counter()
            log(f"[{name}] ...")
            outcome = work()
            log(f"[{name}] done in {time.perf_counter() - started:.1f} s{f': {outcome}' if outcome else ''}")
            return outcome

        # phase 2 needs nothing of phase 1's outcome, so it trains in the same pass (under the plan's guard)
        studies = [StudyRuns(build / "runs", budget.ablation_specs()), StudyRuns(build / "gap", budget.gap_specs()),
                   StudyRuns(build / "phase2", budget.phase2_specs())]

        passes: list[TrainingPass] = []

        def train_stage(studies):
            total = sum(len(study.specs) for study in studies)
            trained = ensure_studies(studies, workers=workers, log=log, quiet=quiet, scheduler=scheduler,
                                     passes=passes)
            return f"trained {trained} of {total} runs" if trained else f"all {total} runs cached, nothing trained"

        stage("train", lambda: train_stage(studies))  # the ablation, the factorial and phase 2 in one pass
        # the confirmation's cell is the one the factorial's runs predict best, chosen once and written
        # beside them (gap/confirmation-cell.json), where the gap study's notebook reads it
        confirmed = choose_confirmation_cell(Study.load(build / "gap"), build / "gap")
        confirmation = StudyRuns(build / "confirmation", budget.confirmation_specs(confirmed))
        stage("confirm", lambda: train_stage([confirmation]))
        if extend:
            extension = StudyRuns(build / "extension",
                                  budget.extension_specs(Study.load(build / "runs"), confirmed))
            stage("extend", lambda: train_stage([extension]))
        if passes:
            line, record = training_efficiency(passes)
            log(f"[train] {line}")
            if record is not None:  # the last pass's; kept while a later build trains nothing
                write_text_atomically(build / results_page.EFFICIENCY, json.dumps(record, indent=2) + "\n")
        # outputs of an earlier build must not survive a failed one
        shutil.rmtree(build / "results", ignore_errors=True)
        (build / "report" / "main.pdf").unlink(missing_ok=True)
        analyse(build, budget, workers=workers, log=log)
        pdf = stage("report", lambda: build_pdf(build))
        if not smoke and (CHECKOUT / "README.md").is_file():  # the committed results come from a full build
            data = results_page.full_build_data(build)
            stage("results page", lambda: results_page.write_results_page(data, CHECKOUT)
                  or "docs/results.md, README.md")
        return pdf
