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
# # 4 · Baselines: tabular Q-learning and the optimal controller
#
# **Q-learning** on a 31 × 31 grid over θ × θ̇ (the course's tabular homework), with the
# same γ, ε schedule, number of steps and random streams as DQN.
#
# **The optimal controller**: value iteration on the known model over a fine grid, the
# value interpolated bilinearly between nodes, and a one-step lookahead policy. It is
# the ceiling every variant is measured against.

# %% tags=["parameters"]
baselines_dir = "../build/baselines"
figures_dir = "../build/figures"
grid_resolution = 101
visitation_episodes = 1000

# %%
from pathlib import Path

from IPython.display import Image, Markdown, display

from pendulum_dqn.analysis.tables import ablation_table_markdown
from pendulum_dqn.baselines.results import (
                                            load_optimal,
                                            load_q_learning,
                                            optimal_agent,
                                            optimal_columns,
                                            q_learning_agent,
                                            q_learning_columns,
)
from pendulum_dqn.pipeline import report

figures_dir = Path(figures_dir)
figures_dir.mkdir(parents=True, exist_ok=True)
tabular, q_config = load_q_learning(Path(baselines_dir) / "q-learning.npz")
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")
display(Markdown(ablation_table_markdown({"q-learning": q_learning_columns(tabular),
                                          "optimal": optimal_columns(optimal)})))

# %% [markdown]
# ## Convergence of value iteration under grid refinement
#
# The mean of $V^*$ over the evaluation states, and the lookahead policy's measured
# return, at each grid; the change from one grid to the next shrinks as the grid refines.

# %%
display(Markdown("\n".join(
    ["| grid | mean V* | change | lookahead return (discounted) |", "|---|---|---|---|"]
    + [f"| {n}×{n} | {v:.3f} | {'' if i == 0 else f'{optimal.refinement_changes()[i - 1]:.3f}'} | {r:.3f} |"
       for i, (n, v, r) in enumerate(zip(optimal.resolutions, optimal.mean_start_value,
                                         optimal.lookahead_discounted))])))

# %% [markdown]
# ## The optimal controller

# %%
optimal_outputs = report.agent_figures(optimal_agent(optimal), figures_dir / "optimal",
                                       grid_resolution=grid_resolution, visitation_episodes=visitation_episodes)
optimal_outputs["policy"]

# %%
optimal_outputs["value"]

# %%
optimal_outputs["trajectory"]

# %%
display(Image(filename=optimal_outputs["animation"]))

# %% [markdown]
# ## Tabular Q-learning (representative seed)

# %%
tabular_outputs = report.agent_figures(q_learning_agent(tabular, q_config), figures_dir / "q-learning",
                                       grid_resolution=grid_resolution, visitation_episodes=visitation_episodes)
tabular_outputs["policy"]

# %%
tabular_outputs["value"]

# %%
tabular_outputs["trajectory"]
