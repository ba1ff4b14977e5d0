"""Tasks for pendulum-dqn. ``nox`` alone runs lint, tests and integration.

Every session installs from environment.lock, so what runs here is what was tested.
"""

import hashlib
import json
import os
import re
import shutil
import sys
from pathlib import Path

import nox

ROOT = Path(__file__).parent
LOCK = ROOT / "environment.lock"

nox.options.sessions = ["lint", "tests", "integration"]
nox.options.default_venv_backend = "venv"


def locked(name: str) -> str:
    """The ``name==version`` line of ``name`` in environment.lock."""
    match = re.search(rf"^({re.escape(name)}==\S+)", LOCK.read_text(), flags=re.MULTILINE | re.IGNORECASE)
    if match is None:
        raise RuntimeError(f"{name} is not in {LOCK.name}; add it to requirements.in and run `nox -s lock`")
    return match.group(1)


LAB_OVERRIDES = {"@jupyterlab/docmanager-extension:plugin": {"defaultViewers": {"python": "Jupytext Notebook"}}}
"""JupyterLab settings of the session's own environment (not the user's home): a double click
on a py:percent notebook opens it as a notebook (Jupytext's viewer), not in the text editor."""


ENVIRONMENT = ROOT / ".nox" / "project"
"""The one environment that every session but ``lint`` and ``lock`` runs in: built from the lock once,
and built again only when what it was built from changes (its stamp), so a fresh machine installs the
lock once for ``tests``, ``integration`` and ``reproduce``, and a second ``nox -s lab`` starts at once."""


def project_environment(session: nox.Session):
    """Build :data:`ENVIRONMENT` unless its stamp matches (the lock, pyproject.toml, the lab settings and
    this interpreter), and return ``run(program, *args, env=None)``, which runs one of its programs:
    the locked packages, the package itself without letting pip re-resolve, a Jupyter kernel inside
    it for papermill and JupyterLab, and JupyterLab's settings."""
    bin_dir = ENVIRONMENT / "bin"
    stamp = ENVIRONMENT / "built-from.sha256"
    wanted = hashlib.sha256(LOCK.read_bytes() + (ROOT / "pyproject.toml").read_bytes()
                            + json.dumps(LAB_OVERRIDES, sort_keys=True).encode() + sys.version.encode()).hexdigest()
    environment = {"PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}", "VIRTUAL_ENV": str(ENVIRONMENT)}

    def run(program: str, *args: str, env: dict | None = None, silent: bool = False) -> None:
        session.run(str(bin_dir / program), *args, external=True, env={**environment, **(env or {})}, silent=silent)

    if stamp.is_file() and stamp.read_text() == wanted and (bin_dir / "python").exists():
        session.log(f"reusing {ENVIRONMENT.relative_to(ROOT)} (built from this environment.lock)")
        return run
    shutil.rmtree(ENVIRONMENT, ignore_errors=True)
    session.run(sys.executable, "-m", "venv", str(ENVIRONMENT), external=True)
    run("python", "-m", "pip", "install", "--quiet", "-r", str(LOCK))
    run("python", "-m", "pip", "install", "--quiet", "--no-deps", "-e", str(ROOT))
    run("python", "-m", "ipykernel", "install", "--sys-prefix", "--name", "pendulum-dqn",
        "--display-name", "pendulum-dqn", silent=True)
    settings = ENVIRONMENT / "share" / "jupyter" / "lab" / "settings"
    settings.mkdir(parents=True, exist_ok=True)
    (settings / "overrides.json").write_text(json.dumps(LAB_OVERRIDES, indent=2))
    stamp.write_text(wanted)  # last: an interrupted build is built again
    return run


@nox.session(python=False)
def reproduce(session: nox.Session) -> None:
    """The whole study: train what is missing, baselines, every notebook, the PDF (``-- --smoke`` for CI)."""
    project_environment(session)("python", "-m", "pendulum_dqn", "reproduce", *session.posargs)


@nox.session(python=False)
def extend(session: nox.Session) -> None:
    """``reproduce`` with the extension: collapsed runs continued and two cells at twice the episodes
    (exploratory), which the report then includes."""
    project_environment(session)("python", "-m", "pendulum_dqn", "reproduce", "--extend", *session.posargs)


@nox.session(python=False)
def sweep(session: nox.Session) -> None:
    """A sweep and its notebook into build/sweeps/NAME/ (NAME: the swept fields), e.g.
    ``nox -s sweep -- --set learning_rate=3e-5,1e-4 --set target_period=10,100 --variants standard,no-target``."""
    run = project_environment(session)
    fields = [arg.split("=", 1)[0] for arg in session.posargs if "=" in arg and not arg.startswith("-")]
    name = "-".join(field.replace("-", "_") for field in fields) or "sweep"
    run("python", "-m", "pendulum_dqn", "sweep", "--out", str(ROOT / "build" / "sweeps" / name), "--report",
                *session.posargs)


@nox.session(python=False)
def tests(session: nox.Session) -> None:
    """The test suite but its integration tests; extra arguments go to pytest (``nox -s tests -- -k gym``)."""
    project_environment(session)("pytest", "-m", "not integration", *session.posargs)


@nox.session(python=False)
def integration(session: nox.Session) -> None:
    """The integration tests: real processes killed at events, Dask clusters, every notebook on a smoke
    build, the PDF and its layout, JupyterLab in Chromium."""
    project_environment(session)("pytest", "-m", "integration", *session.posargs)


@nox.session
def lint(session: nox.Session) -> None:
    """Ruff over the package, tests, notebooks and this file."""
    session.install(locked("ruff"))
    session.run("ruff", "check", *(session.posargs or ["."]))


@nox.session(python=False)
def lab(session: nox.Session) -> None:
    """JupyterLab on notebooks/; the py:percent files open as notebooks via Jupytext."""
    run = project_environment(session)
    as_root = ["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []  # Jupyter refuses root otherwise
    run("jupyter", "lab", "--notebook-dir", str(ROOT / "notebooks"), *as_root, *session.posargs)


@nox.session
def lock(session: nox.Session) -> None:
    """Regenerate environment.lock from requirements.in, keeping current pins that still fit
    (``nox -s lock -- --upgrade`` moves every pin to the newest release)."""
    session.install(locked("pip-tools"))
    session.run("pip-compile", "--quiet", "--strip-extras", "--no-emit-index-url", "--no-emit-find-links",
                *session.posargs, "--output-file", str(LOCK), "requirements.in",
                env={"CUSTOM_COMPILE_COMMAND": "nox -s lock"})


@nox.session(python=False)
def bench(session: nox.Session) -> None:
    """Training speed: run-steps/s at R = 1, 4, 40, 400, of the torch engine and of the plain loop, with
    peak memory; the Gymnasium vector env's env-steps/s at 4096 pendulums against SyncVectorEnv; the
    timings behind four design choices (benchmarks/bench_components.py)."""
    run = project_environment(session)
    run("python", "benchmarks/bench_trainer.py", *session.posargs)
    run("python", "benchmarks/bench_vector_env.py", env={"OMP_NUM_THREADS": "1"})
    run("python", "benchmarks/bench_components.py", env={"OMP_NUM_THREADS": "1"})
