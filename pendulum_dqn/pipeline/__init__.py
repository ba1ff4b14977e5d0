"""The commands. It may import every other part; nothing imports it.

- ``cli``: the command line
- ``reproduce``: the whole study, stage by stage
- ``study_definition``: which runs the study trains, on which seeds, at which budget
- ``run_store``: the cached runs that ``train``, ``sweep`` and ``reproduce`` share
- ``phase2_guard``: no phase-2 run is trained without the recorded, committed plan
- ``baseline_store``: the baselines, cached
- ``sweep``: a grid of config values × variants × seeds
- ``notebooks``: which notebook runs with which parameters, by papermill
- ``jupyter_kernel``: the notebooks' kernel manager, which shuts a finished kernel down without an interrupt
- ``summary``: summary.json, everything the report states, computed from the saved runs
- ``macros``: the report's LaTeX numbers from summary.json
- ``report_inputs``: the files the report's LaTeX inputs, written from summary.json and gap.json
- ``latex_tables``: the report's LaTeX tables from summary.json, and the ablation table's
- ``phase2_latex``: the report's confirmatory macros and table, from phase 2, the optimum and the replication study
- ``results_page``: docs/results.md and the README's findings, generated from a full build
- ``bench_records``: the bench's records in docs/bench/ and the README's speed table drawn from them
- ``machines``: the full builds of phase 1 compared across CPUs, as recorded
- ``latex``: macro names and escaped text for pdflatex (numbers: ``analysis.numbers``)
- ``findings``: the findings' generated prose
- ``notebook_tables``: the notebooks' Markdown tables from summary.json's parts
- ``policy_figures``: a policy view's maps, trajectory and animation
- ``gap_study_report``: the gap study's part of them
- ``phase2_report``: phase 2's part of summary.json: its provenance, its planned tests decided
- ``pdf``: the report's PDF
- ``progress``: a bar on a terminal, a line every few seconds in a log
- ``errors``: the pipeline's error type
"""
