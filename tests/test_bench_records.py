"""The bench's records and the README's speed table drawn from them (pipeline/bench_records.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pendulum_dqn.pipeline.bench_records import (
    COLUMNS,
    SPEED_END,
    SPEED_START,
    load_records,
    record_name,
    speed_table,
    with_speed_block,
    write_record,
    write_speed_table,
)

ROOT = Path(__file__).resolve().parent.parent


def _record(commit: str | None = "0123456789abcdef", kinds=("full:standard", "full-workers:standard")) -> dict:
    return {"machine": {"cpu_model": "AMD EPYC 9R14", "cpu_family": "AVX-512", "cores": 2, "target": "native",
                        "vector_width": 16},
            "commit": commit, "load_average": 0.12, "command": "python benchmarks/bench_trainer.py --record",
            "cases": [{"kind": kind, "name": kind, "runs": 2, "engine": "native", "run_steps_per_s": 19823.4,
                       "multiply_adds_per_s": 48e9, "bound_before": 62e9, "bound_after": 64e9, "share": 0.75}
                      for kind in kinds]}


def test_the_committed_readme_shows_every_committed_record():
    readme = (ROOT / "README.md").read_text()
    assert with_speed_block(readme, load_records(ROOT)) == readme, \
        "README.md's speed table is not drawn from docs/bench/: run benchmarks/bench_trainer.py --record"


def test_a_record_is_named_by_its_machine_and_build_and_a_second_replaces_it(tmp_path):
    assert record_name(_record()) == "amd-epyc-9r14-avx-512-native.json"
    (tmp_path / "README.md").write_text(f"# x\n\n{SPEED_START}\nold\n{SPEED_END}\n")
    write_record(_record(commit="aaaaaaa111"), tmp_path)
    write_record(_record(commit="bbbbbbb222"), tmp_path)
    assert [record["commit"] for record in load_records(tmp_path)] == ["bbbbbbb222"]
    write_speed_table(tmp_path)
    text = (tmp_path / "README.md").read_text()
    assert "old" not in text and "| AMD EPYC 9R14, AVX-512, 2 cores (native, 16-float vectors) | bbbbbbb |" in text


def test_the_table_gives_each_shown_case_its_share_and_rate_and_says_what_was_not_run():
    table = speed_table([_record(commit="0123456789-dirty", kinds=("full:standard",))])
    row = [cell.strip() for cell in table.splitlines()[-1].strip("|").split("|")]
    assert row[1] == "0123456-dirty" and row[3] == "75% (19,823/s, R = 2)"
    assert row.count("not run") == len(COLUMNS) - 1
    assert "No bench has been recorded" in speed_table([])
    assert "outside git" in speed_table([_record(commit=None)])


def test_a_readme_without_the_markers_is_refused():
    with pytest.raises(ValueError, match="no generated speed table"):
        with_speed_block("# a README without markers\n", [])
