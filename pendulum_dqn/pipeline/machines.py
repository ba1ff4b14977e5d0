"""The full builds of phase 1 compared across CPUs, which the report quotes as such.

Kept apart from the kernel's golden digests (``training/native/golden.py``), which key the run
cache: a record of past comparisons must not change any run's key.
"""

CROSS_MACHINE_BUILDS = (
    ("an AMD EPYC with AVX2 only (8-float vectors)", "the reference, whose summary.json numbers the README printed"),
    ("an AMD EPYC Zen 4 with AVX-512 (16-float vectors, gcc 12.2) at f8f2b5e", "the same summary.json numbers"),
    ("an AMD EPYC Zen 5 with AVX-512 (16-float vectors, gcc 12.2) at 0acbd20 and at 4d15c42",
     "every array of f8f2b5e's 156 phase-1 run files (3,744) bit for bit"),
)
"""Full builds of phase 1 on different CPUs, as each was compared with the others at the time:
(the machine and commit, what it gave). A record of comparisons made by hand, which the report
quotes as such; every build is tested against the kernel's golden digests
(``training.native.golden``) on its own CPU."""
