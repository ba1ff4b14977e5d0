"""No phase-2 run trains under a plan other than the recorded, committed one, and each records it.

No test here trains a phase-2 run: the refusals are checked with the executor replaced by one that
fails if called, and the records on runs of an ordinary seed that the test marks as phase 2's."""

import json
import subprocess
import types

import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis import phase2_plan
from pendulum_dqn.pipeline import phase2_guard, run_store
from pendulum_dqn.pipeline.errors import PipelineError
from pendulum_dqn.training import executor
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

TINY = DQNConfig(episodes=2, eval_every_episodes=1, n_eval_states=3, n_test_states=3)
PROVENANCE = {"plan_digest": "d" * 64, "plan_commit": "c" * 40, "trained_at_commit": "e" * 40, "tree_clean": True}


def stand_in_plan(folder, digest="a" * 64, recorded=("a" * 64,), probe=None):
    """A plan module's interface over a file of ``folder``, with the real plan's first probe run."""
    if probe is None:
        probe = phase2_plan.probe_digest(train([phase2_plan.PROBE_SPECS[0]], engine="native"))
    (folder / "plan.py").write_text("TESTS = ()\n")
    (folder / "plan.sha256").write_text("\n".join(recorded) + "\n")
    return types.SimpleNamespace(source_paths=lambda: [folder / "plan.py"], DIGESTS=folder / "plan.sha256",
                                 digest=lambda: digest, recorded_digests=lambda: list(recorded),
                                 PROBE_SPECS=phase2_plan.PROBE_SPECS[:1], probe_digest=phase2_plan.probe_digest,
                                 PROBE_DIGEST=probe)


def git(folder, *arguments):
    subprocess.run(["git", *arguments], cwd=folder, check=True, capture_output=True,
                   env={"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
                        "GIT_COMMITTER_EMAIL": "t@t", "PATH": "/usr/bin:/bin"})


def test_a_plan_other_than_the_last_recorded_is_refused(tmp_path):
    with pytest.raises(PipelineError, match="refusing to train phase-2 runs.*deviation"):
        phase2_guard.plan_provenance(stand_in_plan(tmp_path, digest="b" * 64))


def test_a_committed_plan_gives_its_commit_and_an_uncommitted_one_is_refused(tmp_path):
    plan = stand_in_plan(tmp_path)
    git(tmp_path, "init", "-q")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "the plan, alone")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True).stdout.strip()
    provenance = phase2_guard.plan_provenance(plan)
    assert provenance == {"plan_digest": "a" * 64, "plan_commit": head, "trained_at_commit": head, "tree_clean": True}
    recorded_probe, plan.PROBE_DIGEST = plan.PROBE_DIGEST, "f" * 64  # training code that computes otherwise
    with pytest.raises(PipelineError, match="probe runs other bits"):
        phase2_guard.plan_provenance(plan)
    plan.PROBE_DIGEST = recorded_probe
    (tmp_path / "other.py").write_text("x = 1\n")
    git(tmp_path, "add", "other.py")
    with pytest.raises(PipelineError, match="uncommitted changes in the checkout"):
        phase2_guard.plan_provenance(plan)
    git(tmp_path, "commit", "-q", "-m", "more code")
    (tmp_path / "plan.py").write_text("TESTS = ('changed',)\n")
    with pytest.raises(PipelineError, match="plan's sources or its digests have uncommitted"):
        phase2_guard.plan_provenance(plan)


def test_outside_git_a_phase_2_run_is_refused(tmp_path):
    with pytest.raises(PipelineError, match="outside a git checkout"):
        phase2_guard.plan_provenance(stand_in_plan(tmp_path))


def test_the_repositorys_plan_is_phase_2s_and_training_refuses_before_anything_runs(tmp_path, monkeypatch):
    """With the recorded digest made to differ, a phase-2 seed is refused before the executor starts."""
    monkeypatch.setattr(phase2_plan, "recorded_digests", lambda: ["0" * 64])

    def no_training(*arguments, **keywords):
        raise AssertionError("a phase-2 run reached the executor")

    monkeypatch.setattr(executor, "run_specs", no_training)
    spec = RunSpec("standard", phase2_plan.FIRST_SEED, TINY)
    with pytest.raises(PipelineError, match="refusing"):
        run_store.ensure_runs(tmp_path / "runs", [spec], workers=1, log=print, quiet=True)
    assert not list((tmp_path / "runs").glob("*.npz"))


def test_a_phase_2_run_records_its_provenance_and_keeps_it_when_resumed(tmp_path, monkeypatch):
    """Seed 0 stands in for a phase-2 seed. Its provenance is written before it trains, so a run file
    whose manifest was never written keeps it; a file without it is trained again."""
    monkeypatch.setattr(run_store, "is_phase2", lambda spec: spec.seed == 0)
    monkeypatch.setattr(run_store, "plan_provenance", lambda: PROVENANCE)
    folder, specs = tmp_path / "runs", [RunSpec("standard", 0, TINY), RunSpec("standard", 1, TINY)]

    def entries():
        return {entry["seed"]: entry for entry in json.loads((folder / "manifest.json").read_text())["runs"]}

    assert run_store.ensure_runs(folder, specs, workers=1, log=print, quiet=True) == 2
    assert entries()[0]["phase2"] == PROVENANCE and "phase2" not in entries()[1]
    (folder / "manifest.json").unlink()  # as if the command had been killed before its manifest
    assert run_store.ensure_runs(folder, specs, workers=1, log=print, quiet=True) == 0
    assert entries()[0]["phase2"] == PROVENANCE
    (folder / "manifest.json").unlink()
    (folder / run_store.PROVENANCE_FILE).unlink()
    assert run_store.ensure_runs(folder, specs, workers=1, log=print, quiet=True) == 1  # seed 0 again
    assert entries()[0]["phase2"] == PROVENANCE


def test_a_phase_2_run_on_the_torch_engine_is_refused(tmp_path, monkeypatch):
    def no_training(*arguments, **keywords):
        raise AssertionError("a phase-2 run reached the executor")

    monkeypatch.setattr(executor, "run_specs", no_training)
    spec = RunSpec("standard", phase2_plan.FIRST_SEED, TINY)
    with pytest.raises(PipelineError, match="torch engine"):
        run_store.ensure_runs(tmp_path / "runs", [spec], workers=1, log=print, quiet=True, engine="torch")
    assert not list((tmp_path / "runs").glob("*.npz"))


def test_this_checkouts_training_code_gives_the_plans_probe_bits():
    assert phase2_guard.training_probe() == phase2_plan.PROBE_DIGEST


def test_the_smoke_budget_trains_the_plans_arms_on_runs_that_are_not_phase_2s():
    from pendulum_dqn.analysis import phase2_plan
    from pendulum_dqn.pipeline.study_definition import FULL, SMOKE

    assert FULL.phase2_specs() == phase2_plan.specs()
    smoke = SMOKE.phase2_specs()
    assert {spec.group for spec in smoke} == {arm.name for arm in phase2_plan.ARMS}
    assert not any(map(phase2_plan.is_phase2, smoke))
    confirmed = next(spec for spec in smoke if spec.group == "confirmed")
    assert confirmed.config.double_q and confirmed.config.episodes == SMOKE.episodes


def test_the_phase_2_summary_counts_what_the_manifest_records():
    from pendulum_dqn.pipeline.phase2_report import provenance

    class Manifest:
        manifest = {"runs": [{"phase2": {"plan_digest": "d", "plan_commit": "p", "trained_at_commit": "t"}},
                             {"phase2": {"plan_digest": "d", "plan_commit": "p", "trained_at_commit": "u"}}, {}]}

    record = provenance(Manifest())
    assert record["plan_digests"] == {"d": 2} and record["plan_commits"] == {"p": 2}
    assert record["trained_at_commits"] == {"t": 1, "u": 1} and record["runs_without_provenance"] == 1


def test_the_course_readout_is_each_runs_best_moving_average():
    import numpy as np

    from pendulum_dqn.pipeline.phase2_report import smoothed_best

    returns = np.array([[0.0, 2.0, 4.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0, 7.0]])
    assert smoothed_best(returns, 2).tolist() == [3.0, 4.0]
    assert smoothed_best(returns, 1).tolist() == [4.0, 7.0]
    assert smoothed_best(returns, 5).tolist() == [1.2, 2.2]
