"""Phase 2's results, as summary.json's ``phase2``: its plan and provenance, every planned test
decided (``analysis.phase2_analysis``, the code the plan's digest fixed), the share of the gap
closed, the course's likely readout of "roughly 13", the seeds, and the design's power from phase 1.

``planned`` is false for the smoke build's stand-in (the plan's arms on seeds that are not phase
2's, at a tiny size): the same code then runs without the check that the runs are the plan's.
"""

from __future__ import annotations

import dataclasses
import subprocess
from pathlib import Path

import numpy as np

from ..analysis import phase2_plan as plan
from ..analysis.phase2_analysis import decide_phase2, gap_closed
from ..analysis.phase2_design import design_power
from ..analysis.verdicts import Exceeds, decide
from ..storage.study import Study
from .summary import hardware


def commit_subject(commit: str, folder: Path = Path(__file__).parent) -> str | None:
    """The first line of ``commit``'s message, from git; None outside a checkout that has it."""
    try:
        return subprocess.run(["git", "log", "-1", "--format=%s", commit], cwd=folder, capture_output=True,
                              text=True, check=True).stdout.strip() or None
    except (OSError, subprocess.CalledProcessError):
        return None


def provenance(study: Study) -> dict:
    """What the runs' manifest entries record of the plan (pipeline.phase2_guard): the plan's digests
    and commits, and the commits the runs were trained at, each with its run count."""
    records = [entry.get("phase2", {}) for entry in study.manifest.get("runs", [])]

    def counts(key):
        found: dict[str, int] = {}
        for record in records:
            if record.get(key):
                found[record[key]] = found.get(record[key], 0) + 1
        return found

    plan_commits = counts("plan_commit")
    return {"plan_digests": counts("plan_digest"), "plan_commits": plan_commits,
            "trained_at_commits": counts("trained_at_commit"),
            "plan_commit_subjects": {commit: commit_subject(commit) for commit in plan_commits},
            "runs_without_provenance": sum(1 for record in records if not record)}


def smoothed_best(returns: np.ndarray, window: int) -> np.ndarray:
    """Each run's best moving average of ``window`` consecutive training episodes: returns (S, E) → (S,)."""
    sums = np.cumsum(np.pad(returns, ((0, 0), (1, 0))), axis=1)
    return ((sums[:, window:] - sums[:, :-window]) / window).max(axis=1)


def course_readout(study: Study, threshold: float = 12.5) -> dict:
    """The plan's COURSE_READOUT_WINDOWS: where "roughly 13" most likely came from. Per arm and window,
    the median over seeds of each run's best smoothed training curve (discounted returns), and how
    many runs reach ``threshold`` (which rounds to 13). A description, not a test."""
    readout = {}
    for group in study.groups:
        returns = study.stacked(group, "train_discounted_return")  # (S, E)
        readout[group] = {str(window): {"median": float(np.median(best := smoothed_best(returns, window))),
                                        "reaching": int((best >= threshold).sum()), "runs": len(best)}
                          for window in plan.COURSE_READOUT_WINDOWS if window <= returns.shape[1]}
    return {"threshold": threshold, "arms": readout}


def phase1_share_test(confirmation: Study) -> dict:
    """Phase 1's confirmation runs decided by phase 2's share test, against the same optimum of phase 1's
    own test states (the plan's PILOT_OPTIMUM, taken as exact): the unadjusted entry (verdicts.decide)."""
    share = plan.TARGET_SHARE * plan.PILOT_OPTIMUM
    values = np.concatenate([confirmation.scores(group, "final") for group in confirmation.groups])
    return decide(Exceeds(above=share, below=share), values, confidence=1 - 2 * plan.ALPHA)


def per_seed(study: Study) -> dict:
    """Every planned test's per-seed values, and every arm's final and checkpoint scores by seed, so
    that each interval and bootstrap of phase 2 can be computed again from summary.json."""
    return {"tests": {test.id: np.asarray(test.values(study), dtype=float).tolist() for test in plan.TESTS},
            "scores": {group: {"seeds": study.seeds(group), "final": study.scores(group, "final").tolist(),
                               "checkpoint": study.scores(group, "best").tolist()} for group in study.groups}}


def phase2_summary(study: Study, *, planned: bool, ablation: Study, factorial: Study, confirmation: Study) -> dict:
    """summary.json's ``phase2``.

    Args:
        study: phase 2's runs (build/phase2/).
        planned: whether they must be exactly the plan's (the full build) or are a smoke stand-in.
        ablation, factorial, confirmation: phase 1's studies, the pilot of the design's power.
    """
    return {"planned": planned, "plan_digest_recorded": plan.recorded_digests()[-1], "provenance": provenance(study),
            "alpha": plan.ALPHA, "margin": plan.MARGIN, "target_power": plan.TARGET_POWER,
            "seeds": {group: len(study.seeds(group)) for group in study.groups},
            "first_seed": plan.FIRST_SEED, "test_seed": study.runs[study.groups[0]][0].spec.config.test_seed,
            "tests": decide_phase2(study, check=planned), "gap_closed": gap_closed(study),
            "collapse_noise": plan.COLLAPSE_NOISE, "deviations": [dataclasses.asdict(d) for d in plan.DEVIATIONS],
            "course_readout": course_readout(study), "hardware": hardware(study.manifest),
            "training_wall_time_s": study.manifest.get("wall_time_s"),
            "power": design_power(ablation, factorial, confirmation), "per_seed": per_seed(study),
            "phase1_share_test": phase1_share_test(confirmation), "pilot_optimum": plan.PILOT_OPTIMUM}
