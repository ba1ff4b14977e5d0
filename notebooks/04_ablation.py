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
# # 4 · One variant of the ablation
#
# This notebook is run once per variant (papermill sets `variant`). It says what the variant
# removes from DQN, why that should matter and what to expect, before any result; then it reads
# the variant's saved runs, over all seeds and for its median seed.
#
# The four copies share their code and their fixed text. Of the executed copies that `reproduce`
# writes, `04a_ablation-standard` prints that text in full; the other three keep each section's
# heading and point to 04a for its explanation, so they hold the variant's own why, numbers, figures
# and generated readings. Read 04a first, since every other copy compares its variant with
# standard's runs; then 04b (no target network), 04c (no replay) and 04d (both removed).

# %% tags=["parameters"]
variant = "standard"
study_dir = "../build/runs"
baselines_dir = "../build/baselines"
figures_dir = "../build/figures"
grid_resolution = 101
visitation_episodes = 1000
try_episodes = 300  # the try-it cell's runs

# %%
from pathlib import Path

import numpy as np
from IPython.display import Image, Markdown, display

from pendulum_dqn.analysis import figures, narration, numbers, phase2_plan, readouts
from pendulum_dqn.analysis.ablation import group_collapse
from pendulum_dqn.analysis.tables import ablation_summaries, ablation_table_markdown
from pendulum_dqn.baselines.results import load_optimal
from pendulum_dqn.pipeline.notebooks import output_folder
from pendulum_dqn.storage.study import Study

# %%
# the study's runs and the optimal controller (notebook 03)
figures_dir = output_folder(figures_dir)
study = Study.load(study_dir)
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")
display(Markdown(f"**This copy: {variant}.**\n\n## {variant}: what it removes, and why\n\n"
                 + narration.variant_why(variant)))

# %% [markdown] tags=["shared"]
# ## Its scores
#
# Each seed's final weights are scored on held-out *test* start states; the "checkpoint" row
# scores the weights that did best on the *validation* states during training, and "last 10%"
# averages the validation curve's end. Mean ± σ over seeds, with the 95% t-interval of the mean
# that notebook 03 builds by hand.

# %%
display(Markdown(ablation_table_markdown({variant: ablation_summaries(study)[variant]})))
# (S,) each seed's final discounted return on the test states
final = study.scores(variant, "final")
# the optimal controller's, on the same states
optimal_score = float(optimal.test_discounted_return.mean())
share = final.mean() / optimal_score
display(Markdown(f"{variant}'s mean final score, {numbers.plain(final.mean())}, is "
                 f"{numbers.percent(share)}% of the optimal controller's "
                 f"{numbers.plain(optimal_score)} on the same test states."))
# the course's claims of this variant, as phase 2's plan words them
claims = [f"- “{test.claim}”" for test in phase2_plan.TESTS
          if test.family == "course" and variant in test.arms]
display(Markdown("The course's report claims of this variant (phase 2, notebook 06, tests each on "
                 "fresh seeds):\n\n" + "\n".join(claims) if claims else
                 "The course's report makes no claim about this variant."))

# %% [markdown] tags=["shared"]
# The variants of the ablation train on the same seeds, so a variant is compared with standard seed
# by seed: the difference of their scores on each seed, then the mean of those differences with its
# t-interval, built as 03 builds one. A seed that is hard for both then cancels out. A run
# *collapses* when its final score lies more than Δ below its own best checkpoint's: phase 1's
# rule. It also counts a dip at the last evaluation that training would have recovered from,
# which is why phase 2 (06) asks instead for a fall that lasts: the mean of the last 10
# evaluations more than Δ below the best mean of any 10 successive ones. The cell counts both on
# the same runs, and 07 counts how many of phase 1's collapses fall at the very end.

# %%
from pendulum_dqn.analysis.claims import paired
from pendulum_dqn.analysis.plan import COLLAPSE_MARGIN
from pendulum_dqn.analysis.statistics import t_interval

# this variant, and standard where it is another
compared = list(dict.fromkeys([variant, "standard"]))
collapsed = {name: group_collapse(study, name) for name in compared}  # count of n seeds, each
# the rule by hand: (S,) the final weights score more than Δ below the checkpoint
by_hand = final < study.scores(variant, "best") - COLLAPSE_MARGIN
assert by_hand.sum() == collapsed[variant]["count"]
scores, standard_scores = paired(study, variant, "standard", score="final")  # (S,) the same seeds
difference = scores - standard_scores  # (S,) seed by seed: zeros for standard itself
interval = t_interval(difference)  # of the mean difference
display(Markdown(narration.against_standard_sentence(variant, scores, standard_scores, interval,
                                                     collapsed)))

# %%
# phase 2's rule on the same runs, as its plan measures it: the mean of the last 10 validation
# evaluations more than 1 below the best mean of 10 successive ones, a fall that lasts
lasting = phase2_plan.arm_collapsed(study, variant)  # (S,) 1 where the run collapsed
display(Markdown(f"Of {variant}'s {len(lasting)} seeds, {collapsed[variant]['count']} collapse by "
                 f"phase 1's rule and {int(lasting.sum())} by phase 2's, which asks that the fall "
                 "last."))

# %% [markdown] tags=["shared"]
# ## The expectation, read against the runs
#
# Each part of the expectation above compares this variant with another on the seeds both share:
# the final score, the seeds' spread σ, the share of seeds that collapse, or the *fluctuation* of
# the validation curve (its mean distance from its own running median over 5 evaluations, in the
# first half of training: a steady rise scores 0, only ups and downs count). A part came out "as
# predicted" when the 95% interval of the difference lies wholly on the predicted side of 0, "the
# opposite" when wholly on the other, and "undecided" when it spans 0: a reading of the runs, not
# a test (those are 06's and 07's).

# %%
from pendulum_dqn.analysis.predictions import prediction_markdown, prediction_rows

predicted = prediction_rows(study, variant)  # each comparison the expectation makes, read
display(Markdown(prediction_markdown(predicted)))

# %% [markdown] tags=["shared"]
# The fluctuation of one seed's curve, by hand: each evaluation's distance from the median of the
# five centred on it (the curve's ends repeated to fill the window), averaged over the first half
# of the evaluations.

# %%
from pendulum_dqn.analysis.phase2_plan import FLUCTUATION_SHARE, FLUCTUATION_WINDOW, arm_fluctuation

curve = study.eval_curve(variant, discounted=True)[0]  # (V,) the first seed's validation returns
half = FLUCTUATION_WINDOW // 2  # the window's evaluations either side of its centre
padded = np.concatenate([[curve[0]] * half, curve, [curve[-1]] * half])  # (V + 2·half,)
counted = max(1, int(len(curve) * FLUCTUATION_SHARE))  # the first half of the evaluations
distances = [abs(curve[i] - np.median(padded[i:i + FLUCTUATION_WINDOW])) for i in range(counted)]
np.testing.assert_allclose(np.mean(distances), arm_fluctuation(study, variant)[0])
display(Markdown(f"The first seed's fluctuation: {numbers.plain(np.mean(distances))}, the mean of "
                 f"{len(distances)} distances, on a curve whose values span "
                 f"{numbers.plain(np.ptp(curve))} in all."))

# %% [markdown] tags=["shared"]
# ## Learning curves
#
# Left discounted, right undiscounted. Top: the ε-greedy training return, a 10-episode moving
# mean. Bottom: the greedy policy's return, evaluated every few episodes from the same fixed
# *validation* start states for every run (the scores above are on other, held-out *test* states).
# The thick line is the median of the seeds and the band holds their middle half (from the 25th to
# the 75th percentile), so one seed's deep dip at one evaluation hardly moves either. The thin dark
# line is one seed alone: the run this notebook reads below, the median seed by final score. Its
# dips are what a single run's curve looks like, and what the median hides. The dashed line is the
# optimal controller's return on the same validation states. Each variant's axes fit its own
# curves; notebook 07's ablation figure sets all four on shared axes.

# %%
from pendulum_dqn.analysis.views import representative_run

run = representative_run(study, variant)  # the median seed by final score, read below
optimal_returns = {"discounted": optimal.eval_discounted_return.mean(),  # on the validation states
                   "undiscounted": optimal.eval_return.mean()}
figures.learning_curves(study, variant, optimum=optimal_returns, seed=run.spec.seed,
                        out=figures_dir / f"{variant}-curves")

# %%
# (S,) each seed's mean validation return over the last 10% of training
tail = study.scores(variant, "tail")
# (S,) the checkpoint's test score, the checkpoint chosen on validation
best = study.scores(variant, "best")
display(Markdown(narration.curves_sentence(tail, final, best, collapsed[variant])))

# %% [markdown] tags=["shared"]
# ## The TD loss
#
# The quantity gradient descent lowers: the mean squared TD error of each update, averaged over an
# episode's 100 updates. It is not a score. Its target, r + γ max Q_target(s′, ·), moves whenever
# the target network is copied (every step without a target network), and its inputs change as the
# policy changes what the buffer holds; a loss that rises can belong to a run that is learning to
# reach states of higher value, where the targets are larger. The pale dashed lines are the other
# variants' medians, each in its variant's colour and named in the legend.

# %%
from scipy import stats

display(figures.loss_curves(study, variant, out=figures_dir / f"{variant}-loss"))
late_loss = {name: readouts.late_loss(study, name) for name in compared}  # (S,) each
# lower loss, higher score?
rho = stats.spearmanr(late_loss[variant], final).statistic if len(final) >= 5 else None
display(Markdown(narration.loss_sentence(variant, late_loss, rho)))

# %% [markdown] tags=["shared"]
# ## What the representative run does
#
# The greedy torque over the state space (θ = 0 is upright; θ = ±π, the left and right edges, is
# hanging down), beside the optimal controller's (value iteration on the known model, notebook 03),
# then the learned state value $V(s) = \max_a Q(s, a)$ beside V*, where the greedy policy takes
# the pendulum from random resets, and one episode from hanging down at rest.

# %%
from pendulum_dqn.analysis.evaluation import StateGrid
from pendulum_dqn.analysis.views import run_view
from pendulum_dqn.baselines.results import optimal_view
from pendulum_dqn.pipeline.policy_figures import policy_figures

agent = run_view(run)  # the median seed by final score, drawn thin in the learning curves
outputs = policy_figures(agent, figures_dir / variant, grid_resolution=grid_resolution,
                         visitation_episodes=visitation_episodes)  # the paper's files
optimal_agent = optimal_view(optimal)  # value iteration's controller, notebook 03's reference
grid = StateGrid.regular(grid_resolution)
# (101, 101) N·m
torque_maps = {agent.name: agent.torque_map(grid), "the optimum": optimal_agent.torque_map(grid)}
figures.policy_heatmap(torque_maps, grid)

# %%
# the share of the map's states at ±5 N·m, the learned policy's and the optimum's
learned, optimal_share = (readouts.full_torque_share(torques) for torques in torque_maps.values())
display(Markdown(narration.full_torque_sentence(learned, optimal_share, share)))

# %% [markdown] tags=["shared"]
# The learned value: how much discounted return the network expects from each state under its
# greedy policy. Both maps come from the same $Q(s, \cdot)$: the torque map is its argmax, this
# one its max. Where several actions have nearly the same value, the argmax can flip between
# neighbouring states while the max barely moves, so the torque map can look noisier than this one.
# Every value map, in each variant's notebook and in 03's for Q-learning and V*, shares one colour
# scale, from −10 to 20 = 1/(1 − γ), so they can be compared; a value beyond either end takes that
# end's colour (the colour bar's arrow).

# %%
values, optimal_values = agent.value_map(grid), optimal_agent.value_map(grid)  # (101, 101) each
figures.value_heatmap({agent.name: values, "the optimum, V*": optimal_values}, grid)

# %%
at_rest, optimal_at_rest = agent.value_at(), optimal_agent.value_at()  # hanging down, at rest
display(Markdown("\n\n".join([  # a paragraph each
    narration.values_against_optimum_sentence(agent.name, values, optimal_values, at_rest,
                                              optimal_at_rest),
    narration.bound_sentence(values, run.spec.config.gamma),  # is any value above 1/(1 − γ)?
    narration.unseen_states_sentence(values, optimal_values, agent.name)])))

# %% [markdown] tags=["shared"]
# ## Q over the actions at three states
#
# The representative run's value of each of the 31 torques at three named states, its greedy
# action starred, beside the optimum's Q*(s, a) (dotted: the reward of the step plus γ V* of where
# it lands, from value iteration). Each panel has its own y-axis: the states' levels differ by more
# than their actions do, and it is the differences between actions that choose the action. Read
# two things in each panel: the level (a curve above Q* overestimates, and one above the wide pale
# line at 1/(1 − γ), where it is drawn, cannot be a return at all) and the shape (a star far from
# Q*'s peak is a wrong choice, and a nearly flat curve is why the torque map can be noisy where the
# value map is smooth). Inside the upright zone every step earns +1 whatever the torque, so there
# several torques are nearly equally good, and the optimum's choice need not be zero.

# %%
from pendulum_dqn.analysis.views import NAMED_STATES, action_values
from pendulum_dqn.env.dynamics import PendulumConfig, torque_of_action

gamma = run.spec.config.gamma
states = np.array(list(NAMED_STATES.values()))
named = dict(zip(NAMED_STATES, action_values(run, states)))
optimum = dict(zip(NAMED_STATES, optimal.controller().action_values(states)))
pendulum = PendulumConfig()
torques = torque_of_action(np.arange(pendulum.n_actions), pendulum)  # (31,) N·m, the plot's x-axis
display(figures.action_values_plot(named, torques, bound=1 / (1 - gamma), optimum=optimum,
                                   title=f"{agent.name}: Q(s, a) at three states",
                                   out=figures_dir / f"{variant}-action-values"))
display(Markdown(narration.action_values_sentence(named, optimum, torques, agent.name)))

# %% [markdown] tags=["shared"]
# ## Does the network believe its own policy?
#
# At every evaluation, two numbers for the same validation states: what the network *expects*,
# max_a Q(s₀, a), and the discounted return its greedy policy then *earns* from them. If the values
# were right for the policy they choose, the two would agree (up to the little that stopping each
# episode at 100 steps takes off an endless return). The TD target takes a maximum over 31 noisy
# estimates, and the largest of several noisy estimates is too large on average, so that part of the
# error pushes the values up (Thrun and Schwartz 1993; van Hasselt et al. 2016). Other errors can
# push a value either way, so a curve may also sit below what its policy earns. Double Q, one of
# the gap study's factors (05), aims at the upward part.

# %%
# (S, V): each seed at each evaluation, a mean over the validation states
expected = study.stacked(variant, "eval_greedy_value").mean(-1)
earned = study.eval_curve(variant, discounted=True)
display(figures.value_estimates_plot(study.eval_episodes(variant), expected, earned,
                                     variant=variant, bound=1 / (1 - gamma),
                                     optimum=float(optimal.eval_discounted_return.mean()),
                                     out=figures_dir / f"{variant}-value-estimates"))
gap = expected[:, -1] - earned[:, -1]  # (S,) at the last evaluation
# the most a return stopped after `horizon` steps can miss of an endless one: rewards of at most 1
truncation = gamma ** pendulum.horizon / (1 - gamma)
display(Markdown(narration.overestimate_sentence(variant, expected[:, -1], earned[:, -1],
                                                 t_interval(gap), truncation)))

# %% [markdown] tags=["shared"]
# Where the greedy policy goes from random resets (`visitation_episodes` of them; log scale): a
# policy that balances concentrates its visits near θ = 0, the map's centre column.

# %%
outputs["visitation"]

# %%
density = outputs["density"]  # (101, 101) the share of visited states in each cell, summing to 1
# the +1 zone, any speed
near_upright = density[:, np.abs(grid.theta) < pendulum.upright_angle].sum()
display(Markdown(f"{numbers.percent(near_upright)}% of the states the greedy policy visits lie in "
                 "the upright zone (|θ| < 0.1π), where each step earns +1."))

# %% [markdown] tags=["shared"]
# One episode from hanging down at rest, the hardest start: to balance, a policy must first pump
# energy in, swinging it back and forth. The sentence below says whether this one does, and when,
# beside the seeds' median: the run shown is the median seed by final score, and its swing-up need
# not be the median one.

# %%
outputs["trajectory"]

# %%
swing = agent.example_rollout()  # from hanging down at rest, as the figure above
# per seed: the first upright step from rest, None if never
swing_ups = readouts.swing_ups(study, variant)
display(Markdown(narration.trajectory_sentence(swing, agent.name) + " "
                 + narration.swing_up_sentence(swing_ups)))
reached_upright = bool((swing.rewards[0] > 0).any())  # any +1 step in the episode
# a value near V*, a policy that fails
if not reached_upright and abs(at_rest - optimal_at_rest) < 1:
    display(Markdown(narration.value_not_policy_sentence(at_rest, optimal_at_rest)))

# %% [markdown]
# The same episode as an animation.

# %%
display(Image(filename=outputs["animation"]))

# %% [markdown]
# ## Try it
#
# The first cell trains this variant as the study does and once more with the change `trial`, on
# the same two seeds, for `try_episodes` episodes (300 in a full build); the second reads them, and
# its last line gives the time it took and the study's length. Each copy first gives its variant
# back what it removes (no-target: `target_period=100`; no-replay: `replay_capacity=10_000`; both,
# for no-replay-no-target), and standard loses replay's memory (`replay_capacity=128`). Then change
# `trial` and run the two cells again: take the target network from standard (`target_period=1`),
# or try `learning_rate=3e-4` or `loss="huber"` (two of the gap study's factors). By then ε has
# finished falling, but a seed that has not yet climbed can differ from one that has by more than
# most changes do, so read the table seed by seed and expect two seeds not to settle it; the study's
# full-length runs and its tests (06, 07) are what separate configurations.

# %%
import dataclasses
import time

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.pipeline import notebook_tables
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

# each copy's first change: an ablated variant gets back what it removes; standard loses replay
first_trials = {"standard": dict(replay_capacity=128), "no-target": dict(target_period=100),
                "no-replay": dict(replay_capacity=10_000),
                "no-replay-no-target": dict(replay_capacity=10_000, target_period=100)}
trial = first_trials.get(variant, dict(learning_rate=3e-4))  # or dict(loss="huber"), ...
length = DQNConfig(episodes=try_episodes, eval_every_episodes=max(1, try_episodes // 3))
short = variant_config(variant, length)
configs = {"as studied": short, "changed": dataclasses.replace(short, **trial)}
started = time.perf_counter()
results = [result for name, config in configs.items()  # one batch per config: two seeds each
           for result in train([RunSpec(name, seed, config) for seed in range(2)])]
tried = Study.from_results(results)
seconds = time.perf_counter() - started  # both configurations

# %%
display(Markdown(notebook_tables.trial_table(tried, {name: name for name in configs})))
display(Markdown(narration.trial_sentence(tried, "as studied", "changed")))
print(f"{try_episodes} episodes a run, {numbers.plain(seconds, 1)} s for the four runs; the "
      f"study's runs train for {numbers.plain(DQNConfig().episodes)}.")

# %% [markdown]
# ## Exercises
#
# Each can be answered from this notebook's own outputs; the answers, computed from the same runs,
# are in the collapsed cell below (click its bar to open it).
#
# 1. **Overestimation.** In the plot of Q over the actions, at which of the three states does the
#    learned greedy value lie farthest above V*? The TD target is r + γ max_a Q_target(s′, a): why
#    does a max over noisy estimates tend to lie above the max of the true values, and what does
#    double DQN change?
# 2. **A loss is not a score.** In the loss plot, where does the median TD loss peak? Where it
#    rises for a while first, does that mean the network is getting worse? (Hint: what are the
#    targets made of, and how large are they once the policy starts to reach upright?)
# 3. **Seeds.** The scores' table gives a 95% t-interval of the mean over the seeds. About how many
#    seeds would halve its width?
# 4. **Predict, then run.** Pick one of the try-it cell's suggested changes, and before running it
#    write down whether you expect the final return to rise or fall. With two seeds and 300
#    episodes, which outcomes could the cell tell apart? (No answer below: this one is yours.)

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.analysis import exercises

display(Markdown("\n".join([
    "1. " + exercises.overestimation_answer(named, optimum, agent.name),
    "2. " + exercises.loss_rise_answer(study, variant),
    "3. " + exercises.seeds_answer(study.scores(variant, "final"))])))

# %% [markdown]
# ## What this copy found
#
# The variant's own results, read from the numbers above: its share of the optimum, how it stands
# against standard on the seeds they share, its collapses by both rules, its swing-ups from rest,
# and how its predictions fared.

# %%
against = None if variant == "standard" else (float(difference.mean()), interval)
display(Markdown(narration.variant_findings(variant, share, against, collapsed, lasting, predicted,
                                            swing_ups)))

# %% [markdown]
# ## What to take away
#
# - Compare a variant with standard seed by seed: a seed that is hard for both cancels out.
# - A TD loss is not a score: its targets move as the network and the policy change.
# - The greedy action is chosen by the differences between the actions' values, which can be far
#   smaller than the errors in the values: a value can be close to V* where the policy is wrong.
# - The values a network expects can exceed what its policy earns: the max in the target leans
#   upward.

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.action_values_sentence, narration.against_standard_sentence,
    narration.bound_sentence, narration.curves_sentence, narration.full_torque_sentence,
    narration.loss_sentence, narration.overestimate_sentence, narration.swing_up_sentence,
    narration.trajectory_sentence, narration.trial_sentence, narration.unseen_states_sentence,
    narration.value_not_policy_sentence, narration.values_against_optimum_sentence,
    narration.variant_findings, narration.variant_why)))
