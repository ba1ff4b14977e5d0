"""Run files and study manifests on disk: written atomically, read without unpickling.

A run, DQN's or a table's, is one ``.npz`` of plain arrays (no object arrays, so
``allow_pickle=False`` reads it), its config as a JSON string inside. A study folder holds one file per run
and ``manifest.json``, which lists them with the config, package versions and commit.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..agent.config import DQNConfig
from ..agent.tabular import QLearningConfig
from ..training.protocol import RunResult, RunSpec
from .atomic import write_atomically, write_npz, write_text_atomically

RUN_FORMAT = 3
"""Bumped whenever the format of a run file changes (2: the test-set scores and the
best-on-validation checkpoint; 3: the greedy values and parameter norm at each evaluation, and the
run's ``group`` where it said ``variant``)."""

RECORD_FIELDS = ("train_return", "train_discounted_return", "loss", "epsilon", "eval_episodes",
                 "eval_return", "eval_discounted_return", "eval_greedy_value", "eval_parameter_norm",
                 "test_return", "test_discounted_return")


def run_filename(spec: RunSpec, key: str | None = None) -> str:
    """A run file's name in its study folder: which run it is, then its cache key if it has one
    (``pipeline.run_store``'s files do)."""
    return f"{spec.group}-seed{spec.seed}{f'-{key}' if key else ''}.npz"


def save_run(path: Path, result: RunResult) -> None:
    """One run's records, final and chosen parameters and config as an ``.npz``."""
    arrays = {name: getattr(result, name) for name in RECORD_FIELDS}
    arrays.update({f"parameters/{name}": value for name, value in result.parameters.items()})
    arrays.update({f"best_parameters/{name}": value for name, value in result.best_parameters.items()})
    arrays["best_index"] = np.array(result.best_index, dtype=np.int64)
    # wall time is left to the manifest: the run file holds only what the seed decides,
    # so the same run gives the same bytes
    meta = {"format": RUN_FORMAT, "group": result.spec.group, "seed": result.spec.seed,
            "config": result.spec.config.to_dict()}
    if result.spec.tabular is not None:  # absent from a DQN run's file, whose bytes it would change
        meta["tabular"] = result.spec.tabular.to_dict()
    arrays["meta_json"] = np.array(json.dumps(meta, sort_keys=True))
    write_atomically(path, lambda handle: write_npz(handle, arrays))


def load_run(path: Path, *, wall_time_s: float = float("nan"), batch_size_runs: int = 0) -> RunResult:
    """A run saved by :func:`save_run`; a ValueError if the file is not one.

    The timing is not in the file; pass it from the manifest entry where it matters.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as error:
        raise ValueError(f"{path} is not a readable run file: {error}") from error
    if "meta_json" not in arrays:
        raise ValueError(f"{path} is not a run file: no meta_json entry")
    meta = json.loads(str(arrays.pop("meta_json")))
    if meta.get("format") != RUN_FORMAT:
        raise ValueError(f"{path} has run format {meta.get('format')}, this code reads {RUN_FORMAT}")
    def weights(prefix: str) -> dict[str, np.ndarray]:
        return {name.split("/", 1)[1]: value for name, value in arrays.items() if name.startswith(prefix + "/")}

    tabular = QLearningConfig.from_dict(meta["tabular"]) if "tabular" in meta else None
    spec = RunSpec(meta["group"], meta["seed"], DQNConfig(**meta["config"]), tabular)
    return RunResult(spec=spec, **{name: arrays[name] for name in RECORD_FIELDS}, parameters=weights("parameters"),
                     best_index=int(arrays["best_index"]), best_parameters=weights("best_parameters"),
                     wall_time_s=wall_time_s, batch_size_runs=batch_size_runs)


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def verified_run(folder: Path, entry: dict) -> RunResult:
    """The run a manifest entry names, after checking the file's SHA-256 against the entry's."""
    path = Path(folder) / entry["path"]
    if not path.exists():
        raise ValueError(f"{path} is listed in the manifest but missing")
    if "sha256" in entry and file_sha256(path) != entry["sha256"]:
        raise ValueError(f"{path} is damaged: its SHA-256 differs from the manifest's")
    return load_run(path, wall_time_s=entry.get("wall_time_s", float("nan")),
                    batch_size_runs=entry.get("batch_size_runs", 0))


def package_versions(names: Iterable[str] = ("torch", "numpy", "scipy", "gymnasium")) -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    versions = {"python": platform.python_version()}
    for name in names:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def current_commit() -> str | None:
    """The git commit of the package's checkout, with '-dirty' if it has changes; None outside git."""
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return commit + ("-dirty" if dirty else "")


def write_manifest(folder: Path, results: list[RunResult], *, extra: dict[str, Any],
                   paths: list[str] | None = None, entries: list[dict] | None = None) -> Path:
    """``folder/manifest.json``: the runs (group, seed, relative path, SHA-256) and how they were made.

    ``paths`` are the run files relative to ``folder``, default :func:`run_filename`;
    ``entries`` are more fields of each run's entry, in the order of ``results`` (where it ran,
    a sweep's overrides).
    """
    paths = paths or [run_filename(r.spec) for r in results]
    entries = entries or [{} for _ in results]
    manifest = {
        "runs": [{"group": r.spec.group, "seed": r.spec.seed, "path": path,
                  "sha256": file_sha256(Path(folder) / path), "config": r.spec.config.to_dict(),
                  "wall_time_s": r.wall_time_s, "batch_size_runs": r.batch_size_runs, **more}
                 for r, path, more in zip(results, paths, entries)],
        "versions": package_versions(),
        "commit": current_commit(),
        "machine": {"platform": platform.platform(), "processor": platform.machine(),
                    "cpu_count": os.cpu_count()},
        **extra,
    }
    path = Path(folder) / "manifest.json"
    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    write_text_atomically(path, text)
    return path


def load_manifest(folder: Path) -> dict[str, Any]:
    """``folder/manifest.json``; FileNotFoundError if there is none, ValueError if it is damaged."""
    path = Path(folder) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: is {folder} a study folder?")
    try:
        manifest = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path} is damaged (not valid JSON: {error})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("runs"), list):
        raise ValueError(f"{path} is damaged (no list of runs)")
    for entry in manifest["runs"]:
        if isinstance(entry, dict) and "variant" in entry and "group" not in entry:
            raise ValueError(f"{path} was written by an older version of this code (its runs name a variant, "
                             "not a group): its runs are of run format 2 or older")
        if not (isinstance(entry, dict) and isinstance(entry.get("group"), str)
                and isinstance(entry.get("seed"), int) and is_run_file_name(entry.get("path"))):
            raise ValueError(f"{path} is damaged (a run entry without group, seed and a file name in the folder: "
                             f"{str(entry)[:80]})")
    return manifest


def is_run_file_name(path) -> bool:
    """Whether a manifest's ``path`` names an ``.npz`` directly inside the study folder (nothing
    outside it is read or removed on a manifest's word)."""
    return isinstance(path, str) and path.endswith(".npz") and Path(path).name == path and not path.startswith(".")


def remove_run_files(folder: Path, paths) -> None:
    """Remove the run files ``paths`` (manifest paths) from ``folder``: those a new manifest no longer lists."""
    for path in paths:
        if is_run_file_name(path):
            (Path(folder) / path).unlink(missing_ok=True)
