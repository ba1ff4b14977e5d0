"""The literate pipeline: every notebook executed by papermill with smoke parameters,
the run cache, parameter checking, and a failing notebook reported by name and cell."""

import json
import shutil
from pathlib import Path

import pytest

from pendulum_dqn.agent.config import VARIANTS, variant_config
from pendulum_dqn.agent.factors import cell_config
from pendulum_dqn.analysis import phase2_plan
from pendulum_dqn.analysis.diagnostics import SERIES
from pendulum_dqn.analysis.narration import VARIANT_WHY
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.pipeline import baseline_store, cli, errors, notebooks, pdf, reproduce, run_store, study_definition
from pendulum_dqn.pipeline.latex import latex_escape
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.protocol import RunSpec

from . import report_layout
from .notebook_outputs import notebook_problems
from .report_layout import layout_problems

FULL_BUILD = Path(__file__).resolve().parents[1] / "build"
"""Where ``nox -s reproduce`` writes the full build; its layout is tested when it is there."""

HUBER = [1, -1, -1, -1, -1, -1]
"""A factorial cell: the Huber loss alone."""


@pytest.fixture(scope="module")
def smoke_build(tmp_path_factory):
    build = tmp_path_factory.mktemp("build")
    specs, gap_specs = study_definition.SMOKE.ablation_specs(), study_definition.SMOKE.gap_specs()
    phase2_specs = study_definition.SMOKE.phase2_specs()  # the plan's arms on seeds that are not phase 2's
    studies = [run_store.StudyRuns(build / "runs", specs), run_store.StudyRuns(build / "gap", gap_specs),
               run_store.StudyRuns(build / "phase2", phase2_specs)]
    assert run_store.ensure_studies(studies, workers=1, log=print, quiet=True) == len(
        specs) + len(gap_specs) + len(phase2_specs)
    confirmed = study_definition.choose_confirmation_cell(Study.load(build / "gap"), build / "gap")
    assert study_definition.confirmation_cell(build / "gap") == confirmed
    confirmation = study_definition.SMOKE.confirmation_specs(confirmed)
    assert run_store.ensure_runs(build / "confirmation", confirmation, workers=1, log=print, quiet=True) == 2
    # the extension (reproduce --extend), so that the report's notebook and PDF include it
    extension = study_definition.SMOKE.extension_specs(Study.load(build / "runs"), confirmed)
    assert all(spec.config.episodes == 2 * study_definition.SMOKE.episodes for spec in extension)
    assert run_store.ensure_runs(build / "extension", extension, workers=1, log=print, quiet=True) == len(extension)
    assert baseline_store.ensure_baselines(build / "baselines", study_definition.SMOKE, log=print)
    return build, specs


@pytest.fixture(scope="module")
def executed_build(smoke_build):
    """The smoke build with every notebook executed, in the pipeline's order."""
    build, _ = smoke_build
    for source, name, parameters in notebooks.notebook_runs(build, study_definition.SMOKE):
        notebooks.execute_notebook(notebooks.NOTEBOOKS / source, build / "notebooks" / f"{name}.ipynb", parameters)
    return build


@pytest.mark.integration
def test_every_notebook_runs_with_smoke_parameters(executed_build):
    build = executed_build
    for _, name, _ in notebooks.notebook_runs(build, study_definition.SMOKE):
        executed = json.loads((build / "notebooks" / f"{name}.ipynb").read_text())
        outputs = [o for cell in executed["cells"] if cell["cell_type"] == "code" for o in cell.get("outputs", [])]
        assert outputs, name
        assert notebook_problems(build / "notebooks" / f"{name}.ipynb") == [], name
        if name.startswith(("03", "04")):  # the figures show as pictures, not as "<Figure size ...>"
            assert sum("image/png" in o.get("data", {}) for o in outputs) >= 3, name
        if name.startswith("04"):  # its own variant's why, stated before its results
            variant = name.split("_ablation-")[1]
            assert name == notebooks.ablation_notebook(variant)
            shown = "".join("".join(o.get("data", {}).get("text/markdown", "")) for o in outputs)
            assert VARIANT_WHY[variant][0] in shown, name
    summary = json.loads((build / "results" / "summary.json").read_text())
    assert set(summary["agents"]) == {*VARIANTS, "q-learning", "optimal"}
    for variant in VARIANTS:
        entry = summary["agents"][variant]
        assert entry["seeds"] == study_definition.SMOKE.seeds
        assert len(entry["final_discounted"]["values"]) == study_definition.SMOKE.seeds
        for score in ("final_discounted", "best_discounted", "tail_discounted", "final_undiscounted"):
            assert {"mean", "std", "ci95", "iqm", "iqm_ci95", "values", "evaluation_se"} <= set(entry[score])
        assert (build / "figures" / f"{variant}-policy.pdf").stat().st_size > 0
    assert_summary_contract(summary, study_definition.SMOKE)
    macros = (build / "results" / "macros.tex").read_text()
    assert r"\newcommand{\StandardFinalDiscountedMean}" in macros
    assert r"\newcommand{\StudyWallTimeMinutes}{n/a}" not in macros  # the training time, from the manifest
    for figure in ("performance-profile", "collapse", "gap-effects", "gap-cells"):
        assert (build / "figures" / f"{figure}.pdf").stat().st_size > 0, figure
    gap = json.loads((build / "results" / "gap.json").read_text())
    assert gap == summary["gap"]
    assert not summary["phase2"]["planned"] and summary["phase2"]["seeds"] == {
        arm: study_definition.SMOKE.phase2_seeds for arm in ("standard", "no-target", "no-replay",
                                                            "no-replay-no-target", "confirmed")}
    assert {test["id"] for test in summary["phase2"]["tests"]} == {test.id for test in phase2_plan.TESTS}
    assert summary["replication"]["sizes"] == list(study_definition.SMOKE.replication_sizes)
    assert summary["replication"]["rows"] and (build / "figures" / "replication.pdf").stat().st_size > 0
    # phase 2's own seeds, decided by the replication's fast twins, give the plan's verdicts (every arm
    # holds the same seeds here; in the full build no-replay's 20 extra seeds are outside the pool)
    course = {test["id"]: test["verdict"] for test in summary["phase2"]["tests"] if test["family"] == "course"}
    assert summary["replication"]["phases"]["phase 2"]["t/final/holm"] == course
    table = (build / "results" / "confirmatory-table.tex").read_text()
    assert all(latex_escape(test.claim) in table for test in phase2_plan.TESTS)  # one row per planned test
    assert set(summary["phase2"]["per_seed"]["tests"]) == {test.id for test in phase2_plan.TESTS}
    assert len(summary["optimum"]["per_state"]) == study_definition.SMOKE.n_test_states
    assert r"\newcommand{\GapConfirmShare}" in (build / "results" / "gap-macros.tex").read_text()
    assert not list(build.glob("notebooks/.*.input.ipynb")), "temporary notebooks left behind"


def test_two_studies_train_in_one_pass_sharing_a_run(tmp_path):
    """A run both studies list is trained once and saved in both; a study that trains nothing
    on a later call keeps the time it was trained in."""
    config = study_definition.SMOKE.config()
    shared = RunSpec("standard", 0, config)
    first = [shared, RunSpec("standard", 1, config)]
    second = [shared, RunSpec("gap+huber", 0, cell_config(HUBER, config))]
    studies = [run_store.StudyRuns(tmp_path / "a", first), run_store.StudyRuns(tmp_path / "b", second)]
    assert run_store.ensure_studies(studies, workers=1, log=print, quiet=True) == 3
    a, b = (json.loads((tmp_path / name / "manifest.json").read_text()) for name in "ab")
    assert a["trained_runs"] == b["trained_runs"] == 3 and a["wall_time_s"] == b["wall_time_s"] > 0
    assert (tmp_path / "a" / a["runs"][0]["path"]).read_bytes() == (tmp_path / "b" / b["runs"][0]["path"]).read_bytes()
    more = RunSpec("gap+huber", 1, cell_config(HUBER, config))
    studies[1] = run_store.StudyRuns(tmp_path / "b", [*second, more])
    assert run_store.ensure_studies(studies, workers=1, log=print, quiet=True) == 1
    again_a, again_b = (json.loads((tmp_path / name / "manifest.json").read_text()) for name in "ab")
    assert again_a["wall_time_s"] == a["wall_time_s"] and again_a["trained_runs"] == 3
    assert again_b["trained_runs"] == 1 and len(again_b["runs"]) == 3


@pytest.mark.integration
def test_second_call_trains_nothing(smoke_build):
    build, specs = smoke_build
    assert run_store.ensure_runs(build / "runs", specs, workers=1, log=print, quiet=True) == 0
    assert not baseline_store.ensure_baselines(build / "baselines", study_definition.SMOKE, log=print)


@pytest.mark.integration
def test_phase_2_design_from_a_build(smoke_build, capsys):
    """``design`` prints every planned test's power from phase 1's runs and trains nothing."""
    build, _ = smoke_build
    before = sorted(build.rglob("*.npz"))
    assert cli.main(["design", "--build", str(build)]) == 0
    out = capsys.readouterr().out
    assert all(test.id in out for test in phase2_plan.TESTS) and "multiply-adds" in out
    assert sorted(build.rglob("*.npz")) == before
    assert cli.main(["design", "--build", str(build / "nothing")]) == 2
    assert "run `nox -s reproduce` first" in capsys.readouterr().err


@pytest.mark.integration
def test_damaged_run_is_recomputed(smoke_build, capsys):
    build, specs = smoke_build
    manifest = json.loads((build / "runs" / "manifest.json").read_text())
    damaged = build / "runs" / manifest["runs"][0]["path"]
    damaged.write_bytes(damaged.read_bytes()[:-10])
    assert run_store.ensure_runs(build / "runs", specs, workers=1, log=print, quiet=True) == 1
    assert "recomputing" in capsys.readouterr().out


def test_code_version_ignores_docstrings_and_comments_but_not_code(tmp_path, monkeypatch):
    module = ('"""A module."""\n\nK = 2\n"""An attribute\'s docstring."""\n\n\ndef f(x):\n    """Twice x."""\n'
              '    if x:\n        "a string that computes nothing"\n    return K * x  # doubled\n')
    reworded = ('"""The module, reworded."""\n\nK = 2\n"""Reworded."""\n\n\ndef f(x):\n    """x, twice."""\n'
                '    if x:\n        pass\n    return K * x  # why\n')
    changed = module.replace("K = 2", "K = 3")
    kernel = "/* a kernel */ int f(int x) { return 2 * x; }\n"
    monkeypatch.setattr(run_store, "PACKAGE", tmp_path)
    versions = []
    recommented = kernel.replace("a k", "the k")
    for python, c in ((module, kernel), (reworded, kernel), (changed, kernel), (module, recommented)):
        (tmp_path / "m.py").write_text(python)
        (tmp_path / "k.c").write_text(c)
        versions.append(run_store.code_version(("m.py", "k.c")))
    assert versions[0] == versions[1]  # docstrings and comments retrain nothing
    assert len({versions[0], versions[2], versions[3]}) == 3  # code does, and the C source as it is


def test_cache_key_changes_with_config_seed_variant_code_and_engine():
    config = study_definition.SMOKE.config()
    code = run_store.code_version(run_store.TRAINING_SOURCES)
    key = run_store.run_key(RunSpec("standard", 0, config), PendulumConfig(), code)
    assert key == run_store.run_key(RunSpec("standard", 0, config), PendulumConfig(), code)
    others = [RunSpec("standard", 1, config), RunSpec("no-target", 0, variant_config("no-target", config)),
              RunSpec("standard", 0, variant_config("standard", config.__class__(**{**config.to_dict(),
                                                                                   "gamma": 0.9})))]
    assert all(run_store.run_key(spec, PendulumConfig(), code) != key for spec in others)
    assert run_store.run_key(RunSpec("standard", 0, config), PendulumConfig(), code + "x") != key
    torch_key = run_store.run_key(RunSpec("standard", 0, config), PendulumConfig(), code, "torch", 1)
    assert torch_key != key  # the kernel is single-threaded, so only the torch engine's threads count
    assert key == run_store.run_key(RunSpec("standard", 0, config), PendulumConfig(), code, "native", 2)
    assert torch_key != run_store.run_key(RunSpec("standard", 0, config), PendulumConfig(), code, "torch", 2)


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
    with pytest.raises(errors.PipelineError, match="unknown parameter 'cuont'"):
        notebooks.execute_notebook(source, tmp_path / "out.ipynb", {"cuont": 2})
    with pytest.raises(errors.PipelineError, match="'count' must be int like its default 3"):
        notebooks.execute_notebook(source, tmp_path / "out.ipynb", {"count": "two"})


def test_failing_notebook_names_notebook_and_cell(tmp_path):
    source = tmp_path / "tiny.py"
    source.write_text(NOTEBOOK)
    pattern = r"tiny\.py failed in code cell 3 \(starting .raise RuntimeError.*RuntimeError: this cell fails"
    with pytest.raises(errors.PipelineError, match=pattern):
        notebooks.execute_notebook(source, tmp_path / "out.ipynb", {"count": 2})


@pytest.mark.integration
@pytest.mark.skipif(shutil.which("latexmk") is None, reason="latexmk is not installed (CI installs it)")
def test_pdf_builds_and_is_byte_identical(executed_build):
    first = pdf.build_pdf(executed_build).read_bytes()
    second = pdf.build_pdf(executed_build).read_bytes()
    assert first[:5] == b"%PDF-" and first == second


@pytest.mark.integration
def test_failing_notebook_stops_reproduce_and_leaves_no_stale_report(smoke_build, tmp_path, monkeypatch):
    build = tmp_path / "build"  # a copy: the other tests' build keeps its results
    shutil.copytree(smoke_build[0], build)
    (build / "results").mkdir(exist_ok=True)
    (build / "results" / "summary.json").write_text("{}")  # an earlier build's output
    (build / "report").mkdir(exist_ok=True)
    (build / "report" / "main.pdf").write_bytes(b"%PDF- stale")
    broken = tmp_path / "broken.py"
    broken.write_text(NOTEBOOK)
    monkeypatch.setattr(reproduce, "notebook_runs", lambda build, budget: [(broken.name, "broken", {})])
    monkeypatch.setattr(reproduce, "NOTEBOOKS", tmp_path)
    with pytest.raises(errors.PipelineError, match="broken.py failed in code cell 3"):
        reproduce.reproduce(build, smoke=True, workers=1, log=print, quiet=True)
    assert not (build / "results" / "summary.json").exists()
    assert not (build / "report" / "main.pdf").exists()


def test_cache_key_hashes_every_module_the_trainer_runs():
    """The modules a fresh interpreter loads for the trainer and the run files are all hashed, the
    kernel package's (training/native/) by its golden digests.

    The package's own ``__init__`` (the public face, which also loads the Gymnasium form) is
    kept out by a bare stand-in for the top-level package; the subpackages' ``__init__`` files
    that do load hold only a docstring, so they cannot change a number.
    """
    import ast
    import subprocess
    import sys

    code = ("import pathlib, sys, types; bare = types.ModuleType('pendulum_dqn'); "
            f"bare.__path__ = [{str(run_store.PACKAGE)!r}]; sys.modules['pendulum_dqn'] = bare; "
            "import pendulum_dqn.training.trainer, pendulum_dqn.storage.store; "
            "print(' '.join(sorted(m.__file__ for n, m in sys.modules.items() if n.startswith('pendulum_dqn.'))))")
    files = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    loaded = {str(Path(f).relative_to(run_store.PACKAGE)) for f in files}
    inits = {name for name in loaded if name.endswith("__init__.py")}
    for name in inits:
        body = ast.parse((run_store.PACKAGE / name).read_text()).body
        assert len(body) == 1 and isinstance(body[0], ast.Expr), f"{name} holds code the cache key does not hash"
    kernel_package = {name for name in loaded - inits if name.startswith(run_store.KERNEL_PACKAGE)}
    assert {"training/native/bindings.py", "training/native/build.py"} <= kernel_package
    assert loaded - inits - kernel_package <= set(run_store.TRAINING_SOURCES), \
        loaded - inits - kernel_package - set(run_store.TRAINING_SOURCES)
    assert {"training/update.py", "agent/losses.py", "training/torch_engine/optimizer.py", "training/trainer.py",
            "agent/replay.py", "training/engines.py", run_store.KERNEL_BITS} <= set(run_store.TRAINING_SOURCES)
    # the kernel package is keyed by its golden bits (tests/test_cpu_targets.py holds every build, and the
    # trainer through it, to them), not by its source
    assert [name for name in run_store.TRAINING_SOURCES if name.startswith(run_store.KERNEL_PACKAGE)] == \
        [run_store.KERNEL_BITS]


def assert_summary_contract(summary: dict, budget) -> None:
    """The fields other tools read (names are a contract), and no verdict that contradicts its
    own interval or its adjusted p-value."""
    from pendulum_dqn.analysis.claims import CLAIMS
    from pendulum_dqn.analysis.plan import ALPHA, FAMILIES
    from pendulum_dqn.analysis.verdicts import INCONCLUSIVE, VERDICTS, Equivalence

    assert summary["study"]["seeds"] == {variant: budget.seeds for variant in VARIANTS}
    assert summary["evaluation"]["validation_states"] == budget.n_eval_states
    assert summary["evaluation"]["test_states"] == budget.n_test_states
    optimal = summary["optimal"]
    for name in ("expected_start_value", "test_discounted", "test_discounted_se"):
        assert isinstance(optimal[name], float), name
    assert {"commit", "families", "alpha"} <= set(summary["plan"])
    assert set(summary["plan"]["families"]) == {family.name for family in FAMILIES}
    assert summary["deviations"] and all(set(d) == {"what", "when", "why"} for d in summary["deviations"])
    assert [claim["id"] for claim in summary["claims"]] == [claim.id for claim in CLAIMS]
    for claim, declared in zip(summary["claims"], CLAIMS):
        assert {"id", "name", "claim", "course_quote", "score", "verdict", "measured", "ci95", "p", "p_holm",
                "smallest_margin", "mde"} <= set(claim)
        assert claim["course_quote"] and claim["score"]
        # what the design could detect, not a power at the study's own estimate or at a named effect
        assert "power" not in claim and "design_power" not in claim and "seeds_needed" not in claim
        assert claim["verdict"] in VERDICTS
        assert claim["verdict_unadjusted"] == declared.rule.verdict(*claim["ci95"]), claim["id"]
        assert claim["verdict"] == (claim["verdict_unadjusted"] if claim["p_holm"] < ALPHA else INCONCLUSIVE)
        if isinstance(declared.rule, Equivalence):
            assert (claim["target"], claim["margin"]) == (declared.rule.target, declared.rule.margin)
    for effect in ("replay", "target", "interaction"):
        assert {"estimate", "ci95"} <= set(summary["ablation"]["effects"][effect])
    gap = summary["gap"]
    assert {"factors", "cells", "generators", "aliases", "seeds_per_cell"} <= set(gap["design"])
    assert gap["design"]["seeds_per_cell"] == budget.factorial_replicates and len(gap["design"]["cells"]) == 16
    for effect in gap["effects"]:
        assert {"factor", "score", "estimate", "ci95", "p", "p_holm", "verdict"} <= set(effect)
    assert {"config", "seeds", "share", "ci95", "verdict"} <= set(gap["confirmation"])
    assert len(gap["confirmation"]["seeds"]) == budget.confirmation_seeds
    for group in [*VARIANTS, *(cell["group"] for cell in gap["design"]["cells"]), "gap-confirmation"]:
        assert {"rate", "ci95", "n"} <= set(summary["collapse"][group]), group
    worded = summary["claims_worded"]
    assert [c["id"] for c in worded] == list(FAMILIES[1].tests) and all(c["family"] == "course-worded" for c in worded)
    assert [c["id"] for c in summary["claims_iqm"]] == [claim.id for claim in CLAIMS]
    assert set(summary["collapse_robustness"]) == {"0.5", "1", "2"}
    assert set(summary["calibration"]) == {"zero_torque", "random"}
    assert summary["plan_history"] and all(set(p) == {"part", "commit", "seen"} for p in summary["plan_history"])
    assert set(gap["least_squares"]) == {"final", "best"} and "predicted_final" in gap["confirmation_prediction"]
    continued = summary["continuation"]  # the smoke build trains the extension (smoke_build)
    assert set(summary["extension"]["long_runs"]) == {"long-course", "long-confirmed"}
    assert continued and all({"variant", "seed", "collapsed", "recovered", "final_after"} <= set(row)
                             for row in continued)
    diagnostics = summary["collapse_diagnostics"]
    assert set(diagnostics) == set(VARIANTS) and set(summary["collapse_changes"]) == set(SERIES)
    for entry in diagnostics.values():
        for run in entry["runs"]:
            assert {"seed", "collapsed", "collapse_episode", *SERIES} <= set(run)
            assert all(len(run[name]) == len(entry["episodes"]) for name in SERIES)


@pytest.mark.integration
@pytest.mark.skipif(shutil.which("latexmk") is None or shutil.which("pdftotext") is None,
                    reason="latexmk and poppler-utils are not installed (CI installs them)")
def test_report_layout(executed_build):
    """The body within 8 pages and the whole within 11; no page but the last more than 40% blank; every
    float cited, on the page of its first citation or the next; every figure's text at least 7 pt as
    printed; an abstract of at most 200 words; the references in citation order (report_layout)."""
    pdf.build_pdf(executed_build)
    assert layout_problems(executed_build) == []


@pytest.mark.skipif(not (FULL_BUILD / "report" / "main.pdf").is_file() or shutil.which("pdftotext") is None,
                    reason="no full build here: `nox -s reproduce` writes build/")
def test_report_layout_of_the_full_build():
    assert layout_problems(FULL_BUILD) == []


def test_the_layout_reader_finds_a_late_float_a_small_figure_text_and_misordered_references(tmp_path):
    """The readers the layout test relies on, on made-up LaTeX records."""
    aux = ("\\citation{b}\n\\citation{a,b}\n\\bibcite{a}{1}\n\\bibcite{b}{2}\n"
           "\\newlabel{fig:x}{{3}{4}}\n\\newlabel{app:y}{{A}{9}}\n")
    assert report_layout.labels(aux) == {"fig:x": ("3", 4), "app:y": ("A", 9)}
    assert report_layout.citation_order_problems(aux) == ["reference b is [2], cited 1th",
                                                          "reference a is [1], cited 2th"]
    from matplotlib.figure import Figure

    figure = Figure(figsize=(3.5, 2))
    figure.subplots().set_title("small", fontsize=6)
    figure.savefig(tmp_path / "small.pdf")
    sizes = report_layout.figure_text_sizes("FIGURE-WIDTH small.pdf 252.0pt\n", tmp_path)
    assert 5.9 < sizes["small.pdf"] < 6.0  # 6 pt drawn 3.5 in wide, printed at 3.487 in
    assert report_layout.abstract_words("Title\nAbstract—One two three.\n\nI. I NTRODUCTION\nMore") == 3


def test_overfull_boxes_are_read_from_a_latex_log():
    log = ("Overfull \\hbox (149.2pt too wide) in paragraph at lines 3--9\n"
           "Overfull \\hbox (0.8pt too wide) detected at line 12\n"
           "Underfull \\hbox (badness 10000) in paragraph at lines 1--2\n"
           "Overfull \\vbox (12.0pt too high) has occurred while \\output is active\n")
    assert pdf.overfull_boxes(log) == ["Overfull \\hbox (149.2pt too wide) in paragraph at lines 3--9",
                                       "Overfull \\vbox (12.0pt too high) has occurred while \\output is active"]


@pytest.mark.integration
@pytest.mark.skipif(shutil.which("latexmk") is None, reason="latexmk is not installed (CI installs it)")
def test_no_table_figure_or_line_leaves_the_text_block_in_the_smoke_build(executed_build):
    pdf.build_pdf(executed_build)
    assert pdf.overfull_boxes((executed_build / "report" / "latex" / "main.log").read_text(errors="replace")) == []




@pytest.mark.skipif(not (FULL_BUILD / "report" / "latex" / "main.log").is_file(),
                    reason="no full build here: `nox -s reproduce` writes build/")
def test_no_table_figure_or_line_leaves_the_text_block_in_the_full_build():
    log = (FULL_BUILD / "report" / "latex" / "main.log").read_text(errors="replace")
    assert pdf.overfull_boxes(log) == []


def test_the_report_names_every_verdict_that_moved_from_the_previous_release():
    from pendulum_dqn.analysis.plan import PREVIOUS_RELEASE
    from pendulum_dqn.pipeline.macros import compared_verdicts, moved_verdicts

    claims = [{"id": key.split(":")[1], "verdict": verdict} for key, verdict in PREVIOUS_RELEASE.verdicts.items()
              if key.startswith("claim:")]
    effects = [{"factor": key.split(":")[1], "score": key.split(":")[2], "verdict": verdict}
               for key, verdict in PREVIOUS_RELEASE.verdicts.items() if key.startswith("gap:")]
    data = {"claims": claims, "gap": {"effects": effects, "confirmation": {"verdict": "inconclusive"}}}
    assert compared_verdicts(data) == PREVIOUS_RELEASE.verdicts and moved_verdicts(data) == []
    claims[0]["verdict"], effects[4]["verdict"] = "inconclusive", "inconclusive"  # StandardThirteen, lr on final
    claims[0]["name"], effects[4]["label"] = "standard about 13", "learning rate 3e-4"  # named in words
    data["gap"]["confirmation"]["verdict"] = "holds"
    assert moved_verdicts(data) == [r"standard about 13: does not hold \textrightarrow{} inconclusive",
                                    r"learning rate 3e-4 on the final score: helps \textrightarrow{} inconclusive",
                                    r"confirmation: inconclusive \textrightarrow{} holds"]
