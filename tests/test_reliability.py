"""Crashes, resumes, locks, determinism and strict input (the reliability guarantees)."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.storage.locking import LockedError, exclusive_lock
from pendulum_dqn.storage.store import load_run
from pendulum_dqn.storage.study import Study

TRAIN = [sys.executable, "-m", "pendulum_dqn", "train", "--variants", "standard,no-replay", "--seeds", "2",
         "--eval-every-episodes", "5", "--n-eval-states", "5", "--workers", "1", "--threads", "1", "--quiet"]


def train(out: Path, episodes: int, **popen):
    return subprocess.Popen([*TRAIN, "--episodes", str(episodes), "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **popen)


EPISODES = 100  # four runs of about 2.5 s each here: the kills below land while runs remain
POLL_S = 0.02
WAIT_S = 120
"""How often, and at most how long, a test looks for the event it waits for (a bound, not a clock to beat)."""


def wait_for(event, process, what: str) -> None:
    """Poll ``event()`` until it holds; fail if ``process`` ends first, or after WAIT_S of polling
    (a bound on a hung test, not a speed to beat)."""
    for _ in range(int(WAIT_S / POLL_S)):
        if event():
            return
        assert process.poll() is None, f"train ended before {what}: {process.stderr.read()}"
        time.sleep(POLL_S)
    pytest.fail(f"no {what} after {WAIT_S} s of polling")


def lock_held(folder: Path, process) -> bool:
    """Whether ``process`` holds the folder's lock: its holder writes "process PID" into it once
    locked, before anything else is written (read, never probed, so the test cannot take it)."""
    lock = folder / ".lock"
    return lock.exists() and lock.read_text().strip() == f"process {process.pid}"


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.glob("*.npz"))}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("uninterrupted")
    process = train(out, EPISODES)
    assert process.wait(timeout=300) == 0, process.stderr.read()
    return out


@pytest.mark.integration
def test_same_inputs_same_bytes(uninterrupted, tmp_path):
    process = train(tmp_path / "again", EPISODES)
    assert process.wait(timeout=300) == 0
    assert digests(tmp_path / "again") == digests(uninterrupted) and len(digests(uninterrupted)) == 4


@pytest.mark.integration
@pytest.mark.parametrize("moment", ["lock taken", "first run saved"])
def test_kill_9_leaves_nothing_readable_as_valid_and_a_rerun_equals_an_uninterrupted_one(
        uninterrupted, tmp_path, moment):
    """kill -9 at an event: once train holds its lock (before any run is saved), or once the first
    run file is saved (runs still training)."""
    out = tmp_path / "killed"
    process = train(out, EPISODES)
    if moment == "lock taken":
        wait_for(lambda: lock_held(out, process), process, "the lock")
    else:
        wait_for(lambda: any(out.glob("*.npz")), process, "a saved run")
    os.kill(process.pid, signal.SIGKILL)
    assert process.wait(timeout=30) == -signal.SIGKILL
    # whatever is left: no manifest unless complete, and any run file present is whole
    if (out / "manifest.json").exists():
        Study.load(out)
    for path in out.glob("*.npz"):
        load_run(path)
    assert not [p for p in out.glob("*") if p.name.endswith(".npz.tmp") and not p.name.startswith(".")]

    saved = len(list(out.glob("*.npz")))
    rerun = train(out, EPISODES)
    assert rerun.wait(timeout=300) == 0, rerun.stderr.read()
    if saved:  # the rerun keeps the runs that were saved and trains only the rest
        assert f"resuming: {saved} of 4 runs already saved, training {4 - saved}" in rerun.stdout.read()
    assert digests(out) == digests(uninterrupted)
    Study.load(out)


@pytest.mark.integration
def test_a_second_train_into_the_same_folder_is_refused_while_the_first_runs(tmp_path):
    out = tmp_path / "busy"
    first = train(out, 400)
    try:
        wait_for(lambda: lock_held(out, first), first, "the lock")
        second = subprocess.run([*TRAIN, "--episodes", "2", "--out", str(out)], capture_output=True, text=True,
                                timeout=120)
        assert second.returncode == 2
        assert "in use" in second.stderr and second.stderr.count("\n") == 1
    finally:
        first.kill()
        first.wait()


def test_lock_is_exclusive_and_released_on_exit(tmp_path):
    with exclusive_lock(tmp_path / ".lock", "the build folder"):
        with pytest.raises(LockedError, match="the build folder is in use by process"):
            with exclusive_lock(tmp_path / ".lock", "the build folder"):
                pass
    with exclusive_lock(tmp_path / ".lock", "the build folder"):
        pass


@pytest.mark.integration
def test_a_damaged_run_file_is_detected_on_load(uninterrupted, tmp_path):
    copy = tmp_path / "copy"
    copy.mkdir()
    for path in uninterrupted.glob("*"):
        (copy / path.name).write_bytes(path.read_bytes())
    victim = copy / json.loads((copy / "manifest.json").read_text())["runs"][1]["path"]
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0xFF  # one flipped byte inside an array: still a readable .npz
    victim.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="damaged"):
        Study.load(copy)


@pytest.mark.parametrize("field, value, error", [
    ("gamma", float("nan"), ValueError), ("learning_rate", float("inf"), ValueError),
    ("gamma", "0.9", TypeError), ("episodes", 1.5, TypeError), ("batch_size", True, TypeError),
    ("device", 3, TypeError), ("epsilon_start", 1.5, ValueError), ("epsilon_schedule", "cosine", ValueError),
    ("loss", "l1", ValueError), ("optimizer", "sgd", ValueError), ("max_grad_norm", -1.0, ValueError),
    ("double_q", 1, TypeError), ("double_q", "true", TypeError), ("max_grad_norm", True, TypeError)])
def test_config_refuses_bad_values_naming_the_field(field, value, error):
    with pytest.raises(error, match=field):
        DQNConfig(**{field: value})


@pytest.mark.integration
def test_manifest_records_thread_count_and_hashes(uninterrupted):
    manifest = json.loads((uninterrupted / "manifest.json").read_text())
    assert manifest["threads"] == 1
    assert all(len(entry["sha256"]) == 64 for entry in manifest["runs"])
    assert np.isfinite(manifest["runs"][0]["wall_time_s"])


@pytest.mark.integration
def test_summary_json_is_byte_identical_for_identical_studies(uninterrupted, tmp_path):
    from pendulum_dqn.pipeline.summary import summary, write_summary

    process = train(tmp_path / "twin", EPISODES)
    assert process.wait(timeout=300) == 0
    first, second = tmp_path / "first.json", tmp_path / "second.json"
    write_summary(first, summary(Study.load(uninterrupted), None, None))
    write_summary(second, summary(Study.load(tmp_path / "twin"), None, None))
    assert first.read_bytes() == second.read_bytes()
