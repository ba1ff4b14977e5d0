"""``sweep``: the grid, bad --set input, resuming after kill -9, and its notebook."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.pipeline import sweep
from pendulum_dqn.pipeline.cli import main

TINY = ["--episodes", "3", "--quiet"]


def test_grid_is_the_product_of_the_lists_times_variants_times_seeds():
    settings = [sweep.parse_setting("learning_rate=3e-5,1e-4"), sweep.parse_setting("target-period=10,100,1000")]
    assert settings == [("learning_rate", [3e-5, 1e-4]), ("target_period", [10, 100, 1000])]
    runs = sweep.grid(settings, ["standard", "no-target"], 2, DQNConfig(episodes=3))
    assert len(runs) == 2 * 3 * 2 * 2
    spec, overrides = runs[0]
    assert (spec.group, spec.seed, overrides) == ("standard", 0, {"learning_rate": 3e-5, "target_period": 10})
    assert spec.config.learning_rate == 3e-5 and spec.config.target_period == 10 and spec.config.episodes == 3
    no_target = [spec for spec, overrides in runs if spec.group == "no-target"]
    assert {spec.config.target_period for spec in no_target} == {1}  # the variant wins over the grid
    assert sweep.sweep_name(settings) == "learning_rate-target_period"


def test_the_gap_fields_are_sweepable():
    settings = [sweep.parse_setting("double_q=false,TRUE"), sweep.parse_setting("loss=mse,huber"),
                sweep.parse_setting("max-grad-norm=0,10")]
    assert settings == [("double_q", [False, True]), ("loss", ["mse", "huber"]), ("max_grad_norm", [0.0, 10.0])]
    configs = {(s.config.double_q, s.config.loss, s.config.max_grad_norm)
               for s, _ in sweep.grid(settings, ["standard"], 1, DQNConfig(episodes=3))}
    assert len(configs) == 8


@pytest.mark.parametrize("setting, named", [
    ("no_such_field=1,2", "unknown field 'no_such_field'"),
    ("learning_rate=1e-4,fast", "'fast' is not a valid float"),
    ("target_period=10,2.5", "'2.5' is not a valid int"),
    ("learning_rate=", "needs a non-empty comma-separated list"),
    ("learning_rate=1e-4,,1e-3", "needs a non-empty comma-separated list"),
    ("learning_rate", "expected FIELD=V1,V2"),
    ("learning_rate=-1e-4", "learning_rate must be > 0"),
    ("batch_size=128,20000", "batch_size=20000: replay_capacity (10000) must be >= batch_size"),
    ("double_q=true,yes", "'yes' is not a valid bool"),
    ("loss=mse,l1", "loss=l1: loss must be one of"),
])
def test_bad_set_is_one_line_and_writes_nothing(tmp_path, capsys, setting, named):
    out = tmp_path / "sweep"
    assert main(["sweep", "--set", setting, "--out", str(out), *TINY]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "--set" in error and named in error, error
    assert not out.exists()


def test_no_set_and_a_field_set_twice_are_refused(tmp_path, capsys):
    assert main(["sweep", "--out", str(tmp_path / "s"), *TINY]) == 2
    assert "--set" in capsys.readouterr().err
    assert main(["sweep", "--set", "gamma=0.9", "--set", "gamma=0.99", "--out", str(tmp_path / "s"), *TINY]) == 2
    assert "set twice" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


SWEEP = ["sweep", "--set", "learning_rate=1e-4,3e-4", "--variants", "standard,no-target", "--seeds", "2",
         "--episodes", "120", "--quiet"]


def run_files(folder):
    return {path.name: path.read_bytes() for path in sorted(folder.glob("*.npz"))}


@pytest.mark.integration
def test_a_sweep_killed_midway_resumes_and_gives_the_same_files(tmp_path):
    """kill -9 once the first runs are saved; the rerun trains only the rest; the files equal an
    uninterrupted sweep's and the manifest lists every cell with its overrides."""
    uninterrupted, resumed = tmp_path / "whole", tmp_path / "resumed"
    assert main([*SWEEP, "--out", str(uninterrupted)]) == 0
    command = subprocess.Popen([sys.executable, "-m", "pendulum_dqn", *SWEEP, "--out", str(resumed)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list(resumed.glob("*.npz")) and command.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert command.poll() is None, "the sweep finished before it could be killed"
        os.killpg(command.pid, signal.SIGKILL)
    finally:
        command.wait(timeout=30)
    assert not (resumed / "manifest.json").exists()
    done_before = len(list(resumed.glob("*.npz")))
    completed = subprocess.run([sys.executable, "-m", "pendulum_dqn", *SWEEP, "--out", str(resumed)],
                               capture_output=True, text=True, timeout=240)
    assert completed.returncode == 0, completed.stderr
    trained_now = int(completed.stdout.split("in the grid, ")[1].split(" trained")[0])
    assert trained_now == 8 - done_before < 8  # 2 rates × 2 variants × 2 seeds, each a distinct run
    assert run_files(resumed) == run_files(uninterrupted)
    manifest = json.loads((resumed / "manifest.json").read_text())
    assert len(manifest["runs"]) == 2 * 2 * 2 and manifest["sweep"]["fields"] == ["learning_rate"]
    assert {(r["group"], r["overrides"]["learning_rate"]) for r in manifest["runs"]} == {
        (v, lr) for v in ("standard", "no-target") for lr in (1e-4, 3e-4)}


@pytest.mark.integration
def test_the_sweep_notebook_runs_on_a_tiny_sweep(tmp_path):
    out = tmp_path / "tiny"
    assert main(["sweep", "--set", "learning_rate=1e-4,3e-4", "--set", "target_period=10,100", "--variants",
                 "standard,no-target", "--seeds", "2", *TINY, "--out", str(out), "--report"]) == 0
    assert {p.name for p in (out / "figures").glob("*.pdf")} == {"sensitivity-learning_rate.pdf",
                                                                 "sensitivity-target_period.pdf"}
    executed = json.loads((out / "notebook" / "08_sweep.ipynb").read_text())
    outputs = [o for cell in executed["cells"] if cell["cell_type"] == "code" for o in cell.get("outputs", [])]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 2
    assert not [o for o in outputs if o["output_type"] == "error"]


@pytest.mark.integration
def test_the_sweep_notebook_without_a_sweep_trains_a_tiny_one(tmp_path):
    """Opened before any sweep ran (JupyterLab's default parameters), 08 says how to make one and
    trains a tiny one beside where the sweep would be, so that every cell runs."""
    from pendulum_dqn.pipeline import notebooks

    missing = tmp_path / "sweeps" / "learning_rate-target_period"
    notebooks.execute_notebook(notebooks.NOTEBOOKS / "08_sweep.py", tmp_path / "08.ipynb",
                               {"sweep_dir": str(missing), "figures_dir": str(missing / "figures")})
    executed = json.loads((tmp_path / "08.ipynb").read_text())
    shown = "".join("".join(o.get("data", {}).get("text/markdown", "")) for cell in executed["cells"]
                    for o in cell.get("outputs", []))
    assert "No sweep at" in shown and "--set learning_rate=" in shown
    assert (tmp_path / "sweeps" / "tiny-learning_rate" / "manifest.json").exists()
    assert (tmp_path / "sweeps" / "tiny-learning_rate" / "figures" / "sensitivity-learning_rate.pdf").exists()
