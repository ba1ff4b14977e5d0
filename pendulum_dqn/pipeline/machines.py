"""Records of builds compared by hand, which the report quotes as such: phase 1's full builds across
CPUs, and phase 2's trainings.

Kept apart from the kernel's golden digests (``training/native/golden.py``), which key the run
cache: a record of past comparisons must not change any run's key.
"""

CROSS_MACHINE_BUILDS = (
    ("an AMD EPYC with AVX2 only (8-float vectors)", "the reference, whose summary.json numbers the README printed"),
    ("an AMD EPYC Zen 4 with AVX-512 (16-float vectors, gcc 12.2) at f8f2b5e", "the same summary.json numbers"),
    ("an AMD EPYC Zen 5 with AVX-512 (16-float vectors, gcc 12.2) at 0acbd20 and at 4d15c42",
     "every array of f8f2b5e's 156 phase-1 run files (3,744) bit for bit"),
    ("an AMD EPYC Zen 3 (family 25, model 1) with AVX2 only (8-float vectors, gcc 12.2), both phases trained "
     "afresh at 939a48e", "every number of the results page (docs/results.md) as the Zen 5 build gave it"),
)
"""Full builds on different CPUs, as each was compared with the others at the time:
(the machine and commit, what it gave). A record of comparisons made by hand, which the report
quotes as such; every build is tested against the kernel's golden digests
(``training.native.golden``) on its own CPU."""

PHASE2_TRAININGS = (
    ("63fa032", "the first: all 159 phase-2 runs, after the plan had landed"),
    ("125b689", "all 159 again, when the run cache's key changed (the kernel's Python split into build, "
                "bindings and contract) and so every run missed it; every array of the 159 run files, and of "
                "phase 1's 156, equal to 63fa032's bit for bit, on the same AMD EPYC Zen 5"),
)
"""Every commit that trained phase 2's runs, in order, and what it trained: the first is the one the
plan's order rests on; a build's own manifests record only the commit of its last training."""
