"""The kernel's toolchain and build cache: native/*.c compiled once per machine, target and network shape.

The C sources are compiled on first use with the system's C compiler (``$CC``, else
``cc``) for a *target* (``$PENDULUM_DQN_CPU``, else ``native``: this CPU's own
instructions; :data:`TARGETS` lists the named ones, so that the AVX2 path can be built and
tested on an AVX-512 machine). Every target gives the same bits (dqn.c says how;
tests/test_cpu_targets.py holds it). The library goes to a cache folder
(``$PENDULUM_DQN_NATIVE_CACHE``, else ``~/.cache/pendulum-dqn/native``) under a name that
hashes the sources, the flags, the target, the compiler's version and, for ``native``, the
CPU's features, so a change to any of them builds afresh and a shared home folder never
hands one machine another's instructions. A build is written to a temporary name and
renamed into place: an interrupted one leaves nothing behind.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path

SOURCE_DIR = Path(__file__).resolve().parent
SOURCES = ("pendulum.h", "pendulum.c", "simd.h", "dqn.c")
FLAGS = ("-O3", "-ffp-contract=off", "-fno-math-errno", "-fPIC", "-std=gnu11", "-Wall", "-Werror")
"""Every target's flags. ``-ffp-contract=off``: no a·b + c is fused unless the source says so,
so the bits do not depend on what the compiler chooses for a target."""
TARGET_VARIABLE = "PENDULUM_DQN_CPU"


@dataclasses.dataclass(frozen=True)
class Target:
    """What to build the kernel for: the machine it runs on (``platform.machine()``), the
    compiler flags, and the CPU features (``/proc/cpuinfo`` flags) it needs."""

    machine: str
    flags: tuple[str, ...]
    needs: tuple[str, ...] = ()


TARGETS = {
    "x86-64-v4": Target("x86_64", ("-march=x86-64-v4",), ("avx512f", "avx512bw", "avx512dq", "avx512vl", "fma")),
    "x86-64-v3": Target("x86_64", ("-march=x86-64-v3",), ("avx2", "fma", "bmi2")),
    "x86-64-v2": Target("x86_64", ("-march=x86-64-v2",), ("sse4_2", "popcnt")),
    "armv8-a": Target("aarch64", ("-march=armv8-a",)),
}
"""The named targets: 16-float vectors (AVX-512), 8 (AVX2 + FMA), 4 without FMA (its fused
multiply-adds are libm's fmaf: the same bits, many times slower), and 4 on ARM's NEON."""
NATIVE_FLAGS = {"x86_64": ("-march=native",), "aarch64": ("-mcpu=native",)}
"""``native`` on each machine the kernel knows."""
MACHINES = {"x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}


class NativeBuildError(RuntimeError):
    """The kernel could not be compiled or loaded; the message is one line that says why, and
    ``details`` holds the compiler's whole output where there is one."""

    def __init__(self, message: str, details: str = ""):
        super().__init__(message)
        self.details = details


def cache_dir() -> Path:
    if "PENDULUM_DQN_NATIVE_CACHE" in os.environ:
        return Path(os.environ["PENDULUM_DQN_NATIVE_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "pendulum-dqn" / "native"


def _compiler() -> str:
    name = os.environ.get("CC", "cc")
    if shutil.which(name) is None:
        raise NativeBuildError(f"the CPU kernel needs a C compiler and {name!r} was not found: install gcc or set CC "
                               "(or train with engine='torch')")
    return name


def compiler_version() -> str:
    """What the C compiler says of itself (``cc --version``): part of the kernel's cache key,
    and of where a run ran."""
    return subprocess.run([_compiler(), "--version"], capture_output=True, text=True).stdout


def _cpuinfo_line(prefixes: tuple[str, ...]) -> str | None:
    """The first line of /proc/cpuinfo that starts with one of ``prefixes``; None off Linux or without one."""
    try:
        return next((line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith(prefixes)),
                    None)
    except OSError:
        return None


def cpu_features() -> str:
    """The CPU flags line (Linux; ``Features`` on ARM), or the processor's name elsewhere."""
    return _cpuinfo_line(("flags", "Features")) or platform.processor() or platform.machine()


def cpu_model() -> str:
    """The CPU's name as Linux gives it (``model name``), else the platform's processor, else its machine."""
    line = _cpuinfo_line(("model name",))
    return line.split(":", 1)[1].strip() if line else platform.processor() or platform.machine()


def host_machine() -> str:
    """This machine's architecture as :data:`TARGETS` names it ('x86_64', 'aarch64'), or what
    ``platform.machine()`` says where the kernel has no target for it."""
    return MACHINES.get(platform.machine().lower(), platform.machine())


def target_name() -> str:
    """The target asked for: ``$PENDULUM_DQN_CPU``, else 'native'."""
    return os.environ.get(TARGET_VARIABLE, "").strip() or "native"


def target_flags(name: str) -> tuple[str, ...]:
    """The compiler flags of target ``name`` on this machine; a NativeBuildError for a target
    this machine cannot run (another architecture, a CPU feature it lacks) or does not know."""
    machine = host_machine()
    if name == "native":
        if machine not in NATIVE_FLAGS:
            raise NativeBuildError(f"the CPU kernel has no target for a {machine!r} machine (it knows "
                                   f"{', '.join(NATIVE_FLAGS)}); train with engine='torch'")
        return NATIVE_FLAGS[machine]
    if name not in TARGETS:
        raise NativeBuildError(f"{TARGET_VARIABLE}={name!r} is not a target: choose 'native' or one of "
                               f"{', '.join(TARGETS)}")
    target = TARGETS[name]
    if target.machine != machine:
        raise NativeBuildError(f"{TARGET_VARIABLE}={name} is for {target.machine}, and this machine is {machine}")
    features = set(cpu_features().split())
    missing = [need for need in target.needs if need not in features]
    if missing:
        raise NativeBuildError(f"{TARGET_VARIABLE}={name} needs CPU features this CPU lacks: {', '.join(missing)}")
    return target.flags


def first_error(output: str) -> str:
    """The compiler's first error line (or its first line) of ``output``."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    for line in lines:
        if "error" in line.lower():
            return line
    return lines[0] if lines else "no output"


def _run(command: list[str]) -> None:
    try:
        completed = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise NativeBuildError(f"building the CPU kernel failed: {command[0]}: {error.strerror}") from None
    if completed.returncode != 0:
        output = completed.stderr + completed.stdout
        raise NativeBuildError(f"building the CPU kernel failed: {first_error(output)}",
                               details=f"{' '.join(command)}\n{output}")


HIDDEN_MULTIPLE = 16
"""The kernel's layers are whole logical vectors of 16 floats (native/dqn.c's LANES)."""


def build(hidden_size: int, n_actions: int, batch_size: int, target: str | None = None) -> Path:
    """The shared library for this network shape and minibatch size, built for ``target``
    (default :func:`target_name`), compiled if missing."""
    if hidden_size % HIDDEN_MULTIPLE:
        raise NativeBuildError(f"the CPU kernel needs hidden_size to be a multiple of {HIDDEN_MULTIPLE}, got "
                               f"{hidden_size} (train with engine='torch' for other sizes)")
    target = target or target_name()
    flags = [*FLAGS, *target_flags(target)]
    compiler = _compiler()
    defines = [f"-DHIDDEN={hidden_size}", f"-DN_ACTIONS={n_actions}", f"-DBATCH={batch_size}"]
    digest = hashlib.sha256()
    sources = [(SOURCE_DIR / name).read_text() for name in SOURCES]
    for part in [*sources, *flags, *defines, target, compiler_version(), cpu_features() if target == "native" else ""]:
        digest.update(part.encode() + b"\0")
    library = cache_dir() / f"dqn-{target}-{digest.hexdigest()[:20]}.so"
    if library.exists():
        return library
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise NativeBuildError(f"cannot create the kernel cache {library.parent} ({error.strerror}); "
                               "set PENDULUM_DQN_NATIVE_CACHE to a writable folder") from None
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as scratch:
        objects = []
        for source, extra in (("pendulum.c", []), ("dqn.c", defines)):
            objects.append(str(Path(scratch) / f"{source}.o"))
            _run([compiler, *flags, *extra, "-c", str(SOURCE_DIR / source), "-o", objects[-1]])
        built = Path(scratch) / "dqn.so"
        _run([compiler, "-shared", *objects, "-o", str(built), "-lm"])
        os.replace(built, library)
    return library
