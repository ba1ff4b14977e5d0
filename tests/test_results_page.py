"""docs/results.md and the README's findings are a full build's, regenerated and compared."""

from __future__ import annotations

from pathlib import Path

import pytest

from pendulum_dqn.pipeline import results_page

ROOT = Path(__file__).resolve().parents[1]
SUMMARY = ROOT / "build" / "results" / "summary.json"


def full_build_summary() -> dict | None:
    """The full build's summary.json with its training record, or None where there is none (a smoke
    build is not phase 2's)."""
    if not SUMMARY.is_file():
        return None
    data = results_page.full_build_data(SUMMARY.parents[1])
    return data if (data.get("phase2") or {}).get("planned") else None


@pytest.mark.skipif(full_build_summary() is None, reason="no full build here: `nox -s reproduce` writes build/")
def test_the_committed_results_page_and_readme_are_the_full_builds():
    data = full_build_summary()
    assert (ROOT / "docs" / "results.md").read_text() == results_page.results_markdown(data)
    readme = (ROOT / "README.md").read_text()
    assert readme == results_page.with_readme_block(readme, data)


def test_the_readme_holds_one_generated_block():
    readme = (ROOT / "README.md").read_text()
    assert readme.count(results_page.README_START) == 1 and readme.count(results_page.README_END) == 1
    assert readme.index(results_page.README_START) < readme.index(results_page.README_END)


def test_a_readme_without_the_markers_is_refused():
    with pytest.raises(ValueError, match="markers"):
        results_page.with_readme_block("# A README\n", {})


def test_the_readme_is_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 250


def test_the_readme_types_no_figure_of_speed_outside_its_generated_blocks():
    """A share of the bound or a rate comes from reproduce's record (the generated block's last line), from the
    bench's records (the generated speed table) or from docs/performance.md, which gives its machine and command;
    the README types none."""
    import re

    from pendulum_dqn.pipeline import bench_records

    typed = (ROOT / "README.md").read_text()
    for start, end in ((results_page.README_START, results_page.README_END),
                       (bench_records.SPEED_START, bench_records.SPEED_END)):
        typed = typed[:typed.index(start)] + typed[typed.index(end):]
    assert not re.findall(r"\b\d+(?:\.\d+)?\s?(?:%|G/s|run-steps/s)", typed), "a figure of speed typed in README.md"


def test_the_speed_sentence_reads_reproduces_record():
    record = {"runs": 315, "multiply_adds": 80.33e12, "seconds": 824.4, "bound": 187.0e9, "cores": 2, "share": 0.521,
              "commit": "125b68913", "machine": {"machine": "x86_64", "cpu_simd": ["avx2", "avx512f"],
                                                 "kernel": {"vector_width": 16}}}
    assert results_page.speed_sentence(record) == (
        "Speed: the last training pass (315 runs, 80.33 T multiply-adds, at 125b689) took 824 s on 2 cores "
        "(x86_64 with AVX-512, the kernel in 16-float vectors): 52% of the FMA bound measured after it, 187.0 G "
        "multiply-adds/s. The rest: [docs/performance.md](docs/performance.md).")
    beside = dict(record, beside_bound=170.0e9, beside_share=0.573,
                  machine=dict(record["machine"], cpu_model="AMD EPYC", cpu_simd=["avx2"]))
    assert ("(AMD EPYC, x86_64 with AVX2, the kernel in 16-float vectors): 52% of the FMA bound, 187.0 G "
            "multiply-adds/s, the rate measured after it (the rate its batches' cores measured beside them, "
            "170.0 G/s, was lower).") in results_page.speed_sentence(beside)
    slow_after = dict(beside, bound=114.8e9, share=0.93)
    assert ("57% of the FMA bound, 170.0 G multiply-adds/s, the rate its batches' cores measured beside them "
            "(the rate measured after it, 114.8 G/s, was lower).") in results_page.speed_sentence(slow_after)
    assert "not recorded" in results_page.speed_sentence(None)


def _entry(estimate: float, low: float, high: float) -> dict:
    return {"estimate": estimate, "ci95": [low, high]}


def test_the_lessons_read_each_effect_and_its_split_by_the_side_of_0_its_interval_lies_on():
    from pendulum_dqn.pipeline import findings

    effects = {"replay": _entry(2.4, 1.8, 3.1), "target": _entry(0.7, 0.1, 1.3), "interaction": _entry(-0.6, -1.2, 0.1)}
    split = {"checkpoint": _entry(1.0, 0.9, 1.2), "kept": _entry(1.4, -0.2, 2.0)}
    collapse = {"standard": {"count": 2, "n": 25}, "no-target": {"count": 2, "n": 25},
                "no-replay": {"count": 10, "n": 25}, "no-replay-no-target": {"count": 16, "n": 25}}
    data = {"ablation": {"effects": effects, "decomposition": dict.fromkeys(effects, split)}, "collapse": collapse}
    text = findings.lessons(data)
    assert "**Replay** changes the final score by +2.40 [1.80, 3.10], an interval above 0" in text
    assert "which also counts a last dip), 26 of 50 runs collapse without replay and 4 of 50 with it." in text
    assert "+1.40 [−0.20, 2.00] (containing 0) in how much of it the run kept" in text
    assert "this study cannot say whether either's effect depends on the other" in text
    assert "Why the target network matters less here is not tested." in text  # replay's interval wholly above
    assert "Phase 2:" not in text  # a build without phase 2's tests
    data["phase2"] = {"tests": [{"id": "TargetNoImpact", "claim": "no impact", "verdict": "inconclusive",
                                 "measured": -0.17, "ci95": [-1.47, 1.14]},
                                {"id": "NoTargetSimilar", "claim": "similar", "verdict": "holds", "measured": 0.06,
                                 "ci95": [-0.38, 0.49]}]}
    assert ("Phase 2: “no impact” **inconclusive**, −0.17 [−1.47, 1.14]; “similar” **holds**, 0.06 [−0.38, 0.49]."
            in findings.lessons(data))
    data["ablation"]["effects"]["target"] = _entry(0.7, 0.1, 2.0)
    assert "Why the target network" not in findings.lessons(data)
    data["ablation"]["effects"]["interaction"] = _entry(-0.6, -1.2, -0.1)
    assert "in part they do the same job" in findings.lessons(data)
