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
# # 5 · Beyond the course: what closes the gap to the optimum
#
# The course's DQN (squared TD loss, AdamW, no gradient clipping) ends some way below the
# optimal controller. Six choices might close the gap: the three where Stable-Baselines3's
# DQN differs (the Huber loss, Adam without weight decay, clipping the gradient at norm 10),
# double DQN (van Hasselt et al. 2016), and two settings a pilot found promising, a learning
# rate of 3e-4 and a buffer of the whole run (`pendulum_dqn/agent/factors.py`).
#
# One at a time, with four seeds an arm, the pilot decided nothing. Here the six are two-level
# factors of a 2^(6−2) fractional factorial of resolution IV (`pendulum_dqn/analysis/gap_study.py`):
# 16 cells, 3 runs each on fresh seeds, so every main effect is estimated from all 48 runs,
# 24 at each level. The analysis plan (`pendulum_dqn/analysis/plan.py`) fixes the tests before
# the runs are analysed: each response's six effects form one family under Holm's procedure.
# The configuration the main effects predict best is then trained on 8 further fresh seeds.
#
# **If you are here for DQN.** The sections about DQN itself are "Does double Q lower the
# overestimate?", "Every cell" (how far each configuration gets) and "Confirmation". The others
# (the design, the words of a test, the interval by hand, Holm's steps) are how the study decides
# what its runs show, and can wait until a claim's verdict is in question.

# %% tags=["parameters"]
study_dir = "../build/runs"
gap_dir = "../build/gap"
confirmation_dir = "../build/confirmation"
baselines_dir = "../build/baselines"
figures_dir = "../build/figures"
results_dir = "../build/results"

# %%
from pathlib import Path

import numpy as np
from IPython.display import Markdown, display

from pendulum_dqn.agent.factors import CONFIRMATION_GROUP, cell_label
from pendulum_dqn.analysis import figures, narration, numbers
from pendulum_dqn.analysis.gap_study import gap_summary
from pendulum_dqn.analysis.plan import ALPHA
from pendulum_dqn.baselines.results import load_optimal
from pendulum_dqn.pipeline import notebook_tables, report_inputs
from pendulum_dqn.pipeline.notebooks import output_folder
from pendulum_dqn.pipeline.study_definition import confirmation_cell
from pendulum_dqn.pipeline.summary import finite
from pendulum_dqn.storage.study import Study

# %%
# the factorial's runs, the confirmation's, and what the gap study makes of them
figures_dir, results_dir = output_folder(figures_dir), output_folder(results_dir)
factorial = Study.load(gap_dir)
confirmation = Study.load(confirmation_dir)
# the design power's spread: the base config, other seeds
pilot = Study.load(study_dir, groups=("standard",))
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")
ceiling = float(optimal.test_discounted_return.mean())
# the cell reproduce chose once the factorial was trained
confirmed = confirmation_cell(Path(gap_dir))
summary = finite(gap_summary(factorial, confirmation, pilot, ceiling, confirmed,
                             optimal.test_discounted_return))
design = summary["design"]

# %% [markdown]
# ## The design
#
# Sixteen cells cannot hold every combination of six two-level factors (that takes 64), so the
# design is a fraction: some effects cannot be told apart and are *aliased*. Its *resolution* says
# how badly: at resolution IV every main effect is aliased only with interactions of three or
# more factors (taken as negligible), while the two-factor interactions come in alias chains,
# each estimated as one contrast.

# %%
display(Markdown(narration.design_sentence(design, ceiling)))
display(Markdown(notebook_tables.factors_table(design)))

# %% [markdown]
# ## The words of a test
#
# From here on the notebooks decide claims. These words, with the numbers the plans give them,
# are used in these senses only.

# %%
display(Markdown(notebook_tables.words_table("testing")))

# %% [markdown]
# ## One effect's interval, p-value and power, by hand
#
# Every test below rests on three tools. Here they are in plain NumPy on one effect, the learning
# rate's (3e-4 against the course's 1e-4) on the final score, before the package applies them to
# all eighteen.
#
# - **The effect**: the mean final score of the 24 runs at "+" minus that of the 24 at "−".
# - **Its bootstrap interval**: how far the effect could have moved had the same cells been
#   trained on other seeds. Within each cell, take the three runs' distances from their cell's mean
#   (the *residuals*, widened by √(3/2) because three runs understate their own spread), draw three
#   of them with replacement, add them back to the cell's mean, and recompute the effect. Ten
#   thousand such resamples give a spread of effects; the middle 95% of them is the interval.
# - **Its p-value**: the share of resamples on the other side of 0 from the effect. A one-sided
#   p-value below 0.025 is the same statement as an interval that excludes 0 on that side.

# %%
factor = next(i for i, entry in enumerate(design["factors"]) if entry["field"] == "learning_rate")
final_scores = np.array([cell["final_values"] for cell in summary["cells"]])  # (16, 3): the runs
at_plus = np.array([cell["levels"][factor] > 0 for cell in summary["cells"]])  # (16,) the "+" cells
# the effect the runs themselves give: mean of the 24 runs at "+" minus that of the 24 at "−"
estimate = final_scores[at_plus].mean() - final_scores[~at_plus].mean()

# %%
n_cells, per_cell = final_scores.shape  # 16 and 3 in the study's design
cell_means = final_scores.mean(1, keepdims=True)  # (16, 1)
residuals = (final_scores - cell_means) * np.sqrt(per_cell / (per_cell - 1))  # (16, 3)
rng = np.random.default_rng(0)
picks = rng.integers(0, per_cell, size=(10_000, n_cells, per_cell))  # the residual each run draws
resampled = cell_means + residuals[np.arange(n_cells)[:, None], picks]  # (10000, 16, 3)
draws = resampled[:, at_plus].mean((1, 2)) - resampled[:, ~at_plus].mean((1, 2))  # (10000,) effects
interval = np.quantile(draws, [0.025, 0.975])
p = (1 + min((draws <= 0).sum(), (draws >= 0).sum())) / (len(draws) + 1)
figures.bootstrap_plot(draws, estimate, interval,
                       xlabel="the learning rate's effect on the final score")

# %%
from pendulum_dqn.analysis.tables import markdown

planned = next(effect for effect in summary["effects"]
               if effect["score"] == "final" and effect["factor"] == "lr")
assert np.isclose(estimate, planned["estimate"])  # the same runs, the same arithmetic
rows = [["by hand, above", numbers.plain(estimate), numbers.interval(interval), numbers.p_value(p)],
        ["the package (the table below)", numbers.plain(planned["estimate"]),
         numbers.interval(planned["ci95"]), numbers.p_value(planned["p"])]]
display(Markdown(markdown(["", "effect", "95% interval", "p (one-sided)"], rows)))

# %% [markdown]
# The two rows share their effect exactly and differ in their interval and p-value only by which
# random resamples each drew. That p-value is the test of this one effect alone: Holm's procedure,
# below, asks more of it, because it is one of six in its family.
#
# **Power** is decided before the runs. Suppose a true effect of the plan's size: how often would
# this design decide it? An effect is a difference of two means of 24 runs, so if the runs spread
# normally with the pilot's σ (standard's final scores, on other seeds), its standard error is
# se = σ·√(1/24 + 1/24). A test at level α/6 (Holm's first step) then decides a true effect e with
# power P(Z > z₁₋α/₆ − e/se), and with power 0.8 when e exceeds (z₁₋α/₆ + z₀.₈)·se: the *minimal
# detectable effect*, MDE. The plan does not assume a normal spread: it simulates studies whose runs
# are drawn from the pilot's own, and analyses each as the real one is. Where the two rows differ,
# the pilot's scores are not spread normally: when a few low scores make much of σ, for example, a
# simulated study that draws none of them has a far smaller spread. The scores are printed below.

# %%
from scipy.stats import norm

planned_power = summary["power"]["final"]  # the plan's simulation, from the pilot's runs
sigma, effect_size, level = (planned_power["pilot"]["sd"], planned_power["effect"],
                             planned_power["level"])
half = design["runs"] // 2  # 24 runs at each level
se = sigma * np.sqrt(1 / half + 1 / half)
mde = (norm.ppf(1 - level) + norm.ppf(0.8)) * se
power = norm.sf(norm.ppf(1 - level) - effect_size / se)
rows = [["normal spread, by hand", numbers.plain(mde), numbers.plain(power)],
        ["the plan's simulation", numbers.plain(planned_power["mde"]),
         numbers.plain(planned_power["design_power"])]]
pilot_scores = np.sort(pilot.scores("standard", "final"))  # (25,) lowest first
display(Markdown(f"The pilot's {len(pilot_scores)} final scores, lowest first: "
                 f"{', '.join(numbers.plain(score) for score in pilot_scores)}; σ = "
                 f"{numbers.plain(sigma)}, so se = {numbers.plain(se)}. α/6 = "
                 f"{numbers.p_value(level)}; the plan's effect is {numbers.plain(effect_size)}.\n\n"
                 + markdown(["", "MDE", f"power at {numbers.plain(effect_size)}"], rows)))

# %% [markdown]
# ## Main effects on the three responses
#
# Effect = mean at "+" − mean at "−". Scores: 95% percentile interval and one-sided p-values
# from a residual bootstrap within cells (the runs resampled within their own cell); collapse:
# Newcombe's interval for a difference of two rates and Fisher's exact test. *p_Holm* adjusts
# within each response's family of six tests, so that the chance of any false verdict among them
# stays at 0.025; a factor *helps* or *hurts* only when p_Holm < 0.025, so an interval that
# excludes 0 ("unadjusted" column) can still be inconclusive. *Design power* is the chance the
# design would have decided an effect of the plan's size, computed before the runs from the
# pilot's spread; the *MDE* (minimal detectable effect) is the smallest true effect it decides with
# power 0.8. The figure draws the unadjusted intervals: read the verdict from the table.

# %%
for response, words in notebook_tables.RESPONSES.items():  # one family of six tests each
    family = [effect for effect in summary["effects"] if effect["score"] == response]
    display(Markdown(f"**{words}**\n\n" + notebook_tables.effects_table(family)))

# %% [markdown]
# ### Holm's procedure, step by step, on the final score
#
# Sort the family's m p-values from the smallest. The k-th is decided when it is below
# α/(m − k + 1) and every smaller one was decided; the first that fails stops the procedure, and
# it and every larger one are inconclusive. The adjusted p-value restates the same rule as one
# number to compare with α: the running maximum of (m − k + 1)·p. The cell recomputes the table's
# p_Holm for the final score; notebooks 06 and 07 decide their families the same way.

# %%
final_effects = [effect for effect in summary["effects"] if effect["score"] == "final"]
family = sorted(final_effects, key=lambda effect: effect["p"])  # smallest p first
m, still_deciding, steps = len(family), True, []
for k, effect in enumerate(family, start=1):
    level = ALPHA / (m - k + 1)  # the k-th smallest p-value's threshold
    still_deciding = still_deciding and effect["p"] < level
    steps.append([effect["label"], numbers.p_value(effect["p"]),
                  f"α/{m - k + 1} = {numbers.p_value(level)}",
                  "decided" if still_deciding else "inconclusive",
                  numbers.p_value(effect["p_holm"]), effect["verdict"]])
    # the step-down rule and the adjusted p-value agree
    assert still_deciding == (effect["p_holm"] < ALPHA)
display(Markdown(markdown(["factor", "p", "compared with", "step", "p_Holm", "verdict"], steps)))

# %%
titles = {"final": "final test score", "best": "checkpoint test score", "collapse": "collapse rate"}
figures.effects_plot(summary["effects"], titles=titles, out=figures_dir / "gap-effects")

# %%
display(Markdown(narration.gap_decided_sentence(summary["effects"], summary["power"]["final"])))

# %% [markdown]
# ## Interactions (exploratory)
#
# Each two-factor alias chain's contrast on the final score with its bootstrap interval;
# not tested, and a chain's estimate is the sum of its aliased interactions.

# %%
display(Markdown(notebook_tables.interactions_table(summary["interactions"])))
display(Markdown(narration.interaction_sentence(summary["interactions"])))

# %% [markdown]
# ## Does double Q lower the overestimate? (exploratory)
#
# Notebook 04 found the networks' values above what their greedy policies earn, and double Q is
# meant to remove the upward part of that error. The factorial can look: for each run, the gap
# between the two at its last evaluation (each a mean over the validation states), split by double
# Q's level. Each level holds half the runs, in a balanced mix of the other factors. The interval
# is a bootstrap over the runs within each level. This is a reading of the runs, not one of the
# plan's tests, and double Q's effect on the *score* (above) is a different question.

# %%
from pendulum_dqn.analysis.statistics import bootstrap_ci

gaps = {True: [], False: []}  # by double Q's level: expected − earned, one per run
for group in factorial.groups:
    expected = factorial.stacked(group, "eval_greedy_value").mean(-1)[:, -1]  # (3,) last evaluation
    earned = factorial.eval_curve(group, discounted=True)[:, -1]  # (3,)
    gaps[factorial.runs[group][0].spec.config.double_q].extend(expected - earned)
with_double, without = np.array(gaps[True]), np.array(gaps[False])  # (24,) each
difference = bootstrap_ci(lambda a, b: a.mean(-1) - b.mean(-1), with_double, without)
display(Markdown(narration.double_q_gap_sentence(with_double, without, difference)))

# %% [markdown]
# ## Every cell
#
# Each run's final share of the optimum (dots) and the cell's mean with its 95% t-interval;
# three runs per cell are a description, not a test. A t-interval of three runs is wide, and it can
# reach past 100%, a share no policy can score: it shows how little three runs pin the mean down,
# not a range of scores. The course's cell is the first row, the others follow from the best mean
# to the worst, and the confirmation runs are the last row.

# %%
shares = {cell_label(cell["levels"], short=True): np.asarray(cell["final_values"]) / ceiling
          for cell in summary["cells"]}  # the course's cell first, as the design lists it
course, *others = shares.items()
shares = dict([course, *sorted(others, key=lambda item: -item[1].mean())])  # best mean first
shares["confirmation"] = confirmation.scores(CONFIRMATION_GROUP, "final") / ceiling
figures.share_of_optimum_plot(shares, target=summary["target_share"], row_height=0.17, width=5.5,
                              xlabel=figures.CELLS_XLABEL, out=figures_dir / "gap-cells")

# %%
collapsed_cells = [cell for cell in summary["cells"] if cell["collapse"]["count"]]
total = sum(cell["collapse"]["count"] for cell in collapsed_cells)
where = "; ".join(f"{cell['label']} ({cell['collapse']['count']} of {cell['collapse']['n']})"
                  for cell in collapsed_cells)
display(Markdown(f"{total} of {design['runs']} factorial runs collapse, in "
                 f"{len(collapsed_cells)} of {len(summary['cells'])} cells"
                 + (f": {where}." if where else ".")))

# %% [markdown]
# ## Confirmation
#
# The main effects on the final score predict a best cell (each factor at the level its
# effect favours, however small the effect: the plan's rule, which looks at the final score only).
# Its runs on fresh seeds are decided by the plan's test: the share of the optimum reaches 95%
# when its 95% t-interval lies above 0.95.
#
# This is still phase 1, and exploratory: the cell was chosen from this factorial's own runs.
# Phase 2 (06) tests the same claim on fresh seeds and fresh test states, against their own
# optimum, and its verdict may differ from the one below. The confirmatory verdict is 06's.

# %%
display(Markdown(narration.confirmation_sentences(summary)))

# %% [markdown]
# The confirmed cell's validation curve beside standard's (the same validation states): the verdict
# above reads the final weights only, and the curves show how soon each gets there.

# %%
import dataclasses

pair = dataclasses.replace(pilot, runs={"standard": pilot.runs["standard"],
                                        "confirmed cell": confirmation.runs[CONFIRMATION_GROUP]})
validation_optimum = float(optimal.eval_discounted_return.mean())
display(figures.ablation_plot(pair, optimum={"discounted": validation_optimum},
                              title="The confirmed cell against standard",
                              out=figures_dir / "confirmation-curves"))
# the first evaluation at which each group's median validation return reaches 80% of the optimum's
threshold = 0.8 * validation_optimum
reached = {}
for group in pair.groups:
    median = np.median(pair.eval_curve(group, discounted=True), 0)  # (V,)
    above = np.flatnonzero(median >= threshold)
    reached[group] = (f"episode {pair.eval_episodes(group)[above[0]]}" if len(above)
                      else "no evaluation")
display(Markdown(f"The median validation return first reaches 80% of the optimum's return, "
                 f"{numbers.plain(threshold)}, at {reached['confirmed cell']} for the confirmed "
                 f"cell and at {reached['standard']} for standard."))

# %% [markdown]
# That verdict is phase 1's: a share of the optimal controller's return, on phase 1's test states.
# The best any policy can do over the same 100-step episodes is a little higher: the controller
# plays a policy for an endless episode, while backward induction over the 100 steps on the known
# model finds the best policy for one that stops (notebook 06 computes it, on its grids). It is the
# denominator phase 2 uses. The same runs, against it:

# %%
from pendulum_dqn.analysis import phase2_plan
from pendulum_dqn.analysis.statistics import t_interval

# (n,) the same runs
shares = confirmation.scores(CONFIRMATION_GROUP, "final") / phase2_plan.PILOT_OPTIMUM
display(Markdown(narration.stricter_share_sentence(shares, t_interval(shares))))

# %% [markdown]
# ## Exercises
#
# Work each out from the tables above first; the collapsed cell below computes the answers from the
# runs (click its bar to open it).
#
# 1. **An effect by hand.** A main effect is the mean final score of the 24 runs at a factor's "+"
#    level minus that of the 24 at its "−" level. Compute the Huber loss's effect from the cells'
#    final scores (`summary["cells"]`, each with its `levels` and `final_values`), and check it
#    against the effects table.
# 2. **Aliasing.** The design sets its fifth and sixth factors from the first four (E = ABC,
#    F = BCD). Which three-factor interactions is the Huber loss's main effect (A) aliased with, and
#    why can the design not tell the two-factor interactions AB and CE apart?
# 3. **Why Holm can overrule an interval.** An effect whose unadjusted interval excludes 0 can still
#    be inconclusive. With six tests in a family at α = 0.025, what is the smallest p-value Holm's
#    procedure lets through, and which effects on the final score fall between that and α?

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.analysis import exercises

letters = [factor["letter"] for factor in design["factors"]]
# the loss factor's column in the design
huber = next(i for i, factor in enumerate(design["factors"]) if factor["field"] == "loss")
at_level = {level: np.concatenate([cell["final_values"] for cell in summary["cells"]  # (24,) each
                                   if cell["levels"][huber] == level]) for level in (-1, 1)}
final_effects = [effect for effect in summary["effects"] if effect["score"] == "final"]
huber_effect = next(effect for effect in final_effects if effect["factor"] == "huber")
# α alone, not Holm
between = [e["label"] for e in final_effects if e["p"] < ALPHA and e["p_holm"] >= ALPHA]
chain = next(chain for chain in design["aliases"]["two_factor_chains"] if "AB" in chain)
display(Markdown(exercises.numbered([
    exercises.effect_by_hand_answer(at_level[1], at_level[-1], huber_effect["estimate"]),
    exercises.aliases_answer(letters[huber], design["aliases"]["main"][letters[huber]],
                             design["defining_relation"], ("AB", "CE"), chain,
                             len(design["cells"])),
    exercises.holm_answer(len(final_effects), ALPHA, between)])))

# %% [markdown]
# ## Outputs for the report
#
# Plumbing, collapsed: gap.json and the gap study's LaTeX files, written by
# `pipeline/report_inputs.py`.

# %% tags=["plumbing"] jupyter={"source_hidden": true, "outputs_hidden": true}
report_inputs.write_gap_inputs(results_dir, summary)

# %% [markdown]
# ## What to take away
#
# - A fractional factorial estimates every main effect from all of its runs, at the price of
#   aliasing interactions with each other.
# - Holm's procedure keeps the chance of any false verdict in a family at α, so a test decided
#   alone can be inconclusive among six.
# - At low design power an inconclusive verdict says that the design could not tell, not that the
#   factor does nothing. A finding chosen after seeing the runs needs fresh seeds (06).

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.confirmation_sentences, narration.design_sentence, narration.double_q_gap_sentence,
    narration.gap_decided_sentence, narration.interaction_sentence,
    narration.stricter_share_sentence)))
