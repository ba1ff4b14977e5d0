"""No phase-2 run is trained unless the plan it tests is the committed, recorded one.

Before any phase-2 run (``analysis.phase2_plan.is_phase2``: a seed of phase 2's, or its test
states) is trained, :func:`plan_provenance` checks that the plan hashes to the last digest
recorded beside it (``phase2_plan.sha256``), that git holds the checkout unchanged, and that the
training code gives the plan's probe runs the bits it recorded, and returns what the run's
manifest entry records: the digest, the plan's commit and the commit the run was trained at.
Whatever is wrong, nothing is trained: the error says what to do.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from ..analysis import phase2_plan
from .errors import PipelineError


def _git(arguments: list[str], folder: Path) -> str:
    return subprocess.run(["git", *arguments], cwd=folder, capture_output=True, text=True, check=True).stdout.strip()


def plan_provenance(plan=phase2_plan) -> dict:
    """{plan_digest, plan_commit, trained_at_commit, tree_clean} for a phase-2 run about to be
    trained (``tree_clean`` is always true: a checkout with uncommitted changes trains none); a
    PipelineError, before anything is trained, when the plan's digest is not the last recorded
    one, when its sources are not committed as they are, when anything else tracked has
    uncommitted changes, when the training code gives the probe runs other bits, or outside a git
    checkout.

    ``plan`` is the plan module (a test passes a stand-in)."""
    recorded = plan.recorded_digests()
    current = plan.digest()
    sources = plan.source_paths()
    if not recorded or current != recorded[-1]:
        raise PipelineError(
            f"refusing to train phase-2 runs: the plan's sources ({', '.join(s.name for s in sources)}) hash to "
            f"{current[:12]}, but the last digest recorded in {plan.DIGESTS.name} is "
            f"{recorded[-1][:12] if recorded else 'none'}. A change to the plan after it has landed needs a new line "
            "there and a deviation with its reason (phase2_plan.DEVIATIONS).")
    folder = sources[0].parent
    try:
        changed = _git(["status", "--porcelain", "--", *map(str, sources), str(plan.DIGESTS)], folder)
        plan_commit = _git(["log", "-1", "--format=%H", "--", *map(str, sources)], folder)
        head = _git(["rev-parse", "HEAD"], folder)
        tree_clean = not _git(["status", "--porcelain", "--untracked-files=no"], folder)
    except (OSError, subprocess.CalledProcessError) as reason:
        raise PipelineError(f"refusing to train phase-2 runs outside a git checkout: each records the commit it was "
                            f"trained at ({reason})") from reason
    if changed or not plan_commit:
        raise PipelineError("refusing to train phase-2 runs: the plan's sources or its digests have uncommitted "
                            f"changes ({changed or 'not committed'}); commit them, alone, first")
    if not tree_clean:
        raise PipelineError("refusing to train phase-2 runs with uncommitted changes in the checkout: each records the "
                            "commit it was trained at, which must be the code that trained it")
    probe = training_probe(plan)
    if probe != plan.PROBE_DIGEST:
        raise PipelineError(f"refusing to train phase-2 runs: the training code gives the plan's probe runs other bits "
                            f"({probe[:12]}, the plan recorded {plan.PROBE_DIGEST[:12]}); a change to what training "
                            "computes after the plan is a deviation")
    return {"plan_digest": current, "plan_commit": plan_commit, "trained_at_commit": head, "tree_clean": tree_clean}


def training_probe(plan=phase2_plan) -> str:
    """The digest of the plan's probe runs (``PROBE_SPECS``, each a short run of its own, not phase 2's)
    as this checkout's training code trains them on the CPU kernel."""
    from ..training.trainer import train

    return plan.probe_digest([result for spec in plan.PROBE_SPECS for result in train([spec], engine="native")])
