"""The literate pipeline: every notebook executed by papermill with smoke parameters,
the run cache, parameter checking, and a failing notebook reported by name and cell."""

import json
import shutil

import pytest

from pendulum_dqn.agent.config import VARIANTS, variant_config
from pendulum_dqn.agent.gap import ARMS, arm_config
from pendulum_dqn.pipeline import reproduce
from pendulum_dqn.training.trainer import RunSpec


@pytest.fixture(scope="module")
def smoke_build(tmp_path_factory):
    build = tmp_path_factory.mktemp("build")
    specs, gap_specs = reproduce.SMOKE.ablation_specs(), reproduce.SMOKE.gap_specs()
    studies = [reproduce.StudyRuns(build / "runs", specs), reproduce.StudyRuns(build / "gap", gap_specs)]
    assert reproduce.ensure_studies(studies, workers=1, log=print, quiet=True) == len(specs) + len(gap_specs)
    assert reproduce.ensure_baselines(build / "baselines", reproduce.SMOKE, log=print)
    return build, specs


def test_every_notebook_runs_with_smoke_parameters(smoke_build):
    build, _ = smoke_build
    for source, name, parameters in reproduce.notebook_runs(build, reproduce.SMOKE):
        output = build / "notebooks" / f"{name}.ipynb"
        reproduce.execute_notebook(reproduce.NOTEBOOKS / source, output, parameters)
        executed = json.loads(output.read_text())
        outputs = [o for cell in executed["cells"] if cell["cell_type"] == "code" for o in cell.get("outputs", [])]
        assert outputs, name
        if name.startswith(("03", "04")):  # the figures show as pictures, not as "<Figure size ...>"
            assert sum("image/png" in o.get("data", {}) for o in outputs) >= 3, name
    summary = json.loads((build / "results" / "summary.json").read_text())
    assert set(summary["agents"]) == {*VARIANTS, "q-learning", "optimal"}
    for variant in VARIANTS:
        entry = summary["agents"][variant]
        assert entry["seeds"] == reproduce.SMOKE.seeds
        assert len(entry["final_discounted"]["values"]) == reproduce.SMOKE.seeds
        for score in ("final_discounted", "best_discounted", "tail_discounted", "final_undiscounted"):
            assert {"mean", "std", "ci95", "iqm", "iqm_ci95", "values", "evaluation_se"} <= set(entry[score])
        assert (build / "figures" / f"{variant}-policy.pdf").stat().st_size > 0
    assert_summary_contract(summary, reproduce.SMOKE)
    macros = (build / "results" / "macros.tex").read_text()
    assert r"\newcommand{\StandardFinalDiscountedMean}" in macros
    assert r"\newcommand{\StudyWallTimeMinutes}{n/a}" not in macros  # the training time, from the manifest
    assert (build / "figures" / "performance-profile.pdf").stat().st_size > 0
    gap = json.loads((build / "results" / "gap.json").read_text())
    assert set(gap["arms"]) == set(ARMS) and len(gap["seeds"]) == reproduce.SMOKE.gap_seeds  # JSON sorts keys
    assert r"\newcommand{\GapTunedShare}" in (build / "results" / "gap-macros.tex").read_text()
    assert (build / "figures" / "gap-share.pdf").stat().st_size > 0
    assert not list(build.glob("notebooks/.*.input.ipynb")), "temporary notebooks left behind"


def test_two_studies_train_in_one_pass_sharing_a_run(tmp_path):
    """A run both studies list is trained once and saved in both; a study that trains nothing
    on a later call keeps the time it was trained in."""
    config = reproduce.SMOKE.config()
    shared = RunSpec("standard", 0, config)
    first = [shared, RunSpec("standard", 1, config)]
    second = [shared, RunSpec("standard+huber", 0, arm_config("+huber", config))]
    studies = [reproduce.StudyRuns(tmp_path / "a", first), reproduce.StudyRuns(tmp_path / "b", second)]
    assert reproduce.ensure_studies(studies, workers=1, log=print, quiet=True) == 3
    a, b = (json.loads((tmp_path / name / "manifest.json").read_text()) for name in "ab")
    assert a["trained_runs"] == b["trained_runs"] == 3 and a["wall_time_s"] == b["wall_time_s"] > 0
    assert (tmp_path / "a" / a["runs"][0]["path"]).read_bytes() == (tmp_path / "b" / b["runs"][0]["path"]).read_bytes()
    more = RunSpec("standard+huber", 1, arm_config("+huber", config))
    studies[1] = reproduce.StudyRuns(tmp_path / "b", [*second, more])
    assert reproduce.ensure_studies(studies, workers=1, log=print, quiet=True) == 1
    again_a, again_b = (json.loads((tmp_path / name / "manifest.json").read_text()) for name in "ab")
    assert again_a["wall_time_s"] == a["wall_time_s"] and again_a["trained_runs"] == 3
    assert again_b["trained_runs"] == 1 and len(again_b["runs"]) == 3


def test_second_call_trains_nothing(smoke_build):
    build, specs = smoke_build
    assert reproduce.ensure_runs(build / "runs", specs, workers=1, log=print, quiet=True) == 0
    assert not reproduce.ensure_baselines(build / "baselines", reproduce.SMOKE, log=print)


def test_damaged_run_is_recomputed(smoke_build, capsys):
    build, specs = smoke_build
    manifest = json.loads((build / "runs" / "manifest.json").read_text())
    damaged = build / "runs" / manifest["runs"][0]["path"]
    damaged.write_bytes(damaged.read_bytes()[:-10])
    assert reproduce.ensure_runs(build / "runs", specs, workers=1, log=print, quiet=True) == 1
    assert "recomputing" in capsys.readouterr().out


def test_cache_key_changes_with_config_seed_and_variant():
    config = reproduce.SMOKE.config()
    code = reproduce.code_version(reproduce.TRAINING_SOURCES)
    key = reproduce.run_key(RunSpec("standard", 0, config), reproduce.PendulumConfig(), code)
    assert key == reproduce.run_key(RunSpec("standard", 0, config), reproduce.PendulumConfig(), code)
    others = [RunSpec("standard", 1, config), RunSpec("no-target", 0, variant_config("no-target", config)),
              RunSpec("standard", 0, variant_config("standard", config.__class__(**{**config.to_dict(),
                                                                                   "gamma": 0.9})))]
    assert all(reproduce.run_key(spec, reproduce.PendulumConfig(), code) != key for spec in others)
    assert reproduce.run_key(RunSpec("standard", 0, config), reproduce.PendulumConfig(), code + "x") != key


NOTEBOOK = """# %% tags=["parameters"]
count = 3
label = "x"

# %%
print(label * count)

# %%
raise RuntimeError("this cell fails on purpose")
"""


def test_unknown_or_mistyped_parameter_is_refused(tmp_path):
    source = tmp_path / "tiny.py"
    source.write_text(NOTEBOOK)
    with pytest.raises(reproduce.PipelineError, match="unknown parameter 'cuont'"):
        reproduce.execute_notebook(source, tmp_path / "out.ipynb", {"cuont": 2})
    with pytest.raises(reproduce.PipelineError, match="'count' must be int like its default 3"):
        reproduce.execute_notebook(source, tmp_path / "out.ipynb", {"count": "two"})


def test_failing_notebook_names_notebook_and_cell(tmp_path):
    source = tmp_path / "tiny.py"
    source.write_text(NOTEBOOK)
    pattern = r"tiny\.py failed in code cell 3 \(starting .raise RuntimeError.*RuntimeError: this cell fails"
    with pytest.raises(reproduce.PipelineError, match=pattern):
        reproduce.execute_notebook(source, tmp_path / "out.ipynb", {"count": 2})


@pytest.mark.skipif(shutil.which("latexmk") is None, reason="latexmk is not installed (CI installs it)")
def test_pdf_builds_and_is_byte_identical(smoke_build):
    build, _ = smoke_build
    if not (build / "results" / "macros.tex").exists():
        pytest.skip("needs the notebooks' outputs (test_every_notebook_runs_with_smoke_parameters)")
    first = reproduce.build_pdf(build).read_bytes()
    second = reproduce.build_pdf(build).read_bytes()
    assert first[:5] == b"%PDF-" and first == second


def test_failing_notebook_stops_reproduce_and_leaves_no_stale_report(smoke_build, tmp_path, monkeypatch):
    build, _ = smoke_build
    (build / "results").mkdir(exist_ok=True)
    (build / "results" / "summary.json").write_text("{}")  # an earlier build's output
    (build / "report").mkdir(exist_ok=True)
    (build / "report" / "main.pdf").write_bytes(b"%PDF- stale")
    broken = tmp_path / "broken.py"
    broken.write_text(NOTEBOOK)
    monkeypatch.setattr(reproduce, "notebook_runs", lambda build, budget: [(broken.name, "broken", {})])
    monkeypatch.setattr(reproduce, "NOTEBOOKS", tmp_path)
    with pytest.raises(reproduce.PipelineError, match="broken.py failed in code cell 3"):
        reproduce.reproduce(build, smoke=True, workers=1, log=print, quiet=True)
    assert not (build / "results" / "summary.json").exists()
    assert not (build / "report" / "main.pdf").exists()


def test_cache_key_hashes_every_module_the_trainer_runs():
    """The modules a fresh interpreter loads for the trainer and the run files are all hashed.

    The package's own ``__init__`` (the public face, which also loads the Gymnasium form) is
    kept out by a bare stand-in for the top-level package; the subpackages' ``__init__`` files
    that do load hold only a docstring, so they cannot change a number.
    """
    import ast
    import subprocess
    import sys

    code = ("import pathlib, sys, types; bare = types.ModuleType('pendulum_dqn'); "
            f"bare.__path__ = [{str(reproduce.PACKAGE)!r}]; sys.modules['pendulum_dqn'] = bare; "
            "import pendulum_dqn.training.trainer, pendulum_dqn.storage.store; "
            "print(' '.join(sorted(m.__file__ for n, m in sys.modules.items() if n.startswith('pendulum_dqn.'))))")
    files = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    loaded = {str(reproduce.Path(f).relative_to(reproduce.PACKAGE)) for f in files}
    inits = {name for name in loaded if name.endswith("__init__.py")}
    for name in inits:
        body = ast.parse((reproduce.PACKAGE / name).read_text()).body
        assert len(body) == 1 and isinstance(body[0], ast.Expr), f"{name} holds code the cache key does not hash"
    assert loaded - inits <= set(reproduce.TRAINING_SOURCES), loaded - inits - set(reproduce.TRAINING_SOURCES)
    assert {"training/torch_engine/gradients.py", "training/torch_engine/optimizer.py", "training/trainer.py",
            "agent/replay.py", "training/engines.py", "training/native/kernel.py", "training/native/dqn.c",
            "training/native/pendulum.c", "training/native/pendulum.h"} <= set(reproduce.TRAINING_SOURCES)


def assert_summary_contract(summary: dict, budget) -> None:
    """The fields other tools read, and no verdict that contradicts its own interval."""
    from pendulum_dqn.analysis.claims import CLAIMS
    from pendulum_dqn.analysis.verdicts import VERDICTS, Equivalence

    assert summary["study"]["seeds"] == {variant: budget.seeds for variant in VARIANTS}
    assert summary["evaluation"]["validation_states"] == budget.n_eval_states
    assert summary["evaluation"]["test_states"] == budget.n_test_states
    optimal = summary["optimal"]
    for name in ("expected_start_value", "test_discounted", "test_discounted_se"):
        assert isinstance(optimal[name], float), name
    assert [claim["id"] for claim in summary["claims"]] == [claim.id for claim in CLAIMS]
    for claim, declared in zip(summary["claims"], CLAIMS):
        assert {"id", "claim", "verdict", "measured", "ci95", "power", "stability"} <= set(claim)
        assert claim["verdict"] in VERDICTS
        assert claim["verdict"] == declared.rule.verdict(*claim["ci95"]), claim["id"]
        if isinstance(declared.rule, Equivalence):
            assert (claim["target"], claim["margin"]) == (declared.rule.target, declared.rule.margin)
