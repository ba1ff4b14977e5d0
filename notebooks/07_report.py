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
# # 7 · The report: the ablation, the baselines, the course report's claims
#
# Everything the LaTeX report quotes is computed here from the saved runs, the baselines
# and the gap study's `gap.json` (written by `05_gap_study`), and written to `results_dir`:
# `summary.json`, the macros every number of the report comes from, and the generated
# tables. The analysis plan (`pendulum_dqn/analysis/plan.py`) fixes every test.
#
# **If you are here for DQN.** Read "What the study found", "What it teaches about DQN", "The
# ablation", "What each variant learned, beside the optimum" and "The ablation as a 2 × 2". The
# other sections from "The course report's claims" on hold phase 1's own tests, decided on the runs
# that 06's plan was drawn from (06's verdicts, on fresh seeds, are the ones that stand), and
# descriptions of how runs collapse and how robust the verdicts are.

# %% tags=["parameters"]
study_dir = "../build/runs"
baselines_dir = "../build/baselines"
extension_dir = "../build/extension"
figures_dir = "../build/figures"
results_dir = "../build/results"

# %%
import json
from pathlib import Path

import numpy as np
from IPython.display import Image, Markdown, display

from pendulum_dqn.analysis import figures, narration, numbers
from pendulum_dqn.baselines.q_learning import GROUP as Q_LEARNING
from pendulum_dqn.baselines.results import load_optimal
from pendulum_dqn.pipeline import findings, notebook_tables, report_inputs
from pendulum_dqn.pipeline.notebooks import output_folder
from pendulum_dqn.pipeline.summary import load_extension
from pendulum_dqn.pipeline.summary import summary as study_summary
from pendulum_dqn.storage.study import Study

# %%
# phase 1's runs, the baselines, and 05's and 06's results
figures_dir, results_dir = output_folder(figures_dir), output_folder(results_dir)
study = Study.load(study_dir)
tabular = Study.load(Path(baselines_dir) / Q_LEARNING)  # the tabular runs, in DQN's run format
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")
gap = json.loads((results_dir / "gap.json").read_text())
# None unless `reproduce --extend` trained it with this code
extension = load_extension(extension_dir, study)
phase1 = study_summary(study, tabular, optimal, gap, extension)
# with 05's and 06's results, and the 100-step optimum (notebook 06)
summary = report_inputs.report_summary(phase1, results_dir,
                                       Path(baselines_dir) / "finite-horizon.npz")

# %% [markdown]
# ## What the study found
#
# Phase 2's confirmatory verdicts first, then phase 1's exploratory findings, each sentence
# generated from `summary.json`.

# %%
display(Markdown(findings.overview(summary)))

# %% [markdown]
# ## One word, several measures
#
# Three words in the lines above are measured more than one way in this study, and the notebooks
# use each way somewhere. Each row is one way: what it measures, its value in this build, and
# which numbers or verdicts it decides. Where two numbers for one word disagree (phase 1's share
# of the optimum and phase 2's, say), check which row each came from before reading a contradiction.

# %%
from pendulum_dqn.analysis import phase2_plan

lasting = phase2_plan.arm_collapsed(study, "standard")  # (S,) phase 2's rule on phase 1's runs
display(Markdown(notebook_tables.several_measures_table(summary, lasting)))

# %% [markdown]
# ## What it teaches about DQN
#
# Notebook 02 set replay and the target network against the *deadly triad* (bootstrapping, a
# function approximator and off-policy data, Sutton and Barto 2018, §11.3): each weakens one link,
# so removing either should make learning less stable. The mechanism does not say which matters
# more on a given task, nor whether a component helps a run *find* a good policy or *keep* it. The
# ablation's 2 × 2 (below) answers both for this pendulum, since a run's final score is its
# checkpoint's score plus what it kept of it (final − checkpoint), and each effect splits the same
# way. The max in the target leans upward (04's "Does the network believe its own policy?");
# double Q, a factor of the gap study (05), is meant to correct that, and 05 reads whether its runs
# show it.

# %%
if "ablation" in summary:  # the 2 × 2 needs all four variants
    display(Markdown(findings.lessons(summary)))

# %% [markdown]
# ## The ablation
#
# Every variant's greedy return on the validation states, one panel each with the others' medians
# in grey behind it, beside tabular Q-learning and the optimal controller (its return on the same
# validation states) for scale.

# %%
optimal_returns = {"discounted": optimal.eval_discounted_return.mean(),  # on the validation states
                   "undiscounted": optimal.eval_return.mean()}
figures.ablation_plot(study, baselines=tabular, optimum=optimal_returns,
                      out=figures_dir / "ablation")

# %% [markdown]
# The table in the form of Mnih et al.'s Extended Data Table 3: mean ± σ over seeds, then the
# 95% t-interval of the mean in brackets. The "final weights" and "checkpoint" rows are scored on
# the held-out test states, the checkpoint chosen on the validation curve; "last 10% of validation
# evaluations" is the mean of the last tenth of the validation curve (the *tail*). The optimal
# controller is one deterministic policy, with no seeds: its cell gives the standard error of its
# mean over the start states instead.

# %%
from pendulum_dqn.analysis.tables import ablation_summaries, ablation_table_markdown
from pendulum_dqn.baselines.results import optimal_columns, optimal_standard_errors

columns = {**ablation_summaries(study), **ablation_summaries(tabular),
           "optimal": optimal_columns(optimal)}
errors = {"optimal": optimal_standard_errors(optimal)}
display(Markdown(ablation_table_markdown(columns, standard_errors=errors)))
display(Markdown(narration.ablation_sentence(summary)))

# %% [markdown]
# The four variants side by side, each its median seed (by final test score), from the same start:
# hanging down at rest. Watch how many swings each needs and whether it stays up.

# %%
from pendulum_dqn.analysis.views import representative_run, run_view

views = [run_view(representative_run(study, variant)) for variant in study.groups]
swings = {view.name: view.example_rollout() for view in views}
display(Image(filename=figures.pendulum_animation(swings, figures_dir / "ablation-swing.gif")))
for name, rollout in swings.items():
    display(Markdown(narration.trajectory_sentence(rollout, name)))

# %% [markdown]
# ## What each variant learned, beside the optimum
#
# The same median seeds' greedy torque and value $V(s) = \max_a Q(s, a)$ over the state space,
# then tabular Q-learning's median seed (notebook 03) and the optimal controller's, on notebook
# 04's shared colour scales. The table reads each map against the optimum's: the share of states
# at full torque (the optimum is close to bang-bang), the share where the torque pushes the same
# way as the optimum's, the largest value (above 1/(1 − γ) is an overestimate) and the median
# distance from V*. Each share counts the map's states alike, not the states a policy visits: a
# policy can push the optimum's way over most of the map and still fail the swing-up, which
# passes through a narrow band of it.

# %%
from pendulum_dqn.analysis.evaluation import StateGrid
from pendulum_dqn.analysis.readouts import full_torque_share, tied_table_states
from pendulum_dqn.analysis.tables import markdown
from pendulum_dqn.baselines.results import optimal_view

grid = StateGrid.regular(101)
optimal_agent = optimal_view(optimal)
tabular_run = representative_run(tabular, Q_LEARNING)
tabular_view = run_view(tabular_run)
maps = {view.name: (view.torque_map(grid), view.value_map(grid))  # (101, 101) each
        for view in [*views, tabular_view, optimal_agent]}
optimal_torques, optimal_values = maps[optimal_agent.name]
# the table's states of no choice (03) drawn grey, NaN, and left out of its torque columns
no_choice = tied_table_states(tabular_run, grid)  # (101, 101)
tabular_torques, tabular_values = maps[tabular_view.name]
maps[tabular_view.name] = (np.where(no_choice, np.nan, tabular_torques), tabular_values)
display(figures.policy_heatmap({name: torques for name, (torques, _) in maps.items()}, grid))
display(figures.value_heatmap({name: values for name, (_, values) in maps.items()}, grid))

# %% [markdown]
# Each map read against the optimum's, over the map's states:

# %%
rows = []
for name, (torques, values) in maps.items():
    chosen = ~np.isnan(torques)  # (101, 101) every state but a table's states of no choice
    same_direction = np.mean((np.sign(torques) == np.sign(optimal_torques))[chosen])
    distance = np.median(np.abs(values - optimal_values))  # from V*, over the map's states
    rows.append([name, f"{numbers.percent(full_torque_share(torques[chosen]))}%",
                 f"{numbers.percent(same_direction)}%", numbers.plain(float(values.max())),
                 numbers.plain(float(distance))])
header = ["policy", "full torque", "same direction as the optimum", "largest V", "median |V − V*|"]
display(Markdown(markdown(header, rows)))
display(Markdown(f"The torque columns of {tabular_view.name} count only the "
                 f"{numbers.percent(1 - no_choice.mean())}% of the map's states where its table "
                 "chose an action; the rest are grey on its map (notebook 03)."))

# %% [markdown]
# ## The course report's claims
#
# **The rule.** Each claim is a test of the plan. "About x" holds when the 95% t-interval of the
# mean lies inside [x − δ, x + δ], and does not hold when it lies outside. "More" holds when the
# interval of the paired difference lies above 0, and does not hold when it lies below.
#
# **The family.** The six claims form one family. *p_Holm* is Holm's adjusted p-value (notebook 05
# works the procedure step by step), and a claim is decided only when it is below 0.025.
# *Detectable* is what the design could have decided, from its own spread: for an equivalence
# claim, the smallest margin δ that its interval lies inside; for a one-sided claim, the MDE (the
# effect decided with power 0.8 at Bonferroni's level α/6), in the claim's own units.
#
# **Two readings of the course.** The rows of the family *course-worded* test the same claims as
# the course words them ("more erratic early in training" rather than "more erratic"). That family
# was added after the data, under its own Holm adjustment. "More erratic" is measured by phase 1's
# *instability* (defined in 06's table of measures): over the second half of training in the plan's
# family, as its plan declared, and over the first half in the course-worded one. Neither family
# overrides the other. Phase 2 (06) decides the plan's version on fresh seeds, and its verdicts are
# the ones the study stands by. Where the two families test a claim on the same runs, the estimate
# is the same and the interval can differ: a row whose *Detectable* reads "n/a (bootstrap)" is
# decided on a bootstrap interval over seeds, the others on the t-interval.

# %%
display(Markdown(notebook_tables.claims_table(summary["claims"] + summary["claims_worded"])))
display(Markdown(narration.holm_sentence(summary["claims"])))

# %% [markdown]
# **One claim, three tests.** The course's "more erratic without the target" is decided three
# times in this study, and they need not agree, because they measure different things. Phase 1's
# *instability* (the mean |change| between successive evaluations) counts a learning curve's rise,
# so over the first half of training, where the curves climb, it counts how far a run climbs as
# well as how it wobbles. Phase 2's *fluctuation* (the mean distance from the curve's
# running median) leaves a steady rise out. 06 measures the same runs both ways.

# %%
display(Markdown(notebook_tables.erratic_table(summary)))

# %% [markdown]
# ## The ablation as a 2 × 2
#
# Replay's and the target network's main effects and their interaction, per seed on common
# random numbers, with 95% bootstrap intervals over seeds.

# %%
effects = summary["ablation"]["effects"]
display(Markdown(notebook_tables.ablation_effects_table(effects)))
display(Markdown(findings.effects_sentence(effects)))

# %% [markdown]
# Replay's main effect by hand. Each seed trained all four variants, so each seed gives one value:
# the mean of the two variants with replay minus the mean of the two without.

# %%
from pendulum_dqn.analysis.claims import paired

# (S,) each: the final scores of the seeds all four share
standard, no_target, no_replay, neither = paired(study, "standard", "no-target", "no-replay",
                                                 "no-replay-no-target")
replay_by_hand = (standard + no_target) / 2 - (no_replay + neither) / 2  # (S,)
assert np.isclose(replay_by_hand.mean(), effects["replay"]["estimate"])
display(Markdown(f"Over {len(replay_by_hand)} seeds, replay's effect averages "
                 f"{numbers.plain(replay_by_hand.mean())}, as in the table; it is above 0 on "
                 f"{(replay_by_hand > 0).sum()} of them."))

# %% [markdown]
# ## Late collapse
#
# A run collapses when its final test score lies more than Δ = 1 below its checkpoint's.
# Every seed's validation curve of standard DQN and of no-replay-no-target, the collapsed ones
# in red with a cross where the validation score left its best for good (a run whose final
# test score fell but whose validation score came back within Δ at the end has no cross). The
# thin lines need not be told apart: the bold ones are each group's median, collapsed and kept.
# Read how many crosses there are, where they fall in training, and where the red median ends
# against the grey one and the optimum's dashed line. Each panel's y-axis leaves out the lowest 5%
# of the points after the first tenth of training (single deep dips), never a cross.

# %%
panels = [{"title": variant, "episodes": study.eval_episodes(variant),
           "curves": study.eval_curve(variant, discounted=True),
           "collapsed": summary["collapse"][variant]["collapsed"],
           "collapse_episodes": summary["collapse"][variant]["episodes"]}
          for variant in ("standard", "no-replay-no-target") if variant in study.groups]
figures.collapse_plot(panels, optimum=optimal_returns["discounted"], out=figures_dir / "collapse")

# %%
display(Markdown(notebook_tables.collapse_table(summary["collapse"], study.groups)))
training_episodes = study.runs["standard"][0].spec.config.episodes
display(Markdown(narration.collapse_sentence(summary["collapse"], study.groups) + " "
                 + narration.late_collapse_sentence(summary["collapse"], training_episodes,
                                                    study.groups)))

# %% [markdown]
# ## Inside a collapse (exploratory)
#
# At every evaluation each run recorded its greedy values max_a Q on the validation states and
# its weights' norm; with the TD loss since the previous evaluation and the share of greedy
# validation steps that spin (|θ̇| > 15), each collapsed run's series are drawn aligned on its
# collapse. Only a collapse with a date is drawn (the legend counts them): a run whose final
# score fell but whose validation curve came back within Δ at the end has none. Declared after the
# data: it describes, it tests nothing.

# %%
every = study.runs[study.groups[0]][0].spec.config.eval_every_episodes
diagnostics = dict(every=every, optimum=optimal_returns["discounted"])
runs = summary["collapse_diagnostics"]
figures.diagnostics_plot(runs, **diagnostics, wide=True)  # across the notebook's width

# %% tags=["plumbing"] jupyter={"source_hidden": true, "outputs_hidden": true}
# the report's figure, a column wide: written for the PDF, not shown here
report_figure = figures.diagnostics_plot(runs, **diagnostics, out=figures_dir / "diagnostics")

# %%
display(Markdown(notebook_tables.collapse_changes_table(summary["collapse_changes"])))
display(Markdown(findings.collapse_mechanism_sentence(summary["collapse_changes"])))

# %% [markdown]
# ## Sensitivity of the verdicts
#
# Each claim's Holm-adjusted verdict at δ = 0.5, 1 and 1.5 (final score) and for each score
# (δ = 1). A decided verdict that holds across the row does not hang on the plan's choices; one
# that is inconclusive across the row is undecided under every choice, which is not the same.

# %%
names = {claim["id"]: claim["name"] for claim in summary["claims"]}  # each claim in words
display(Markdown(notebook_tables.robustness_table(summary["verdict_robustness"], names)))
display(Markdown(narration.robustness_sentence(summary["verdict_robustness"], names)))

# %% [markdown]
# ## Robust aggregates: a performance profile
#
# The fraction of runs whose final test score exceeds τ, with a 95% bootstrap band over seeds
# (Agarwal et al. 2021); the dashed line is the optimal controller on the same test states.

# %%
final_scores = {variant: study.scores(variant, "final") for variant in study.groups}  # (S,) each
optimal_score = summary["optimal"]["test_discounted"]  # the optimal controller, on the test states
figures.performance_profile_plot(final_scores, optimum=optimal_score,
                                 out=figures_dir / "performance-profile")

# %%
display(Markdown(narration.profile_sentence(final_scores, optimal_score)))

# %% [markdown]
# ## The extension (exploratory)
#
# With `nox -s extend` (`reproduce --extend`), collapsed runs are continued to twice the episodes
# beside as many runs of the same variant that did not collapse, and the course's and the
# confirmed cell train for twice the episodes on fresh seeds. A continued run comes back when its
# final test score lies within Δ of the checkpoint score of its first half. Without the extension
# this section says so, and the report names it as not run.

# %%
from pendulum_dqn.analysis.extension import LONG_CELLS

if summary["extension"] is None:
    # a figure of an earlier extension must not outlive it
    figures.remove_figure(figures_dir / "extension")
    display(Markdown("The extension was not run for this build (or was trained by other code)."))
else:
    rows = summary["continuation"]
    display(Markdown(notebook_tables.continuation_table(rows)))
    collapsed = {(row["variant"], row["seed"]): row["collapsed"] for row in rows}
    continued = [{"title": variant, "episodes": extension.eval_episodes(variant),
                  "curves": extension.eval_curve(variant, discounted=True),
                  "collapsed": [collapsed[variant, seed] for seed in extension.seeds(variant)]}
                 for variant in dict.fromkeys(row["variant"] for row in rows)]
    figures.extension_plot(continued, summary["extension"]["long_runs"], labels=LONG_CELLS,
                           optimum=optimal_returns["discounted"], out=figures_dir / "extension")

# %% [markdown]
# ## Exercises
#
# Work each out first; the collapsed cell below computes the answers from `summary.json` and the
# runs (click its bar to open it).
#
# 1. **Why adjust at all.** Six independent tests, each at α = 0.025 with no adjustment: what is the
#    chance that at least one gives a false verdict when every null hypothesis is true?
# 2. **How sure is a collapse rate?** Standard DQN collapses in some of its seeds (the collapse
#    table). What is the 95% Clopper–Pearson interval on its collapse rate, and could a study of 10
#    seeds tell a rate like it from 0?
# 3. **Reading the profile.** What share of each variant's seeds ends with a final test score above
#    10? Check your reading of the performance profile against it.

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from scipy import stats

from pendulum_dqn.analysis import exercises
from pendulum_dqn.analysis.plan import ALPHA

collapsed = summary["collapse"]["standard"]
test = stats.binomtest(collapsed["count"], collapsed["n"])
clopper_pearson = test.proportion_ci(0.95, method="exact")
above_ten = {variant: float(np.mean(scores > 10)) for variant, scores in final_scores.items()}
display(Markdown(exercises.numbered([
    exercises.family_answer(ALPHA, len(summary["claims"])),  # the family's tests
    exercises.collapse_rate_answer(collapsed["count"], collapsed["n"], clopper_pearson),
    exercises.profile_answer(above_ten, 10)])))

# %% [markdown]
# ## Outputs for the report
#
# Plumbing, collapsed: summary.json and the LaTeX files the report inputs, written by
# `pipeline/report_inputs.py`.

# %% tags=["plumbing"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.pipeline.summary import timing

report_inputs.write_report_inputs(results_dir, summary, columns, optimal_standard_errors(optimal),
                                  timing(study))

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    findings.collapse_mechanism_sentence, findings.effects_sentence, findings.lessons,
    findings.overview, narration.ablation_sentence, narration.collapse_sentence,
    narration.holm_sentence, narration.late_collapse_sentence, narration.profile_sentence,
    narration.robustness_sentence, narration.trajectory_sentence)))
