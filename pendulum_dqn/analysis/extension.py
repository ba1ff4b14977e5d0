"""The extension (exploratory, declared after the data; ``reproduce --extend``): do collapsed runs
come back, and does the higher learning rate raise the asymptote or only speed learning?

Its runs train for twice the study's episodes (``analysis.plan.EXTENSION_FACTOR``). Nothing in a
run's schedules depends on its total length, so the first half of an extended run is the study's
run of the same seed, bit for bit (checked here for every continued run); the second half is
its continuation, with its replay buffer and optimizer state as they were, which no saved file
needs to hold. A continued run *comes back* when its final test score after the second half lies
within Δ of the checkpoint score it had reached in the first: the collapse rule of
``analysis.collapse`` asked again at the end of the longer run.
"""

from __future__ import annotations

import numpy as np

from ..storage.study import Study
from .ablation import group_collapse
from .plan import COLLAPSE_MARGIN, CONTINUED_COLLAPSED
from .statistics import summarize

LONG_CELLS = {"long-course": "the course's cell", "long-confirmed": "the confirmed cell"}
"""The extension's two long-run groups and their names in the report."""


def continuation(study: Study, extension: Study) -> list[dict]:
    """Each continued run beside its first half in ``study``: [{variant, seed, collapsed (at the
    end of the first half), best_before, final_before, final_after, recovered}], ``recovered``
    meaning final_after ≥ best_before − Δ (for a run that had not collapsed: it kept its policy).
    A ValueError when a run's first half is not its study run's, bit for bit."""
    rows = []
    for variant in CONTINUED_COLLAPSED:
        if variant not in extension.groups:
            continue
        first = {run.spec.seed: run for run in study.runs[variant]}
        flags = dict(zip(study.seeds(variant), group_collapse(study, variant)["collapsed"]))
        for run in extension.runs[variant]:
            before = first[run.spec.seed]
            half = len(before.train_return)
            if not np.array_equal(run.train_return[:half], before.train_return):
                raise ValueError(f"{variant} seed {run.spec.seed}: the extended run's first {half} episodes are not "
                                 "the study's run; a schedule depends on the number of episodes")
            best_before = float(before.test_discounted_return[1].mean())
            final_after = float(run.test_discounted_return[0].mean())
            rows.append({"variant": variant, "seed": run.spec.seed, "collapsed": bool(flags[run.spec.seed]),
                         "best_before": best_before, "final_before": float(before.test_discounted_return[0].mean()),
                         "final_after": final_after, "recovered": final_after >= best_before - COLLAPSE_MARGIN})
    return rows


def long_runs(extension: Study) -> dict[str, dict]:
    """Per long-run group: its seeds, episodes, the validation curve's median and quartiles over
    seeds (V,), the mean validation score over the first and the second half's last tenth, and
    the final and checkpoint test scores' summaries."""
    result = {}
    for name in LONG_CELLS:
        if name not in extension.groups:
            continue
        curves, episodes = extension.eval_curve(name, discounted=True), extension.eval_episodes(name)
        half = episodes.max() / 2
        tenth = 0.1 * half
        at_half = curves[:, (episodes > half - tenth) & (episodes <= half)].mean(1)  # (S,) end of the first half
        at_end = curves[:, episodes > episodes.max() - tenth].mean(1)
        low, median, high = np.quantile(curves, [0.25, 0.5, 0.75], axis=0)
        result[name] = {"seeds": extension.seeds(name), "episodes": episodes.tolist(),
                        "median": median.tolist(), "quartiles": [low.tolist(), high.tolist()],
                        "first_half_end": summarize(at_half).to_dict(), "second_half_end": summarize(at_end).to_dict(),
                        "gain": summarize(at_end - at_half).to_dict(),
                        "final": summarize(extension.scores(name, "final")).to_dict(),
                        "best": summarize(extension.scores(name, "best")).to_dict()}
    return result
