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
# # 7 · Beyond the course: what closes the gap to the optimum
#
# The course's DQN (squared TD loss, AdamW, no gradient clipping) ends some way below the
# optimal controller. Stable-Baselines3's DQN, with the same network, γ, buffer, minibatch,
# target period and exploration, differs in three choices: the Huber loss, Adam without
# weight decay, and gradient clipping at norm 10. Double DQN (van Hasselt et al. 2016) is the
# fourth candidate. Each arm below is the standard variant with one of them, then with all
# four, then with all four, a learning rate of 3e-4 and a buffer of the whole run ("tuned";
# `pendulum_dqn/agent/gap.py` says how a pilot chose it).
#
# Every arm is trained on the same seeds, the last seeds of the ablation, which no pilot
# or sweep looked at; seed k of an arm shares its initial weights and random streams with
# seed k of standard, so gains are paired differences. Scores follow the ablation's
# protocol: the final weights and the checkpoint chosen on the validation curve, each
# scored on the held-out test states; the share of the optimum divides by the optimal
# controller's return on those same states. The two verdicts (`pendulum_dqn/analysis/gap.py`)
# were written before the study was run.

# %% tags=["parameters"]
study_dir = "../build/runs"
gap_dir = "../build/gap"
baselines_dir = "../build/baselines"
figures_dir = "../build/figures"
results_dir = "../build/results"

# %%
from pathlib import Path

from IPython.display import Markdown, display

from pendulum_dqn.agent.gap import ARMS, LABELS, arm_variant
from pendulum_dqn.analysis import figures
from pendulum_dqn.analysis.gap import gap_summary
from pendulum_dqn.baselines.results import load_optimal
from pendulum_dqn.pipeline import gap_report, report
from pendulum_dqn.storage.atomic import write_text_atomically
from pendulum_dqn.storage.study import Study

figures_dir, results_dir = Path(figures_dir), Path(results_dir)
figures_dir.mkdir(parents=True, exist_ok=True)
results_dir.mkdir(parents=True, exist_ok=True)
gap = Study.load(gap_dir)
seeds = set(gap.seeds(arm_variant("+all")))
# the standard arm is the ablation's standard variant, on the gap study's seeds
standard = [run for run in Study.load(study_dir, variants=("standard",)).runs["standard"] if run.spec.seed in seeds]
study = Study.from_results(standard + [run for runs in gap.runs.values() for run in runs])
optimal = load_optimal(Path(baselines_dir) / "optimal.npz")
ceiling = float(optimal.test_discounted_return.mean())
summary = report.finite(gap_summary(study, ceiling))  # JSON has no inf: an unreachable power is None
print(f"{len(seeds)} seeds per arm ({min(seeds)} to {max(seeds)}); optimum on the test states: {ceiling:.2f}")

# %% [markdown]
# ## Each arm's score and share of the optimum
#
# Mean over seeds with the 95% t-interval. *Gain* is the paired difference arm − standard
# of final test scores; *improves* holds when its interval lies above 0 and does not hold
# when it lies below. *P(arm > std)* is the probability of improvement with its bootstrap
# interval. The last column holds when the interval of the share lies above 95%.

# %%
rows = ["| arm | final | share of optimum | checkpoint's share | gain over standard | improves | P(arm > std) "
        "| ≥ 95% |", "|---|---|---|---|---|---|---|---|"]
for entry in summary["arms"].values():
    share, best = entry["final_share"], entry["best_share"]
    cells = [entry["label"], f"{entry['final']['mean']:.2f} [{entry['final']['ci95'][0]:.2f}, "
                             f"{entry['final']['ci95'][1]:.2f}]",
             f"{100 * share['mean']:.1f}% [{100 * share['ci95'][0]:.1f}, {100 * share['ci95'][1]:.1f}]",
             f"{100 * best['mean']:.1f}% [{100 * best['ci95'][0]:.1f}, {100 * best['ci95'][1]:.1f}]"]
    if "improves" in entry:
        gain, probability = entry["improves"], entry["probability_of_improvement"]
        cells += [f"{gain['measured']:+.2f} [{gain['ci95'][0]:+.2f}, {gain['ci95'][1]:+.2f}]",
                  f"**{gain['verdict']}**", f"{probability['value']:.2f} [{probability['ci95'][0]:.2f}, "
                                            f"{probability['ci95'][1]:.2f}]"]
    else:
        cells += ["–", "–", "–"]
    cells.append(f"**{entry['reaches_target']['verdict']}**")
    rows.append("| " + " | ".join(cells) + " |")
display(Markdown("\n".join(rows)))

# %%
variants = {arm: arm_variant(arm) for arm in ARMS}
figures.share_of_optimum_plot({arm: study.scores(variant, "final") / ceiling for arm, variant in variants.items()},
                              target=summary["target_share"], labels=LABELS,
                              colours={arm: figures.VARIANT_COLOURS[variant] for arm, variant in variants.items()},
                              xlabel="final share of the optimum (test states)",
                              out=figures_dir / "gap-share")

# %% [markdown]
# ## Learning curves
#
# The greedy return on the validation states during training, every arm on one set of axes;
# the dashed line is the optimal controller on the same validation states.

# %%
figures.ablation_plot(study, title="Gap study", labels={variant: LABELS[arm] for arm, variant in variants.items()},
                      optimum={"discounted": optimal.eval_discounted_return.mean(),
                               "undiscounted": optimal.eval_return.mean()},
                      out=figures_dir / "gap-evaluation")

# %% [markdown]
# ## Outputs for the report

# %%
report.write_summary(results_dir / "gap.json", summary)
write_text_atomically(results_dir / "gap-macros.tex", gap_report.gap_macros(summary))
write_text_atomically(results_dir / "gap-table.tex", gap_report.gap_table_latex(summary))
sorted(path.name for path in results_dir.glob("gap*"))
