"""The cached run store that ``train``, ``sweep`` and ``reproduce`` share: runs keyed by a hash
of everything that decides their numbers, trained only when missing or damaged, saved as they
arrive, the manifest written last, the files of older versions of its runs removed.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import json
import time
from pathlib import Path

from ..agent.config import variant_config
from ..analysis.phase2_plan import is_phase2
from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_text_atomically
from ..storage.store import (
    current_commit,
    load_manifest,
    load_run,
    remove_run_files,
    run_filename,
    save_run,
    verified_run,
    write_manifest,
)
from ..training.engines import choose_engine
from ..training.protocol import RunResult, RunSpec
from .errors import PipelineError
from .phase2_guard import plan_provenance
from .progress import progress_bar

PACKAGE = Path(__file__).resolve().parents[1]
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


KERNEL_BITS = "training/native/golden.py"
KERNEL_PACKAGE = "training/native/"
TRAINING_SOURCES = tuple(name for name in package_imports("training/trainer.py", "storage/store.py")
                         if not name.startswith(KERNEL_PACKAGE)) + (KERNEL_BITS,)
"""The files whose content decides a run's numbers (and its file format): the cache key hashes them.
Every module the trainer and the run files load, ``agent/tabular.py`` (a tabular spec's type) too:
an edit there retrains the DQN runs, the price of a key that misses nothing. The kernel package
(``training/native/``: the C kernel and its Python bindings and build) enters by its golden digests
(``KERNEL_BITS``), which every build and the trainer through it are tested to give, not by its
source: a faster or reorganized kernel with the same bits keeps the cache."""


def code_version(sources) -> str:
    """A hash of what the ``sources`` compute: a Python module's syntax tree without its docstrings
    (comments are not in the tree), any other file's bytes. A docstring or a comment then changes
    no key and retrains nothing; any change to the code does (so do C comments: the kernel's
    source is hashed as it is)."""
    digest = hashlib.sha256()
    for name in sources:
        digest.update(name.encode())
        path = PACKAGE / name
        digest.update(code_without_docstrings(path.read_text()).encode() if path.suffix == ".py"
                      else path.read_bytes())
    return digest.hexdigest()


def code_without_docstrings(source: str) -> str:
    """``ast.dump`` of a module without its docstrings: every statement that is a bare string (a
    module's, class's or function's docstring, or an attribute's below its assignment), which
    computes nothing."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            statements = getattr(node, field, None)
            if isinstance(statements, list) and statements and isinstance(statements[0], ast.stmt):
                kept = [s for s in statements if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant)
                                                      and isinstance(s.value.value, str))]
                setattr(node, field, kept or ([ast.Pass()] if field == "body" else []))
    return ast.dump(tree)


def run_key(spec: RunSpec, pendulum: PendulumConfig, code: str, engine: str = "native", threads: int = THREADS
            ) -> str:
    """Hash of everything that decides a run's numbers: config, seed, group, constants, code and
    the engine that runs it (with the torch engine's thread count, which its rounding depends on)."""
    text = json.dumps({"group": spec.group, "seed": spec.seed, "config": spec.config.to_dict(),
                       "pendulum": dataclasses.asdict(pendulum), "code": code, "engine": engine,
                       **({"threads": threads} if engine == "torch" else {})}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclasses.dataclass(frozen=True)
class TrainingPass:
    """One pass of the executor: the runs it trained, its wall time, and its local workers (None on
    a scheduler given, whose cores are not this machine's)."""

    specs: tuple[RunSpec, ...]
    wall_time_s: float
    local_workers: int | None
    batches: tuple[dict, ...] = ()
    """Each kernel batch's seconds and the FMA rate its core measured beside it (executor.run_specs'
    ``on_batch``)."""
    commit: str | None = None
    """The checkout's commit when the pass started: the code that trained it."""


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
                scheduler: str | None = None, entries: dict[int, dict] | None = None, extra: dict | None = None,
                engine: str | None = None, threads: int = THREADS, retrain: bool = False) -> int:
    """Train the specs whose cached file is missing or damaged; write the study manifest. Returns #trained.

    :func:`ensure_studies` for one folder.
    """
    return ensure_studies([StudyRuns(folder, specs, entries or {}, extra or {})], workers=workers, log=log,
                          quiet=quiet, scheduler=scheduler, engine=engine, threads=threads, retrain=retrain)


def previous_manifest(folder: Path, log) -> dict:
    """The folder's manifest, or {} if it has none or it is damaged (said in the log: its runs are retrained)."""
    if not (folder / "manifest.json").exists():
        return {}
    try:
        return load_manifest(folder)
    except ValueError as reason:
        log(f"  {reason}: retraining the runs it listed")
        return {}


PROVENANCE_FILE = "phase2-provenance.json"
"""In a study folder: each phase-2 run file's provenance (``pipeline.phase2_guard``), written before
the run is trained, so that a run saved by a command killed before its manifest keeps it."""


def recorded_provenance(folder: Path) -> dict[str, dict]:
    """A study folder's phase-2 run file → the provenance recorded before it was trained ({} if none)."""
    path = folder / PROVENANCE_FILE
    return json.loads(path.read_text()) if path.exists() else {}


def record_provenance(folder: Path, paths: list[str], provenance: dict) -> None:
    """Record ``provenance`` for the run files ``paths`` of ``folder``, before they are trained."""
    folder.mkdir(parents=True, exist_ok=True)
    recorded = {**recorded_provenance(folder), **{path: provenance for path in paths}}
    write_text_atomically(folder / PROVENANCE_FILE, json.dumps(recorded, indent=2, sort_keys=True) + "\n")


def cached_runs(study: StudyRuns, paths: list[str], log) -> tuple[dict, dict[str, RunResult], dict[str, dict]]:
    """The study's previous manifest, its runs found intact on disk (path → result) and where each ran.

    The one cached-run path of ``train``, ``sweep`` and ``reproduce``: a file the manifest lists
    is checked against its SHA-256; a file it does not list (saved by a command killed before
    its manifest) is kept when it holds the very spec asked for; anything else is retrained, and so
    is a phase-2 run whose provenance was not recorded before it was trained.
    """
    folder = study.folder
    previous = previous_manifest(folder, log)
    listed = {entry["path"]: entry for entry in previous.get("runs", [])}
    results: dict[str, RunResult] = {}
    ran_on = {entry["path"]: entry["ran_on"] for entry in previous.get("runs", []) if "ran_on" in entry}
    provenance = recorded_provenance(folder)
    for spec, path in zip(study.specs, paths):
        try:
            if is_phase2(spec) and path not in provenance and (folder / path).exists():
                raise ValueError("a phase-2 run without the plan's digest recorded before its training")
            if path in listed:
                results[path] = verified_run(folder, listed[path])
            elif (folder / path).exists():  # saved by a run whose command ended before the manifest
                result = load_run(folder / path)
                if result.spec != spec:
                    raise ValueError(f"it holds {result.spec.group} seed {result.spec.seed} of another config")
                results[path] = result
        except (ValueError, OSError) as reason:
            log(f"  recomputing {path}: {reason}")
    return previous, results, ran_on


def ensure_studies(studies: list[StudyRuns], *, workers: int, log, quiet: bool = False,
                   scheduler: str | None = None, engine: str | None = None, threads: int = THREADS,
                   retrain: bool = False, passes: list | None = None) -> int:
    """Train every study's missing or damaged runs in one pass of the executor; write each manifest.
    Returns how many runs were trained.

    Each run file is saved as its run arrives and a manifest is written last, so a command
    killed midway keeps the runs that finished: the next call finds them (their file name
    holds their cache key) and trains only the rest. One pass for all the studies keeps
    both cores busy to the end, where a pass per study would leave one idle at each study's
    last batch. A study that trains nothing keeps its recorded ``wall_time_s``; the others
    get the pass's, with ``trained_runs``, how many runs the pass trained (for all of them).
    ``engine`` and ``threads`` are the trainer's (engines.choose_engine, the torch engine's intra-op
    threads); ``retrain`` ignores what the folders hold and trains every run anew. ``passes``, if
    given, gets a :class:`TrainingPass` when anything was trained.
    """
    pendulum, code = PendulumConfig(), code_version(TRAINING_SOURCES)
    # the engine of each run, as the trainer will choose it for that run's config; why a run
    # leaves the kernel is said once per reason
    notices: dict[str, None] = {}
    engines = [[choose_engine(spec.config, engine, notify=lambda line: notices.setdefault(line), pendulum=pendulum)
                for spec in study.specs] for study in studies]
    for line in notices:
        log(line)
    paths = [[run_filename(spec, run_key(spec, pendulum, code, engine_name, threads))
              for spec, engine_name in zip(study.specs, study_engines)]
             for study, study_engines in zip(studies, engines)]
    cached = [(previous_manifest(study.folder, log), {}, {}) if retrain  # the old manifest names what goes
              else cached_runs(study, study_paths, log) for study, study_paths in zip(studies, paths)]
    # a spec may be asked for twice (no-target's target_period is 1 whatever a sweep sets), or by two studies
    homes: dict[RunSpec, list[tuple[int, str]]] = {}
    for index, (study, study_paths, (_, results, _)) in enumerate(zip(studies, paths, cached)):
        for spec, path in zip(study.specs, study_paths):
            if path not in results:
                homes.setdefault(spec, []).append((index, path))
    missing = list(homes)
    wall_time_s, found = float("nan"), sum(len(results) for _, results, _ in cached)
    if missing and found:
        log(f"resuming: {found} of {sum(map(len, paths))} runs already saved, training {len(missing)}")
    guard_phase2(studies, engines, homes, [spec for spec in missing if is_phase2(spec)], log)
    if missing:
        wall_time_s = train_missing(studies, homes, cached, missing, workers=workers, log=log, quiet=quiet,
                                    scheduler=scheduler, engine=engine, threads=threads, passes=passes)
    trained_for = {index for places in homes.values() for index, _ in places}
    for index, (study, study_paths, study_engines, (previous, results, ran_on)) in enumerate(
            zip(studies, paths, engines, cached)):
        timing = ({"wall_time_s": wall_time_s, "trained_runs": len(missing)} if index in trained_for else
                  {key: previous[key] for key in ("wall_time_s", "trained_runs") if key in previous})
        write_study_manifest(study, study_paths, study_engines, results, ran_on, timing, code=code, threads=threads,
                             workers=workers, scheduler=scheduler)
        remove_run_files(study.folder, superseded(previous, study, study_paths, replaced=retrain))
    return len(missing)


def guard_phase2(studies: list[StudyRuns], engines: list[list[str]], homes: dict, confirmatory: list[RunSpec],
                 log) -> None:
    """Before anything is trained: refuse phase-2 runs on any engine but the kernel, or under a changed
    or uncommitted plan (``plan_provenance`` raises), and record the plan's provenance for each."""
    if not confirmatory:
        return
    engine_of = {spec: name for study, names in zip(studies, engines) for spec, name in zip(study.specs, names)}
    elsewhere = sorted({engine_of[spec] for spec in confirmatory} - {"native"})
    if elsewhere:
        raise PipelineError(f"refusing to train phase-2 runs on the {', '.join(elsewhere)} engine: the plan trains "
                            "every one on the CPU kernel, whose bits are the same on every CPU")
    provenance = plan_provenance()
    for index, study in enumerate(studies):
        paths_here = [path for spec in confirmatory for i, path in homes[spec] if i == index]
        if paths_here:
            record_provenance(study.folder, paths_here, provenance)
    log(f"training {len(confirmatory)} phase-2 runs under the plan {provenance['plan_digest'][:12]} "
        f"(committed at {provenance['plan_commit'][:9]}), at commit {provenance['trained_at_commit'][:9]}")


def train_missing(studies: list[StudyRuns], homes: dict, cached: list, missing: list[RunSpec], *, workers: int, log,
                  quiet: bool, scheduler: str | None, engine: str | None, threads: int, passes: list | None) -> float:
    """Train ``missing`` in one pass of the executor, saving each run into every study that asked for it
    as it arrives (``cached`` gets its result and where it ran); returns the pass's wall time."""
    from ..training.executor import run_specs, scheduler_address

    started, commit = time.perf_counter(), current_commit()  # the code that trains, whatever is committed meanwhile
    for study in studies:
        study.folder.mkdir(parents=True, exist_ok=True)

    def save(result, where):
        for index, path in homes[result.spec]:
            save_run(studies[index].folder / path, result)
            cached[index][1][path], cached[index][2][path] = result, where

    with progress_bar(total=len(missing), desc=f"training {len(missing)} runs", unit="run", disable=quiet) as bar:
        def progress(report):  # after each batch, and every few seconds from inside the batches
            bar.set_postfix(batches_at_episode=", ".join(map(str, report["in_flight"])) or "-",
                            run_steps_per_s=f"{report['run_steps_per_s']:,.0f}")
            bar.update(report["done"] - bar.n)  # with 0 runs more, a log still gets its line every LOG_INTERVAL_S

        batches: list[dict] = []
        run_specs(missing, workers=workers, scheduler=scheduler, threads=threads, engine=engine, on_result=save,
                  progress=progress, log=log, on_batch=batches.append)
    wall_time_s = time.perf_counter() - started
    if passes is not None:
        passes.append(TrainingPass(tuple(missing), wall_time_s, workers if scheduler_address(scheduler) is None
                                   else None, tuple(batches), commit))
    return wall_time_s


def write_study_manifest(study: StudyRuns, paths: list[str], engines: list[str], results: dict, ran_on: dict,
                         timing: dict, *, code: str, threads: int, workers: int, scheduler: str | None) -> None:
    """A study's manifest: every run's entry (where it ran, its engine, a phase-2 run's provenance, the
    study's own fields), the pass's settings and timing."""
    from ..training.executor import scheduler_address

    recorded = recorded_provenance(study.folder)
    details = [{**({"ran_on": ran_on[path]} if path in ran_on else {}), "engine": engine_name,
                **({"phase2": recorded[path]} if is_phase2(spec) else {}), **study.entries.get(i, {})}
               for i, (spec, path, engine_name) in enumerate(zip(study.specs, paths, engines))]
    write_manifest(study.folder, [results[path] for path in paths], paths=paths, entries=details,
                   extra={"standard_config": variant_config("standard", study.specs[0].config).to_dict(),
                          "engine": ", ".join(sorted(set(engines))), "threads": threads,
                          "workers": workers, "scheduler": scheduler_address(scheduler) or "local",
                          "code_version": code, "wall_time_s": float("nan"), **timing, **study.extra})


def superseded(previous: dict, study: StudyRuns, paths: list[str], *, replaced: bool) -> list[str]:
    """The run files the previous manifest listed that the new one, listing ``paths``, does not hold.

    When the study ``replaced`` the folder's (``train --force``), every one of them; otherwise
    only older versions of the runs the study holds (the same group, seed and config under
    another key: another code's), so runs another study left in the folder stay.
    """
    kept = set(paths)
    asked = {(spec.group, spec.seed, json.dumps(spec.config.to_dict(), sort_keys=True)) for spec in study.specs}
    return [entry["path"] for entry in previous.get("runs", []) if entry["path"] not in kept and (
        replaced or (entry["group"], entry["seed"], json.dumps(entry.get("config"), sort_keys=True)) in asked)]
