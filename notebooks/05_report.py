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
# Every variant's greedy return on one set of axes, with tabular Q-learning and the
# optimal controller for scale.

# %%
figures.ablation_plot(study, baselines={"q-learning": q_learning_curves(tabular)},
                      optimum={"discounted": optimal.eval_discounted_return.mean(),
                               "undiscounted": optimal.eval_return.mean()},
                      out=figures_dir / "ablation")

# %% [markdown]
# The table in the form of Mnih et al.'s Extended Data Table 3: mean ± σ over seeds, the
# 95% bootstrap interval of the mean beneath.

# %%
columns = dict(ablation_summaries(study), **{"q-learning": q_learning_columns(tabular),
                                             "optimal": optimal_columns(optimal)})
display(Markdown(ablation_table_markdown(columns)))

# %% [markdown]
# ## The seed's claims
#
# Each claim of the seed report, the measurement that decides it, and the verdict.

# %%
summary = report.summary(study, tabular, optimal, q_config)
display(Markdown("\n".join(["| claim | measured | verdict | note |", "|---|---|---|---|"] + [
    f"| {c['claim']} | {c['measured']} {c.get('ci95', '')} | {'holds' if c['holds'] else 'does not hold'} "
    f"| {c['note']} |" for c in summary["claims"]])))

# %% [markdown]
# ## Outputs for the report

# %%
report.write_summary(results_dir / "summary.json", summary)
write_text_atomically(results_dir / "macros.tex", report.latex_macros(summary, report.timing(study)))
write_text_atomically(results_dir / "ablation-table.tex", ablation_table_latex(columns))
write_text_atomically(results_dir / "hyperparameters.tex",
                      report.hyperparameter_table_latex(DQNConfig(**summary["study"]["config"])))
sorted(path.name for path in results_dir.iterdir())
