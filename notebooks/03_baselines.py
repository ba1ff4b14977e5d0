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
# # 3 · Baselines: tabular Q-learning and the optimal controller
#
# **Q-learning** on a 31 × 31 grid over θ × θ̇ (the course's tabular homework), with the
# same γ, ε schedule, number of steps and random streams as DQN.
#
# **The optimal controller**: value iteration on the known model over a fine grid, the
# value interpolated bilinearly between nodes, and a one-step lookahead policy. It is
# the reference every variant's maps and phase 1's scores are read against.

# %% tags=["parameters"]
baselines_dir = "../build/baselines"
figures_dir = "../build/figures"
grid_resolution = 101
visitation_episodes = 1000

# %%
from pathlib import Path

from IPython.display import Image, Markdown, display

from pendulum_dqn.analysis import narration, numbers
from pendulum_dqn.analysis.tables import ablation_summaries, ablation_table_markdown
from pendulum_dqn.baselines.q_learning import GROUP
from pendulum_dqn.baselines.results import load_optimal, optimal_columns, optimal_standard_errors
from pendulum_dqn.pipeline import notebook_tables
from pendulum_dqn.pipeline.notebooks import output_folder
from pendulum_dqn.storage.study import Study

# %% [markdown]
# Their scores, on the same test states as every DQN run. A learner's entry reads mean ± σ over its
# seeds, then [the 95% t-interval of the mean], which the last section builds by hand: σ says how
# far one seed lands from another, the interval how well the seeds pin down the mean. The controller
# has no seeds (it is computed, not trained), so its entry gives the standard error of its mean over
# the start states instead.

# %%
# the tabular runs and the optimal controller, saved by the baselines' stage
figures_dir = output_folder(figures_dir)
tabular = Study.load(Path(baselines_dir) / GROUP)  # the tabular runs, in DQN's run format
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")
columns = {**ablation_summaries(tabular), "optimal": optimal_columns(optimal)}
errors = {"optimal": optimal_standard_errors(optimal)}
display(Markdown(ablation_table_markdown(columns, standard_errors=errors)))
n_test = numbers.plain(len(optimal.test_discounted_return))  # the held-out test states
n_validation = tabular.runs[GROUP][0].spec.config.n_eval_states  # the learning curves' states
display(Markdown(f"Each test score is a mean over {n_test} held-out test states, the same for "
                 f"every learner; the validation curves use {n_validation} others, on which the "
                 "checkpoints are chosen."))

# %% [markdown]
# ## The optimal value, and its convergence under grid refinement
#
# $E[V^*(s_0)]$ over the reset distribution ($\theta \sim U[-\pi, \pi)$,
# $\dot\theta \sim U[-5, 5]$) by quadrature of each grid's value function, not a mean over a
# sample of start states; the change from one grid to the next shrinks as the grid refines,
# and Richardson's extrapolation of the three finest gives the limit. The lookahead policy's
# return is measured on the held-out test states.

# %%
display(Markdown(notebook_tables.refinement_table(optimal)))
limit = optimal.extrapolated()
if limit is not None:
    display(Markdown(f"Richardson: E[V*(s0)] → **{numbers.significant(limit.limit)}** (observed "
                     f"order {numbers.significant(limit.order, 3)}; the finest grid lies "
                     f"{numbers.significant(limit.error, 2)} from the limit)."))

# %% [markdown]
# ## Two numbers for "the optimum", and which one a share divides by
#
# They answer two questions, so they differ: the infinite-horizon value averaged over the reset
# distribution (above), and this controller's 100-step return on the held-out test states, which
# the DQN agents are scored on. Every share of the optimum in notebooks 04, 05 and 07 (phase 1,
# exploratory: chosen after seeing its runs) divides by the second. Phase 2 (notebook 06,
# confirmatory: fresh seeds and test states, its tests fixed before their runs) divides by a third,
# introduced there: the best any policy can earn in 100 steps.

# %%
from pendulum_dqn.baselines.ceiling import truncation_bound
from pendulum_dqn.env.dynamics import PendulumConfig

expected_value = limit.limit if limit else optimal.expected_start_value[-1]  # E[V*(s₀)]
controller = float(optimal.test_discounted_return.mean())  # 100 steps from each test state
display(Markdown(notebook_tables.optimum_table(expected_value, controller)))
bound = truncation_bound(optimal.gamma, PendulumConfig().horizon)  # γ¹⁰⁰/(1 − γ)
display(Markdown(narration.truncation_sentence(expected_value, controller, bound)))

# %% [markdown]
# And the floor, for scale: two policies that learn nothing, played from the same test states.

# %%
from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.agent.streams import evaluation_states
from pendulum_dqn.analysis.evaluation import constant_policy, random_policy, rollouts

pendulum = PendulumConfig()
# (N, 2): the test states the controller was scored on
test_states = evaluation_states(len(optimal.test_discounted_return), DQNConfig().test_seed)
floors = {"uniformly random torques": random_policy(seed=0),
          "no torque at all": constant_policy(pendulum.n_actions // 2)}  # the middle action: 0 N·m
returns = {name: rollouts(policy, test_states).returns(optimal.gamma).mean()
           for name, policy in floors.items()}
display(Markdown("On the same test states, a policy of "
                 + " and one of ".join(f"{name} earns {numbers.plain(value)}"
                                       for name, value in returns.items())
                 + f", against the controller's {numbers.plain(controller)}."))

# %% [markdown]
# ## The optimal controller
#
# The finest grid's lookahead policy, drawn as the DQN agents are: its greedy torque, its value
# V*(s), and one episode from hanging down at rest. It is the reference every DQN map is read
# against: where a learned policy's torque map differs from this one, the learned policy is
# not optimal there. Its value map shares the DQN maps' colour scale, from −10 to 20 = 1/(1 − γ):
# the states that are about to spin, far below −10, take its bottom colour.

# %%
from pendulum_dqn.baselines.results import optimal_view
from pendulum_dqn.pipeline.policy_figures import policy_figures

controller_view = optimal_view(optimal)  # the controller, drawn as the DQN agents are
optimal_outputs = policy_figures(controller_view, figures_dir / "optimal",
                                 grid_resolution=grid_resolution,
                                 visitation_episodes=visitation_episodes)
optimal_outputs["policy"]

# %%
from pendulum_dqn.analysis.evaluation import StateGrid

grid = StateGrid.regular(grid_resolution)
optimal_torques = controller_view.torque_map(grid)  # (101, 101) N·m
display(Markdown(narration.torque_sentence(optimal_torques, "The optimal controller")))

# %% [markdown]
# How to read the map (a full build's, on value iteration's finest grid). It is mostly at the two
# limits, ±5 N·m (the sentence above gives the share; the exercises ask why). The two large regions,
# red above the middle row (θ̇ > 0) and blue below it, push with the motion: torque and speed of one
# sign, which adds energy, the swing-up. At higher speeds the map breaks into thin diagonal bands
# whose sign alternates, so there the optimum also pushes against the motion and brakes: a pendulum
# that spins too fast passes the speed limit (−100 a step). This notebook does not explain the
# bands' exact shape, and a learned policy need not reproduce them to score near the optimum.

# %%
optimal_outputs["value"]

# %%
optimal_values = controller_view.value_map(grid)  # (101, 101) V* at the map's states
display(Markdown(narration.value_sentence(optimal_values, controller_view.value_at(),
                                          "The optimal controller")))

# %%
optimal_outputs["trajectory"]

# %%
swing = controller_view.example_rollout()  # from hanging down at rest
display(Markdown(narration.trajectory_sentence(swing, "The optimal controller")))

# %%
display(Image(filename=optimal_outputs["animation"]))

# %% [markdown]
# ## Tabular Q-learning (representative seed)
#
# The course's tabular homework with DQN's budget: a 31 × 31 table learns each cell's values
# only from the visits to it, where a network generalises from each update to nearby states. A
# plausible reading of its lower score is that with the same number of steps much of the table is
# still at its initial values at the end: the sentence under its torque map counts the states
# where it is (a count that fits the reading, not a test of it).
# The maps are of the seed with the median final score.

# %% [markdown]
# Its update, as the package codes it (`pendulum_dqn/baselines/q_learning.py`), all seeds' tables
# at once: at each step the taken action's value in the current cell moves a step α towards the TD
# target, which is bootstrapped on every step, the truncated last one included, as DQN's is.

# %%
import inspect
import textwrap

from pendulum_dqn.analysis.views import representative_run, run_view
from pendulum_dqn.baselines.q_learning import q_learning

source = inspect.getsource(q_learning)
start = source.index("        for t in range(horizon):")
step_loop = source[start:source.index("        protocol.after")]  # one episode's steps
tabular_run = representative_run(tabular, GROUP)  # the seed with the median final score
settings = tabular_run.spec.tabular  # the runs' step size and grid
display(Markdown(f"α = {numbers.setting(settings.step_size)}, on a {settings.grid.n_theta} × "
                 f"{settings.grid.n_thetadot} grid of cells:\n\n```python\n"
                 + textwrap.dedent(step_loop) + "```"))

# %%
tabular_agent = run_view(tabular_run)
tabular_outputs = policy_figures(tabular_agent, figures_dir / "q-learning",
                                 grid_resolution=grid_resolution,
                                 visitation_episodes=visitation_episodes)
tabular_outputs["policy"]

# %%
from pendulum_dqn.analysis import readouts

tabular_torques = tabular_agent.torque_map(grid)  # (101, 101) N·m
no_choice = readouts.tied_table_states(tabular_run, grid)  # (101, 101) all 31 values equal
display(Markdown(narration.torque_sentence(tabular_torques, "Tabular Q-learning") + " "
                 + narration.table_ties_sentence(no_choice, "Q-learning")))

# %% [markdown]
# The same map with those states grey, beside the optimal controller's: what is left in colour is
# what the table chose.

# %%
import numpy as np

from pendulum_dqn.analysis import figures

chosen = np.where(no_choice, np.nan, tabular_torques)  # NaN, drawn grey, where nothing was chosen
maps = {"Q-learning, no choice grey": chosen, "the optimum": optimal_torques}  # (101, 101) N·m each
display(figures.policy_heatmap(maps, grid))
display(Markdown(narration.no_choice_sides_sentence(no_choice, grid)))

# %%
tabular_outputs["value"]

# %%
tabular_values = tabular_agent.value_map(grid)  # (101, 101)
display(Markdown(narration.value_sentence(tabular_values, tabular_agent.value_at(),
                                          "Tabular Q-learning")))
display(Markdown(narration.bound_sentence(tabular_values, tabular_run.spec.config.gamma)))

# %%
tabular_outputs["trajectory"]

# %%
mean_final = tabular.scores(GROUP, "final").mean()  # over seeds, on the test states
tabular_swing = tabular_agent.example_rollout()  # from hanging down at rest
display(Markdown(narration.trajectory_sentence(tabular_swing, "Tabular Q-learning")
                 + f" Its final discounted return on the test states is "
                 f"{numbers.plain(mean_final)} (mean over seeds) against the optimal "
                 f"controller's {numbers.plain(controller)}."))

# %% [markdown]
# ## Many seeds, and where the table's interval comes from
#
# A learner's score depends on its seed (the network's first weights, the ε-greedy draws, the
# resets), so every learner here, tabular or deep, is trained on many seeds and reported as a mean
# with an interval. The table at the top gives Q-learning's as mean ± σ [95% t-interval]. By hand,
# from the seeds' final scores: mean ± t · σ/√n, with t the t distribution's 97.5% point at n − 1
# degrees of freedom. The interval is about the *mean* over seeds: of intervals built this way from
# fresh seeds, 95% would cover the mean that endless seeds would give. How far one new seed may land
# from that mean is σ's to say, not the interval's. The bootstrap, used by the learning curves' dark
# bands and most tests of 05 to 07, assumes no t distribution: it draws n seeds from the n with
# replacement, many times, and takes the middle 95% of the resampled means.

# %%
from scipy import stats

from pendulum_dqn.analysis.statistics import t_interval

# (S,) each seed's final discounted return on the test states
final = tabular.scores(GROUP, "final")
n, mean, sd = len(final), final.mean(), final.std(ddof=1)
t_value = stats.t.ppf(0.975, n - 1)
half_width = t_value * sd / np.sqrt(n)
# the table's interval
np.testing.assert_allclose((mean - half_width, mean + half_width), t_interval(final))
resampled_means = np.random.default_rng(0).choice(final, size=(10_000, n)).mean(1)  # (10000,)
mean_text, bootstrap = numbers.plain(mean), np.percentile(resampled_means, [2.5, 97.5])
interval = numbers.interval((mean - half_width, mean + half_width))
display(Markdown(f"n = {n} seeds, mean {mean_text}, σ = {numbers.plain(sd)}, "
                 f"t = {numbers.plain(t_value)}: {mean_text} ± {numbers.plain(half_width)} = "
                 f"{interval}, the table's interval. The bootstrap gives "
                 f"{numbers.interval(bootstrap)}."))

# %% [markdown]
# ## Exercises
#
# Answer from the maps above; the collapsed cell below computes the answers (click its bar to
# open it).
#
# 1. **Bang-bang.** The sentence under the optimum's torque map gives the share of states where it
#    applies the largest torque. Why does a swing-up under a torque limit do that so often? Where on
#    the map would you expect it not to?
# 2. **An untrained table.** The sentence under Q-learning's torque map gives the share of states
#    in table cells whose 31 values are all equal. How can a cell of the table end training with
#    all its values equal, and what does its greedy torque there tell you about the policy?
# 3. **A yardstick.** Notebooks 04, 05 and 07 divide a DQN agent's score on the test states by the
#    optimal controller's return on them. Why that, and not E[V*(s₀)]?

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.analysis import exercises

display(Markdown(exercises.numbered([
    exercises.bang_bang_answer(optimal_torques, grid, PendulumConfig().upright_angle),
    "A cell's values change only when an update uses a transition from a state in it, so a "
    "cell that the ε-greedy runs never reach keeps the values it started with, all equal. The "
    "argmax of equal values is the first action, so its greedy torque there is the table's "
    f"start, not a choice: {numbers.percent(no_choice.mean())}% of the map's states, grey above.",
    "The controller's return is measured as the agents' scores are: over the same 100-step "
    "episodes from the same test states. E[V*(s₀)] averages over the reset distribution, not over "
    "these states, and counts rewards beyond step 100 that no episode collects. (Phase 2 goes one "
    "step further, to the best any policy can do in those 100 steps: notebook 06.)"])))

# %% [markdown]
# ## What to take away
#
# - A table learns a cell only from visits to it; a network generalises from each update to
#   nearby states.
# - The optimal controller is the yardstick: every later share of "the optimum" in 04, 05 and 07
#   divides by its return on the test states.
# - σ says how far one seed lands from another; the interval says how well the seeds pin down the
#   mean.

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.bound_sentence, narration.no_choice_sides_sentence, narration.table_ties_sentence,
    narration.torque_sentence, narration.trajectory_sentence, narration.truncation_sentence,
    narration.value_sentence)))
