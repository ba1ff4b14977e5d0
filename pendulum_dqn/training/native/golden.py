"""The kernel's golden bits: what every build of native/dqn.c must give, on every CPU.

:data:`GOLDEN_KERNEL` holds the SHA-256 of short runs of the four variants and of one gap cell
(Huber, double Q, Adam, clipping; tests/test_cpu_targets.py's cases) as the kernel trains them
through tests/native/driver.c. They were recorded once; the same bytes come from every target
(x86-64-v2, v3 and native AVX-512 builds, gcc and clang, the 16- and 8-float code emulated,
aarch64 under QEMU), and the tests hold every build to them.

The run cache (pipeline/run_store.py) keys the kernel by these digests rather than by its
source's bytes: a change to the C code that keeps them (a faster loop, a comment) keeps every
cached run, and a change that moves them must record new ones, which retrains every run.
"""

GOLDEN_KERNEL = {
    "standard": "4a36c29439def4146be6edfe087463b82649355b0213d092bc15f961a159a2f7",
    "no-target": "3b606a14d4c27bf1af9600950f810e4c98316099eb4d0d4db4727d8ac0919857",
    "no-replay": "d3fb55ad300df7e933f721136023a2d59de74e63d369e14d9ec8d47504411492",
    "no-replay-no-target": "d6688f63dbd0750d4e1564aee9ff6f9ef35a66fb5cd9ad52fe975dbc70a8b182",
    "gap-cell": "6add2b254f799a0a978b07bfc9efd566de98c3ed16f5df0ed3db04e101dfb98f",
}
