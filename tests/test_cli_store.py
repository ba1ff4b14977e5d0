"""The command line, run files, the manifest and load_policy."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.pipeline.cli import main
from pendulum_dqn.storage.policy import load_policy
from pendulum_dqn.storage.store import load_run, save_run
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

TINY = ["--episodes", "2", "--eval-every-episodes", "2", "--n-eval-states", "4", "--quiet"]


@pytest.mark.parametrize("flags, named", [
    (["--variants", "no-such-variant"], "--variants"),
    (["--seeds", "0"], "--seeds"),
    (["--seeds", "-3"], "--seeds"),
    (["--episodes", "0"], "--episodes"),
    (["--episodes", "ten"], "--episodes"),
    (["--gamma", "1.5"], "--gamma"),
    (["--gamma", "0"], "--gamma"),
    (["--gamma", "nan"], "--gamma"),
    (["--lr", "-0.001"], "--learning-rate"),
    (["--learning-rate", "inf"], "--learning-rate"),
    (["--replay-capacity", "64"], "--replay-capacity"),
    (["--device", "tpu"], "--device"),
    (["--no-such-flag", "1"], "--no-such-flag"),
    (["--loss", "l1"], "--loss"),
    (["--optimizer", "sgd"], "--optimizer"),
    (["--max-grad-norm", "-1"], "--max-grad-norm"),
    (["--double-q", "1"], "unrecognized arguments"),
])
def test_bad_input_one_line_no_files(tmp_path, capsys, flags, named):
    out = tmp_path / "study"
    assert main(["train", "--out", str(out), *flags]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and named in error and "Traceback" not in error
    assert not out.exists()


def test_cuda_refused_where_there_is_none(tmp_path, capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    assert main(["train", "--out", str(tmp_path / "s"), "--device", "cuda"]) == 2
    assert "--device" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_bad_input_as_a_real_process(tmp_path):
    completed = subprocess.run([sys.executable, "-m", "pendulum_dqn", "train", "--out", str(tmp_path / "s"),
                                "--gamma", "2"], capture_output=True, text=True)
    assert completed.returncode == 2
    assert completed.stderr.count("\n") == 1 and "--gamma" in completed.stderr


def test_help_documents_every_config_field(capsys):
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = capsys.readouterr().out
    for flag in ("--gamma", "--learning-rate", "--lr", "--replay-capacity", "--target-period", "--device",
                 "--epsilon-schedule", "--seeds", "--variants", "--out", "--loss", "--double-q", "--optimizer",
                 "--max-grad-norm"):
        assert flag in text
    assert "the course report's prose" in text  # the help comes from the field docstrings


def test_train_writes_runs_and_manifest(tmp_path):
    out = tmp_path / "study"
    assert main(["train", "--variants", "standard,no-target", "--seeds", "2", "--out", str(out),
                 "--gamma", "0.9", *TINY]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert [(r["group"], r["seed"]) for r in manifest["runs"]] == [
        ("standard", 0), ("standard", 1), ("no-target", 0), ("no-target", 1)]
    assert manifest["standard_config"]["gamma"] == 0.9 and manifest["threads"] == 1
    assert set(manifest["versions"]) >= {"python", "torch", "numpy"}
    assert "commit" in manifest
    for entry in manifest["runs"]:
        run = load_run(out / entry["path"])
        assert (run.spec.group, run.spec.seed) == (entry["group"], entry["seed"])
        assert run.spec.config.target_period == (1 if entry["group"] == "no-target" else 100)
    # a second train into the same folder is refused rather than mixed in
    assert main(["train", "--variants", "standard", "--seeds", "1", "--out", str(out), *TINY]) == 2


def test_force_replaces_a_study_and_removes_the_files_it_no_longer_lists(tmp_path):
    out = tmp_path / "study"
    assert main(["train", "--variants", "standard", "--seeds", "2", "--out", str(out), *TINY]) == 0
    first = {entry["path"] for entry in json.loads((out / "manifest.json").read_text())["runs"]}
    (out / "notes.npz").write_bytes(b"a file no manifest lists")
    assert main(["train", "--variants", "standard", "--seeds", "1", "--out", str(out), "--gamma", "0.9",
                 "--force", *TINY]) == 0
    second = {entry["path"] for entry in json.loads((out / "manifest.json").read_text())["runs"]}
    assert len(second) == 1 and not first & second  # another config, so another cache key
    assert {path.name for path in out.glob("*.npz")} == second | {"notes.npz"}


def test_the_gap_flags_reach_the_runs(tmp_path):
    out = tmp_path / "study"
    assert main(["train", "--variants", "standard", "--seeds", "1", "--out", str(out), "--loss", "huber",
                 "--double-q", "--optimizer", "adam", "--max-grad-norm", "10", *TINY]) == 0
    entry = json.loads((out / "manifest.json").read_text())["runs"][0]
    config = load_run(out / entry["path"]).spec.config
    assert (config.loss, config.double_q, config.optimizer, config.max_grad_norm) == ("huber", True, "adam", 10.0)
    assert config.decoupled_weight_decay == 0.0  # Adam has none, whatever weight_decay says


def test_save_load_round_trip_and_policy(tmp_path):
    result = train([RunSpec("standard", 5, DQNConfig(episodes=2, eval_every_episodes=1, n_eval_states=3))])[0]
    path = tmp_path / "run.npz"
    save_run(path, result)
    loaded = load_run(path)
    assert loaded.spec == result.spec
    np.testing.assert_array_equal(loaded.eval_return, result.eval_return)
    np.testing.assert_array_equal(loaded.loss, result.loss)
    policy = load_policy(path)
    states = np.array([[0.0, 0.0], [3.0, -2.0], [-1.0, 10.0]])
    actions = policy(states)
    assert actions.shape == (3,) and actions.dtype == np.int64
    assert np.all((actions >= 0) & (actions < 31))
    with pytest.raises(ValueError, match="shape"):
        policy(np.zeros(2))


def test_run_files_never_unpickle(tmp_path):
    """An .npz holding an object array (a pickle) is refused, not executed."""
    path = tmp_path / "evil.npz"
    np.savez(path, meta_json=np.array([{"format": 1}], dtype=object))
    with pytest.raises(ValueError, match="not a readable run file"):
        load_run(path)


def test_truncated_file_is_a_clear_error(tmp_path):
    result = train([RunSpec("standard", 0, DQNConfig(episodes=1, eval_every_episodes=1, n_eval_states=2))])[0]
    path = tmp_path / "run.npz"
    save_run(path, result)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="run file"):
        load_run(path)


@pytest.mark.parametrize("command", ["train", "baselines"])
def test_an_unwritable_out_is_one_line(capsys, command):
    """/proc refuses new entries even to root: the message names the folder and the cause."""
    assert main([command, "--out", "/proc/pendulum-dqn-test", *TINY]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "Traceback" not in error
    assert "cannot write to /proc/pendulum-dqn-test" in error and "--out" in error


def test_an_unwritable_build_is_one_line(capsys):
    assert main(["reproduce", "--build", "/proc/pendulum-dqn-test", "--smoke", "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "cannot write to /proc/pendulum-dqn-test/smoke" in error


def test_a_study_in_out_is_kept_and_a_damaged_manifest_said_so(tmp_path, capsys):
    out = tmp_path / "study"
    out.mkdir()
    (out / "manifest.json").write_text('{"runs": []}')
    assert main(["train", "--out", str(out), *TINY]) == 2
    assert "already holds a study; pass --force" in capsys.readouterr().err
    (out / "manifest.json").write_text('{"runs": [')  # cut off mid-write by something else
    assert main(["train", "--out", str(out), *TINY]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "manifest.json is damaged (not valid JSON" in error
    assert "pass --force" in error and "already holds" not in error


def test_progress_in_a_log_is_a_line_every_few_seconds():
    """Not a terminal: one line per interval and one at the end, however many updates."""
    import io

    from pendulum_dqn.pipeline.progress import LogProgress, progress_bar

    now = [0.0]
    log = io.StringIO()
    with LogProgress(total=1000, desc="training 4 runs", unit="episode", file=log, interval_s=10.0,
                     clock=lambda: now[0]) as bar:
        for step in range(1000):
            now[0] = (step + 1) / 10  # a tenth of a second per update, without rounding drift
            bar.update(1)
            bar.set_postfix(mean_return="7.5")
    lines = log.getvalue().splitlines()
    assert len(lines) == 11, lines  # 100 s of updates: one line every 10 s, then the closing one
    assert lines[-1].startswith("training 4 runs: 1000/1000 episodes, 100 s, 10.0 episode/s, mean_return=7.5")
    assert isinstance(progress_bar(total=3, desc="x", file=io.StringIO()), LogProgress)


def test_only_older_versions_of_a_studys_runs_are_superseded():
    """Without --force a study removes the files of its own runs under another key (another
    code's), never the runs of another study that shares the folder."""
    from pendulum_dqn.pipeline.run_store import StudyRuns, superseded

    config = DQNConfig(episodes=2)
    study = StudyRuns(Path("."), [RunSpec("standard", 0, config)])
    previous = {"runs": [
        {"group": "standard", "seed": 0, "path": "standard-seed0-old.npz", "config": config.to_dict()},
        {"group": "standard", "seed": 0, "path": "standard-seed0-new.npz", "config": config.to_dict()},
        {"group": "standard", "seed": 1, "path": "standard-seed1-old.npz", "config": config.to_dict()},
        {"group": "standard", "seed": 0, "path": "standard-seed0-other.npz",
         "config": DQNConfig(episodes=3).to_dict()}]}
    assert superseded(previous, study, ["standard-seed0-new.npz"], replaced=False) == ["standard-seed0-old.npz"]
    assert superseded(previous, study, ["standard-seed0-new.npz"], replaced=True) == [
        "standard-seed0-old.npz", "standard-seed1-old.npz", "standard-seed0-other.npz"]


@pytest.mark.parametrize("entry", [{}, "x", {"group": "standard", "seed": 0, "path": "../outside.npz"},
                                   {"group": "standard", "seed": 0, "path": "/tmp/elsewhere.npz"},
                                   {"group": "standard", "seed": "0", "path": "standard-seed0.npz"}])
def test_a_manifest_entry_that_is_not_a_run_in_the_folder_is_damage(tmp_path, entry):
    """Nothing outside the study folder is read or removed on a manifest's word."""
    from pendulum_dqn.storage.store import load_manifest

    (tmp_path / "manifest.json").write_text(json.dumps({"runs": [entry]}))
    with pytest.raises(ValueError, match="damaged"):
        load_manifest(tmp_path)


def test_a_damaged_baselines_index_is_recomputed_not_a_crash(tmp_path):
    from pendulum_dqn.pipeline.baseline_store import intact

    index = tmp_path / "manifest.json"
    for text in ('{"key": ', '["key"]', '{"key": "k", "sha256": 3}', '{"sha256": {}}'):
        index.write_text(text)
        assert not intact(tmp_path, ("optimal.npz",), "k", index)


def test_a_config_the_kernel_cannot_run_falls_back_with_one_line(tmp_path, capsys):
    """The run store says the reason once for the whole study (train, sweep and reproduce share it)."""
    out = tmp_path / "study"
    assert main(["train", "--variants", "standard,no-target", "--seeds", "2", "--hidden-size", "40",
                 "--out", str(out), "--workers", "1", *TINY]) == 0
    printed = capsys.readouterr().out
    assert printed.count("training on the torch engine: the CPU kernel does not support hidden_size=40") == 1
    assert {entry["engine"] for entry in json.loads((out / "manifest.json").read_text())["runs"]} == {"torch"}


def test_without_a_compiler_the_study_trains_on_torch_with_one_line(tmp_path, capsys, monkeypatch):
    """CC=/nonexistent: engine='auto' says why once and trains on the torch engine; --engine native refuses."""
    from pendulum_dqn.training.native import bindings

    monkeypatch.setenv("CC", "/nonexistent")
    monkeypatch.setenv("PENDULUM_DQN_NATIVE_CACHE", str(tmp_path / "cache"))
    bindings._kernel.cache_clear()
    try:
        out = tmp_path / "study"
        assert main(["train", "--variants", "standard", "--seeds", "1", "--out", str(out), "--workers", "1",
                     *TINY]) == 0
        printed = capsys.readouterr().out
        line = ("training on the torch engine: the CPU kernel needs a C compiler and '/nonexistent' was not found: "
                "install gcc or set CC (or train with engine='torch')")
        assert printed.count(line) == 1
        assert {entry["engine"] for entry in json.loads((out / "manifest.json").read_text())["runs"]} == {"torch"}
        assert main(["train", "--engine", "native", "--variants", "standard", "--seeds", "1",
                     "--out", str(tmp_path / "other"), *TINY]) == 2
        assert "argument --engine: the CPU kernel needs a C compiler" in capsys.readouterr().err
    finally:
        bindings._kernel.cache_clear()


def test_a_manifest_of_an_older_version_is_named_so_not_damaged(tmp_path):
    from pendulum_dqn.storage.store import load_manifest

    (tmp_path / "manifest.json").write_text(json.dumps({"runs": [
        {"variant": "standard", "seed": 0, "path": "standard-seed0.npz"}]}))
    with pytest.raises(ValueError, match="older version of this code"):
        load_manifest(tmp_path)
