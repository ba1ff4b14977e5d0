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
# # 8 · A sweep: how the score depends on each hyperparameter
#
# papermill runs this on a sweep folder (`python -m pendulum_dqn sweep --out DIR --report`,
# or `nox -s sweep -- --set FIELD=V1,V2,...`). For each swept field: the score (the final
# weights' discounted return on the 1,000 held-out test states) against the field's values,
# one line per variant and per value of the other fields, with the 95% t-interval of the mean
# over seeds (the sensitivity curves of Patterson et al. 2023, "Empirical design in
# reinforcement learning"). A variant applied after the grid wins over it: no-target's
# `target_period` is 1 at every cell, so its line is flat along that axis.

# %% tags=["parameters"]
sweep_dir = "../build/sweeps/learning_rate-target_period"
figures_dir = "../build/sweeps/learning_rate-target_period/figures"

# %%
from pathlib import Path

from IPython.display import Markdown, display

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis import figures, narration
from pendulum_dqn.analysis.sensitivity import sensitivity_table_markdown, sweep_cells
from pendulum_dqn.pipeline.notebooks import output_folder
from pendulum_dqn.pipeline.sweep import grid, run_sweep

# %% [markdown]
# Opened without a sweep (in JupyterLab, before any `sweep` ran), the notebook trains a tiny one
# itself, so that every cell below runs: the learning rate at three values, standard DQN, two seeds,
# 30 episodes each (under a minute). Thirty episodes is before DQN learns to balance, so expect
# scores near those of the first evaluations, and intervals too wide to rank the rates: the point
# is how a sweep is read, not what this one finds.

# %%
if not (Path(sweep_dir) / "manifest.json").exists():
    tiny = Path(sweep_dir).parent / "tiny-learning_rate"
    display(Markdown(f"No sweep at `{sweep_dir}`: make one with `python -m pendulum_dqn sweep "
                     f"--set learning_rate=3e-5,1e-4,3e-4 --seeds 5 --out {sweep_dir} --report`. "
                     f"Training a tiny one in `{tiny}` instead."))
    config = DQNConfig(episodes=30, eval_every_episodes=10, n_eval_states=20, n_test_states=100)
    cells_to_train = grid([("learning_rate", [3e-5, 1e-4, 3e-4])], ["standard"], 2, config)
    run_sweep(tiny, cells_to_train, workers=1, scheduler=None, log=lambda line: None, quiet=True,
              command=["notebooks/08_sweep.py (tiny)"])
    sweep_dir, figures_dir = tiny, tiny / "figures"
figures_dir = output_folder(figures_dir)
fields, cells = sweep_cells(sweep_dir)
display(Markdown(f"{len(cells)} cells (variant × grid cell) over the fields {', '.join(fields)}."))

# %% [markdown]
# ## Sensitivity curves
#
# The score against each swept field, one line per variant and per value of the other
# fields, with the 95% t-interval over seeds (Patterson et al. 2023).

# %%
shown = [figures.sensitivity_plot(fields, cells, field, out=figures_dir / f"sensitivity-{field}")
         for field in fields]
shown[0]

# %%
shown[-1]

# %%
display(Markdown(narration.sweep_sentence(cells)))

# %% [markdown]
# ## Every cell

# %%
display(Markdown(sensitivity_table_markdown(fields, cells)))

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.sweep_sentence)))
