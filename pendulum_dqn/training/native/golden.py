"""The kernel's golden bits: what every build of native/dqn.c, and the trainer around it, must give on every CPU.

:data:`GOLDEN_KERNEL` holds the SHA-256 of short runs of the four variants and of one gap cell
(Huber, double Q, Adam, clipping; tests/test_cpu_targets.py's cases) as the kernel trains them
through tests/native/driver.c. They were recorded once; the same bytes come from every target
(x86-64-v2, v3 and native AVX-512 builds, gcc and clang, the 16- and 8-float code emulated,
aarch64 under QEMU), and the tests hold every build to them.

:data:`GOLDEN_RUNS` and :data:`GOLDEN_DIAGNOSTICS` hold the SHA-256 of the same five cases trained
through the whole trainer (draws, protocol, checkpoints, the ctypes bindings of native/bindings.py):
tests/test_cpu_targets.py's ``test_trained_runs_give_the_golden_bits``.

The run cache (pipeline/run_store.py) keys the kernel package (its C and its Python, native/*) by
these digests rather than by its source's bytes: a change that keeps them (a faster loop, a module
split in two, a comment) keeps every cached run, and a change that moves them must record new
ones, which retrains every run. The price: a change that moved only bits these short cases never
reach would keep stale runs, as it would for the C code.
"""

GOLDEN_KERNEL = {
    "standard": "4a36c29439def4146be6edfe087463b82649355b0213d092bc15f961a159a2f7",
    "no-target": "3b606a14d4c27bf1af9600950f810e4c98316099eb4d0d4db4727d8ac0919857",
    "no-replay": "d3fb55ad300df7e933f721136023a2d59de74e63d369e14d9ec8d47504411492",
    "no-replay-no-target": "d6688f63dbd0750d4e1564aee9ff6f9ef35a66fb5cd9ad52fe975dbc70a8b182",
    "gap-cell": "6add2b254f799a0a978b07bfc9efd566de98c3ed16f5df0ed3db04e101dfb98f",
}

GOLDEN_RUNS = {
    "standard": "c9f71db77db1e5951281c2c92eaee930a8522d39b00617be247d2f06f5e1c05b",
    "no-target": "e97b2b787737148456ad7755175ead862b894e6ee61d12406d79ad5500ef809e",
    "no-replay": "d43352a7d8da65b9032c8dd989d659033a448c463af323aa3840fd9b1ce745fa",
    "no-replay-no-target": "2e2c3eed69254406e980eb2a0df3ede5ad5cd27b9ef8e8e0c19ad60c2cf4e406",
    "gap-cell": "1ea96159302a19eaf9b0f0640212d56ec6853c4a75ae2542651ba0daef89ce02",
}
"""SHA-256 of each case's trained run (every array of its RunResult but the diagnostics, seed 3)."""

GOLDEN_DIAGNOSTICS = {
    "standard": "b3e4235bec459bef221e7dbef9b73f3ce861bf7363901703dafca4686f23ff98",
    "no-target": "74bbdd7345392ec1ca0cea457fc10cc77f74dab153959aa2ccc42d57494c18a7",
    "no-replay": "8042bf0b8bc3c0fac036e16ae8a452fce69266b59296fe4f182c32abc0ae2326",
    "no-replay-no-target": "d9250321de929dc1ac52184cce7a3c117b8f19f8815c65dc63506c26d2cd88e5",
    "gap-cell": "c10f3c3bf7dd845181eccfc5614f1eeb1228a7f55288cbb3e2b1710d12cd394c",
}
"""SHA-256 of each case's diagnostic fields (eval_greedy_value, eval_parameter_norm), recorded once when
they were added to RunResult."""
