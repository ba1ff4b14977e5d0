"""The notebooks' Markdown tables: built by pipeline/notebook_tables.py, never in a notebook's cell."""

import re
from pathlib import Path

from pendulum_dqn.analysis.tables import markdown
from pendulum_dqn.pipeline import notebook_tables

ROOT = Path(__file__).resolve().parents[1]


def test_no_notebook_builds_a_table_in_its_cells():
    for source in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py")):
        code = "\n".join(line for line in source.read_text().splitlines() if not line.startswith("#"))
        assert not re.search(r"\|-{3}", code), f"{source.name} builds a Markdown table: use notebook_tables"


def test_a_table_has_its_header_rule_and_rows():
    table = markdown(["a", "b"], [["1", "2"], ["3", "4"]])
    assert table == "| a | b |\n|---|---|\n| 1 | 2 |\n| 3 | 4 |"


def test_a_collapse_effect_helps_below_zero():
    assert notebook_tables.interval_reading({"score": "final", "ci95": [0.2, 1.0]}) == "helps"
    assert notebook_tables.interval_reading({"score": "collapse", "ci95": [-0.4, -0.1]}) == "helps"
    assert notebook_tables.interval_reading({"score": "collapse", "ci95": [0.1, 0.4]}) == "hurts"
    assert notebook_tables.interval_reading({"score": "best", "ci95": [-0.1, 0.4]}) == "—"


def test_the_robustness_table_has_a_column_per_margin_and_score():
    rows = [{"id": "a", "margins": {"0.5": "holds", "1": "holds"},
             "scores": {"final": "holds", "best": "inconclusive"}}]
    table = notebook_tables.robustness_table(rows, {"a": "claim A"})
    assert table.splitlines()[0] == "| claim | δ = 0.5 | δ = 1 | final | best |"
    assert table.splitlines()[2] == "| claim A | holds | holds | holds | inconclusive |"


def test_an_effects_table_holds_one_response_s_family():
    import pytest

    effect = {"score": "final", "label": "Huber loss", "estimate": 0.26, "ci95": [0.04, 0.49], "p": 0.007,
              "p_holm": 0.037, "verdict": "inconclusive", "design_power": 0.39, "mde": 0.98}
    table = notebook_tables.effects_table([effect])
    assert table.splitlines()[2] == ("| Huber loss | +0.26 [+0.04, +0.49] | helps | 0.007 | 0.037 | **inconclusive** | "
                                     "0.39 | 0.98 |")
    with pytest.raises(ValueError, match="one response's family"):
        notebook_tables.effects_table([effect, {**effect, "score": "collapse"}])


def test_the_erratic_table_sets_the_claim_s_three_tests_side_by_side_and_skips_a_missing_one():
    def test(test_id, measured):
        return {"id": test_id, "measured": measured, "ci95": [measured - 1, measured + 1], "verdict": "holds",
                "seeds": 25}

    summary = {"claims": [test("TargetErratic", 0.09)], "claims_worded": [test("TargetErraticEarly", 3.4)],
               "phase2": {"tests": [test("TargetErraticEarly", 0.44)]}}
    lines = notebook_tables.erratic_table(summary).splitlines()
    assert [line.split(" | ")[1] for line in lines[2:]] == ["instability", "instability", "fluctuation"]
    assert "3.40 [2.40, 4.40]" in lines[3] and "| first |" in lines[3] and "| second |" in lines[2]
    del summary["phase2"]
    assert len(notebook_tables.erratic_table(summary).splitlines()) == 4


def test_the_optimum_table_holds_phase_1_s_two_numbers():
    lines = notebook_tables.optimum_table(12.7572, 12.6037).splitlines()
    assert lines[2].startswith("| E[V*(s₀)] |") and "| 12.76 | none: a check |" in lines[2]
    assert "| 12.60 | phase 1's (04, 05, 07) |" in lines[3]


def test_the_finite_horizon_table_lists_every_grid_coarse_to_fine():
    from types import SimpleNamespace

    horizon = SimpleNamespace(grids=((100, 101), (200, 201)), means=(12.314031, 12.534257))
    assert notebook_tables.finite_horizon_table(horizon).splitlines()[2:] == ["| 100×101 | 12.31 |",
                                                                              "| 200×201 | 12.53 |"]


def test_the_several_measures_table_gives_each_way_of_a_word_its_value_and_use():
    from pendulum_dqn.analysis import phase2_plan

    summary = {"optimal": {"expected_start_value": 12.757, "test_discounted": 12.604},
               "optimum": {"optimum": 12.673}, "collapse": {"standard": {"count": 2, "n": 25}}}
    table = notebook_tables.several_measures_table(summary, [1] + [0] * 24)  # (25,): one lasting collapse
    rows = [line for line in table.splitlines()[2:]]
    assert len(rows) == 7  # four optima, two collapse rules, one row for the three erratic measures
    assert "| 12.76 |" in rows[0] and "| 12.60 |" in rows[1] and "| 12.67 |" in rows[3]
    assert f"| {phase2_plan.PILOT_OPTIMUM:.2f} |" in rows[2]
    assert "standard: 2 of 25" in rows[4] and "standard: 1 of 25 (the same runs)" in rows[5]
