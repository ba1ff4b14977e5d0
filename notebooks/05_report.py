# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: pendulum-dqn
#     language: python
#     name: pendulum-dqn
# ---

# %% [markdown]
# # 5 · The report: the ablation, the baselines, the seed's claims
#
# Everything the LaTeX report quotes is computed here from the saved runs and
# baselines and written to `results_dir`: `summary.json`, the macros every number of the
# report comes from, and the generated tables.

# %% tags=["parameters"]
study_dir = "../build/runs"
baselines_dir = "../build/baselines"
figures_dir = "../build/figures"
results_dir = "../build/results"

# %%
from pathlib import Path

from IPython.display import Markdown, display

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis import figures
from pendulum_dqn.analysis.tables import ablation_summaries, ablation_table_latex, ablation_table_markdown
from pendulum_dqn.baselines.results import (
                                            load_optimal,
                                            load_q_learning,
                                            optimal_columns,
                                            q_learning_columns,
                                            q_learning_curves,
)
from pendulum_dqn.pipeline import report
from pendulum_dqn.storage.atomic import write_text_atomically
from pendulum_dqn.storage.study import Study

figures_dir, results_dir = Path(figures_dir), Path(results_dir)
figures_dir.mkdir(parents=True, exist_ok=True)
results_dir.mkdir(parents=True, exist_ok=True)
study = Study.load(study_dir)
tabular, q_config = load_q_learning(Path(baselines_dir) / "q-learning.npz")
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")

# %% [markdown]
# ## The ablation
#
# Every variant's greedy return on the validation states on one set of axes, with tabular
# Q-learning and the optimal controller (its return on the same validation states) for scale.

# %%
figures.ablation_plot(study, baselines={"q-learning": q_learning_curves(tabular)},
                      optimum={"discounted": optimal.eval_discounted_return.mean(),
                               "undiscounted": optimal.eval_return.mean()},
                      out=figures_dir / "ablation")

# %% [markdown]
# The table in the form of Mnih et al.'s Extended Data Table 3: mean ± σ over seeds, the
# 95% t-interval of the mean beneath. "final" and "best" are scored on the held-out test
# states, the best checkpoint chosen on the validation curve; "last 10%" is the mean of the
# last tenth of the validation evaluations.

# %%
columns = dict(ablation_summaries(study), **{"q-learning": q_learning_columns(tabular),
                                             "optimal": optimal_columns(optimal)})
display(Markdown(ablation_table_markdown(columns)))

# %% [markdown]
# ## The seed's claims
#
# Each claim is a test declared in `pendulum_dqn/analysis/claims.py` before the study was
# run: "about x" holds when the 95% t-interval of the mean lies inside [x − 1, x + 1] and
# does not hold when it lies outside; "more" holds when the interval of the paired
# difference lies above 0 and does not hold when it lies below; anything else is
# inconclusive. *Stability* is the share of bootstrap resamples of the seeds that give the
# same verdict; *power* the chance of reaching it with these seeds, were the estimate true.

# %%
summary = report.summary(study, tabular, optimal, q_config)
display(Markdown("\n".join(["| claim | test | measured [95% CI] | verdict | stability | power | seeds needed |",
                            "|---|---|---|---|---|---|---|"] + [
    f"| {c['claim']} | {c['test']} | {c['measured']:.2f} [{c['ci95'][0]:.2f}, {c['ci95'][1]:.2f}] "
    f"| **{c['verdict']}** | {c['stability']:.2f} | {c['power']:.2f} | {c['seeds_needed'] or '∞'} |"
    for c in summary["claims"]])))

# %% [markdown]
# ## Robust aggregates: a performance profile
#
# The fraction of runs whose final test score exceeds τ, with a 95% bootstrap band over seeds
# (Agarwal et al. 2021); the dashed line is the optimal controller on the same test states.

# %%
figures.performance_profile_plot({variant: study.scores(variant, "final") for variant in study.variants},
                                 optimum=summary["optimal"]["test_discounted"],
                                 out=figures_dir / "performance-profile")

# %% [markdown]
# ## Outputs for the report

# %%
report.write_summary(results_dir / "summary.json", summary)
write_text_atomically(results_dir / "macros.tex", report.latex_macros(summary, report.timing(study)))
write_text_atomically(results_dir / "ablation-table.tex", ablation_table_latex(columns))
write_text_atomically(results_dir / "claims-table.tex", report.claims_table_latex(summary["claims"]))
write_text_atomically(results_dir / "power-table.tex", report.power_table_latex(summary["claims"]))
write_text_atomically(results_dir / "hyperparameters.tex",
                      report.hyperparameter_table_latex(DQNConfig(**summary["study"]["config"])))
sorted(path.name for path in results_dir.iterdir())
