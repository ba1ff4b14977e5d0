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
# # 6 · Phase 2: the confirmatory study
#
# **Why a second phase.** Phase 1 (the ablation of notebook 04, the gap study of 05) chose what to
# measure after seeing its runs. With that freedom a study can find effects that chance alone made,
# so phase 1's findings are hypotheses, not results. Phase 2 tests them the way a pilot study is
# followed up: every test is written down first, and then decided on fresh seeds (from 4000) and
# fresh test states (seed 1957) that no choice was tuned on. Phase 1's spread sets how many seeds
# each arm needs (power ≥ 0.8 at the effect each test names), so that a true effect of that size is
# likely to be detected. This notebook decides the tests and nothing else; notebook 07 then reports
# phase 1's own, exploratory tests beside these.
#
# **How the plan is held fixed.** Each test's score, margin or direction, α and family, and the code
# that decides it, are in `pendulum_dqn/analysis/phase2_plan.py` and `analysis/phase2_analysis.py`.
# The plan's SHA-256 was committed on its own (`analysis/phase2_plan.sha256`) before any phase-2 run
# existed, and no phase-2 run trains unless the plan is that one (`pipeline/phase2_guard.py`).
#
# **Two measures differ from phase 1's.** A run *collapses* here when the mean of its last 10
# evaluations lies more than Δ = 1 below its best mean of 10 successive evaluations: a fall that
# lasts (phase 1 compared the final weights with the checkpoint, which counted a dip at the last
# evaluation). And every share divides by one optimum, the 100-step optimal return of phase 2's
# own test states, which the next section computes.
#
# **What to expect**: the table below gives phase 1's estimate of each test's measure, the pilot
# the design was powered on, before any verdict. Phase 2 can overturn any of them.
#
# **If you are here for DQN.** Read the claims and verdicts of "The verdicts", then "The gap
# closed" and the section on where "roughly 13" may have come from. The yardstick and "How often a
# verdict replicates" are about how the study measures and how far its verdicts can be trusted.

# %% tags=["parameters"]
phase2_dir = "../build/phase2"
study_dir = "../build/runs"
gap_dir = "../build/gap"
confirmation_dir = "../build/confirmation"
baselines_dir = "../build/baselines"
results_dir = "../build/results"
figures_dir = "../build/figures"
replication_sizes = [5, 10, 15, 25]  # seeds per draw (phase2_plan.REPLICATION_SIZES)
replication_draws = 1000  # pairs of draws per size (phase2_plan.REPLICATION_DRAWS)
# 0: the plan's runs; more: the smoke build's stand-in on that many seeds of its own
phase2_seeds = 0

# %%
from pathlib import Path

from IPython.display import Markdown, display

from pendulum_dqn.analysis import exercises, figures, narration, numbers, phase2_plan
from pendulum_dqn.analysis.replication import replication
from pendulum_dqn.pipeline import notebook_tables, results_page
from pendulum_dqn.pipeline.notebooks import output_folder
from pendulum_dqn.pipeline.phase2_report import phase2_summary
from pendulum_dqn.pipeline.summary import finite, write_summary
from pendulum_dqn.storage.study import Study

# %%
# phase 2's runs, decided by its plan, beside phase 1's
results_dir, figures_dir = output_folder(results_dir), output_folder(figures_dir)
phase2, phase1 = Study.load(phase2_dir), Study.load(study_dir)
planned = phase2_seeds == 0
summary = phase2_summary(phase2, planned=planned, ablation=phase1, factorial=Study.load(gap_dir),
                         confirmation=Study.load(confirmation_dir))
record = summary["provenance"]
which = ("These are phase 2's planned runs." if planned else
         "**A smoke build**: the plan's arms on seeds that are not phase 2's, at a tiny size. "
         "Nothing here is a verdict of the study.")
seeds = ", ".join(f"{arm} {n}" for arm, n in summary["seeds"].items())
plan_commits = ", ".join(commit[:9] for commit in record["plan_commits"]) or "no recorded commit"
trained_at = ", ".join(f"{commit[:9]} ({n} runs)"
                       for commit, n in record["trained_at_commits"].items())
display(Markdown(f"{which}\n\nSeeds per arm: {seeds}. Plan committed at {plan_commits}; runs "
                 f"trained at {trained_at or '—'}."))

# %% [markdown]
# ## The yardstick: the 100-step optimum
#
# Phase 1 divided its scores by the optimal controller's return (notebook 03): value iteration's
# policy for an endless episode, played for 100 steps. That is a good policy, not the best one for
# an episode that stops at step 100. Phase 2 divides by the best: $V^*_{100}(s)$, the most any
# policy can earn in 100 steps from each test state, found by backward induction over the steps on
# the known model. It is computed on a series of grids, each halving the last's spacings (the table
# lists them), and extrapolated (Richardson) to the limit of endless refinement. The plan holds the
# number it computed before any phase-2 run; the build computes it again below. Expect the
# controller to fall a little short of it: it plays for an endless episode, and is optimal only up
# to its grid.

# %%
from pendulum_dqn.baselines.finite_horizon import load_finite_horizon
from pendulum_dqn.baselines.results import load_optimal

horizon = load_finite_horizon(Path(baselines_dir) / "finite-horizon.npz")  # phase 2's test states
display(Markdown(notebook_tables.finite_horizon_table(horizon)))
controller = float(load_optimal(Path(baselines_dir) / "optimal.npz").test_discounted_return.mean())
display(Markdown(narration.optimum_sentence(horizon, controller, planned=planned)))

# %% [markdown]
# Phase 2's measures beside phase 1's, each defined once:

# %%
display(Markdown(notebook_tables.words_table("phase 2")))

# %% [markdown]
# A rule with two thresholds decides "holds" only when the interval lies above the first and "does
# not hold" only when it lies below the second; between them it is inconclusive. For the share of
# the optimum the two differ because the optimum is known only within a range: "holds" asks for
# 95% of its upper end (the extrapolated optimum plus its error bound), "does not hold" for 95% of
# its lower end (the return of a feasible policy, which no optimum can be below).

# %%
display(Markdown(notebook_tables.pilot_table(summary["tests"], summary["power"])))
# the gap study's two estimates pool runs that 05 reads apart, so they differ a little from 05's
pilots = [f"- *{test.claim}*: {narration.readable(test.pilot)}." for test in phase2_plan.TESTS
          if test.family == "gap"]
display(Markdown("The runs behind the gap study's two estimates, as the plan names them (notebook "
                 "05 reads the confirmation's runs alone, so its numbers differ a little):\n\n"
                 + "\n".join(pilots)))

# %% [markdown]
# ## The verdicts
#
# Each row is one planned test. The interval is the 95% t-interval of the per-seed values
# (α = 0.025 on each side), and the rule, fixed in the plan, says which intervals decide: a level
# "roughly x" holds when the interval lies inside x ± δ and does not hold when it lies outside; a
# difference holds when the interval lies above its threshold. "Unadjusted" is the rule's verdict
# on the interval alone. The verdict is Holm's: within each family the tests' p-values are
# adjusted for the number of tests, so that the chance of any false verdict in the family stays
# at α; a test whose interval decides but whose adjusted p-value is above α is inconclusive.

# %%
display(Markdown(notebook_tables.verdict_table(summary["tests"])))
display(Markdown(narration.adjusted_verdicts_sentence(summary["tests"], phase2_plan.ALPHA)))
erratic = next(test for test in summary["tests"] if test["id"] == "TargetErraticEarly")
pilot = next(entry for entry in summary["power"] if entry["id"] == "TargetErraticEarly")
display(Markdown(narration.erratic_measures_sentence(phase1, pilot["pilot_estimate"],
                                                     erratic["measured"])))

# %% [markdown]
# One row by hand: the first, "standard's final score is roughly 13". Its per-seed values, their
# mean and 95% t-interval (mean ± t₀.₉₇₅ · s/√n), and the plan's rule read on that interval. This is
# the unadjusted verdict; Holm's adjustment then asks the same of a smaller α.

# %%
import numpy as np
from scipy import stats

test = phase2_plan.TESTS[0]  # the table's first row
decided = next(row for row in summary["tests"] if row["id"] == test.id)
values = test.values(phase2)  # (S,) each seed's final score on phase 2's test states
half_width = stats.t.ppf(0.975, len(values) - 1) * values.std(ddof=1) / np.sqrt(len(values))
low, high = values.mean() - half_width, values.mean() + half_width
by_hand = test.rule.verdict(low, high)
assert np.isclose(values.mean(), decided["measured"]) and by_hand == decided["verdict_unadjusted"]
rule = narration.readable(decided["test"])  # the plan's words
display(Markdown(f"{len(values)} seeds: mean {numbers.plain(values.mean())}, 95% t-interval "
                 f"{numbers.interval((low, high))}. The rule, {rule}, reads it as **{by_hand}**, "
                 "the table's unadjusted verdict."))

# %% [markdown]
# Every arm's final scores: each dot a seed, the bar its mean with the 95% t-interval, the shaded
# band the course's level ± δ where it states one, and the optimum of these test states (dashed)
# with 95% of it (dotted).

# %%
course_levels = {test.arms[0]: test.rule.target for test in phase2_plan.TESTS  # "roughly x"
                 if test.family == "course" and len(test.arms) == 1}
final_scores = {arm: phase2.scores(arm, "final") for arm in phase2.groups}  # (S,) each
figures.levels_plot(final_scores, claimed=course_levels, margin=summary["margin"],
                    optimum=phase2_plan.OPTIMUM, target_share=phase2_plan.TARGET_SHARE,
                    out=figures_dir / "phase2-levels")

# %% [markdown]
# ## The gap closed
#
# The share of the course cell's gap to the optimum that the confirmed cell closes, on the seeds
# the two share, with a paired bootstrap interval.

# %%
closed = summary["gap_closed"]
low, high = closed["ci95"]
display(Markdown(f"The confirmed cell closes {numbers.percent(closed['estimate'])}% of the course "
                 f"cell's gap (95% interval {numbers.percent(low)}% to {numbers.percent(high)}%, "
                 f"{closed['seeds']} seeds)."))

# %% [markdown]
# ## Where "roughly 13" may have come from
#
# The course reports standard DQN at "roughly 13" without saying how it measured it. A course
# report's figure would most likely show one run's training curve, smoothed, at its best. So for
# each run, this takes the highest moving average over training of its training episodes'
# discounted returns, over 10 and over 100 episodes, and counts the runs that reach 12.5 (which
# rounds to 13). This is a description, not a test. Expect it to lie above the optimum: it is
# the best of about a thousand overlapping windows of noisy ε-greedy episodes, each from its own
# random start, while the optimum is a mean over fixed test states; a maximum of noisy values
# exceeds their mean.

# %%
readout = summary["course_readout"]
display(Markdown(notebook_tables.readout_table(readout)))

# %% [markdown]
# ## How often a verdict replicates
#
# This is a study of the protocol, not a test. The pool holds the four variants' runs on the seeds
# they all share in each phase (phase 1's and phase 2's, each on its own test states). For each
# size, two disjoint sets of pool seeds are drawn many times. Each set is decided as a study of
# its own, under each of eight protocols:
# - the mean with its t-interval, or the IQM (interquartile mean: the mean of the middle half of
#   the seeds' scores, which a few collapsed runs move less) with its bootstrap interval;
# - the final or the checkpoint score;
# - Holm over the course's claims, or none.
#
# How often do the two sets agree? An interval covers only the draws' Monte-Carlo error: every
# draw comes from the same pool.
#
# How to read a panel. Where the dotted line (both decided) lies near 0, two draws "agree" mostly
# because both say *inconclusive*. Where one draw decides and the other does not, they disagree, so
# agreement can *fall* as the seeds grow and decisions begin, and climb again as the dotted line
# rises towards the solid one. Where the two lines meet near 1, the claim replicates; where the
# solid line stays high and the dotted one near 0, draws of that size leave the claim undecided.

# %%
replicated = replication(phase1, phase2, sizes=tuple(replication_sizes), draws=replication_draws)
skipped = replicated["skipped_sizes"]  # sizes too large for two disjoint draws from the pool
display(Markdown(f"{replicated['pool_seeds']} pool seeds; sizes {replicated['sizes']}"
                 + (f" (skipped, too few seeds for two disjoint draws: {skipped})"
                    if skipped else "") + f"; {replicated['draws']} pairs of draws each."))
# the plan's protocol alone
figures.replication_plot(replicated["rows"], protocols=("t/final/holm",))

# %% tags=["plumbing"] jupyter={"source_hidden": true, "outputs_hidden": true}
# the report's figure, with two protocols: written for the PDF, not shown here
report_figure = figures.replication_plot(replicated["rows"], out=figures_dir / "replication")

# %% [markdown]
# The figure draws the plan's protocol (the mean's t-interval on the final score, under Holm):
# solid, the two draws agree; dotted, both decide. The report's figure adds the IQM's on the same
# score; `results/replication.json` holds all eight, and the report's Table III gives phase 2's
# verdicts under each.

# %%
display(Markdown(results_page.replication_sentence(replicated)))

# %% [markdown]
# ## Exercises
#
# Each can be answered from this notebook's outputs; the collapsed cell below computes the answers
# (click its bar to open it).
#
# 1. **Seeds and width.** The gap-closed interval above comes from the confirmed cell's seeds. About
#    how much wider would it be with 5 seeds?
# 2. **A readout above the optimum.** The course's likely readout for standard is the best short
#    moving average of its training returns. Why can it lie above the optimum of the test states
#    without any policy beating the optimum?
# 3. **Adjusted, not decided.** Pick a verdict that reads "does not hold" unadjusted and
#    "inconclusive" after Holm. What would have had to be true of its p-value for the adjusted
#    verdict to be "does not hold"?

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
moved = [test for test in summary["tests"] if test["verdict_unadjusted"] != test["verdict"]]
widening = (closed["seeds"] / 5) ** 0.5  # an interval's width goes as 1/√n
display(Markdown(exercises.numbered([
    f"About √({closed['seeds']}/5) ≈ {numbers.plain(widening, 1)} times as wide, since an "
    "interval's width shrinks as 1/√n (a little more, since the t quantile and the bootstrap's "
    "own noise grow at small n).",
    narration.readout_answer(readout["arms"].get("standard", {}), phase2_plan.OPTIMUM),
    exercises.holm_moved_answer(moved[0] if moved else None, phase2_plan.ALPHA)])))

# %% [markdown]
# ## What to take away
#
# - A test written down before its data, and decided on fresh seeds and states, is confirmatory;
#   phase 1's findings were hypotheses for it.
# - A verdict is only as definite as its measure: the same course claim reads differently as
#   instability and as fluctuation.
# - The best of many noisy moving averages lies above their mean, which is one way a report can
#   quote a level that no policy reaches on average.

# %% [markdown]
# Plumbing, collapsed: phase2.json and replication.json, which notebook 07 reads.

# %% tags=["plumbing"] jupyter={"source_hidden": true, "outputs_hidden": true}
write_summary(results_dir / "phase2.json", finite(summary))
write_summary(results_dir / "replication.json", finite(replicated))

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.adjusted_verdicts_sentence, narration.erratic_measures_sentence,
    narration.optimum_sentence, narration.readout_answer, results_page.replication_sentence)))
