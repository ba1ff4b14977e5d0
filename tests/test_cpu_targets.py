"""The kernel gives the same bits on every CPU target (native/dqn.c says how).

Short runs of the four variants and of one gap cell (Huber, double Q, Adam, clipping) go
through tests/native/driver.c built for every target this machine runs, and must end with the
same bytes, equal to the golden digests of training/native/golden.py, which were recorded once
and which every machine must reproduce. The trainer's own runs (the Python around the kernel included) have
golden digests too. The aarch64 build runs under QEMU user mode (an integration test).
"""

from __future__ import annotations

import dataclasses
import hashlib
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.agent.network import initial_parameters
from pendulum_dqn.agent.schedules import learning_starts
from pendulum_dqn.agent.streams import RunStreams, evaluation_states
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.training.native import bindings, build
from pendulum_dqn.training.native.golden import GOLDEN_DIAGNOSTICS, GOLDEN_KERNEL, GOLDEN_RUNS
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.torch_engine.optimizer import BETAS, EPS
from pendulum_dqn.training.trainer import train

PENDULUM = PendulumConfig()
DRIVER = Path(__file__).parent / "native" / "driver.c"
SHORT = DQNConfig(episodes=3, eval_every_episodes=3, n_eval_states=8, n_test_states=16, target_period=50,
                  replay_capacity=256)
GAP_CELL = dataclasses.replace(SHORT, loss="huber", double_q=True, optimizer="adam", max_grad_norm=10.0)
CASES = {**{variant: variant_config(variant, SHORT)
            for variant in ("standard", "no-target", "no-replay", "no-replay-no-target")},
         "gap-cell": GAP_CELL}

def case_inputs(config: DQNConfig, seed: int = 7) -> dict:
    """What NativeEngine hands the kernel for one run of ``config``: weights, per-episode draws
    (explore where the uniform is below 0.5, so both kinds of step occur) and evaluation states."""
    streams = RunStreams(seed)
    initial = initial_parameters(streams.init, hidden_size=config.hidden_size, n_actions=PENDULUM.n_actions)
    episodes = [streams.episode(pendulum=PENDULUM, batch_size=config.batch_size) for _ in range(config.episodes)]
    return {"config": config, "initial": initial, "episodes": episodes,
            "states": evaluation_states(config.n_test_states, config.test_seed, PENDULUM)[None]}


def write_inputs(path: Path, cases: list[dict], parameter_count: int) -> None:
    kernel = bindings.kernel(64, PENDULUM.n_actions, SHORT.batch_size)
    parts = [np.int64(len(cases)).tobytes()]
    for case in cases:
        config = case["config"]
        parts += [bytes(bindings.PendulumConstants.of(PENDULUM)),
                  bytes(bindings.Hyperparameters.of(config, BETAS, EPS)),
                  np.array([1, PENDULUM.horizon, config.episodes, learning_starts(config), config.replay_capacity,
                            int(config.target_period > 1), config.n_test_states, config.batch_size,
                            parameter_count], dtype=np.int64).tobytes(),
                  np.array([config.replay_capacity, config.target_period], dtype=np.int64).tobytes(),
                  kernel.flatten([case["initial"]]).tobytes()]
        for draws in case["episodes"]:
            parts += [np.asarray(draws.initial_state, dtype=np.float64).tobytes(),
                      (draws.explore_uniforms < 0.5).astype(np.uint8).tobytes(),
                      np.asarray(draws.random_actions, dtype=np.int64).tobytes(),
                      np.asarray(draws.replay_uniforms, dtype=np.float64).tobytes()]
        parts.append(np.ascontiguousarray(case["states"], dtype=np.float64).tobytes())
    path.write_bytes(b"".join(parts))


def case_digests(output: bytes, cases: list[dict], parameter_count: int) -> list[str]:
    """One SHA-256 per case of the driver's output."""
    digests, offset = [], 0
    for case in cases:
        config, horizon = case["config"], PENDULUM.horizon
        size = (config.episodes * (horizon * 8 + 4 + 8) + config.n_test_states * horizon * 8
                + 4 * parameter_count * 4)
        digests.append(hashlib.sha256(output[offset:offset + size]).hexdigest())
        offset += size
    assert offset == len(output), "the driver wrote more than the cases"
    return digests


def build_driver(folder: Path, compiler: str, flags: list[str]) -> Path:
    """tests/native/driver.c linked with the kernel's sources, built as the kernel is (its flags)."""
    executable = folder / "driver"
    defines = [f"-DHIDDEN={SHORT.hidden_size}", f"-DN_ACTIONS={PENDULUM.n_actions}", f"-DBATCH={SHORT.batch_size}"]
    subprocess.run([compiler, *build.FLAGS, *flags, *defines, f"-I{build.SOURCE_DIR}", str(DRIVER),
                    str(build.SOURCE_DIR / "dqn.c"), str(build.SOURCE_DIR / "pendulum.c"), "-o", str(executable),
                    "-lm"], check=True, capture_output=True, text=True)
    return executable


def run_driver(command: list[str], folder: Path, cases: list[dict]) -> list[str]:
    parameter_count = bindings.kernel(64, PENDULUM.n_actions, SHORT.batch_size).parameter_count
    write_inputs(folder / "input.bin", cases, parameter_count)
    subprocess.run([*command, str(folder / "input.bin"), str(folder / "output.bin")], check=True, timeout=600)
    return case_digests((folder / "output.bin").read_bytes(), cases, parameter_count)


def runnable_targets() -> list[str]:
    """The named targets this machine can run, and 'native'."""
    names = ["native"]
    for name in build.TARGETS:
        try:
            build.target_flags(name)
        except build.NativeBuildError:
            continue
        names.append(name)
    return names


@pytest.fixture(scope="module")
def cases():
    return {name: case_inputs(config) for name, config in CASES.items()}


def test_driver_plays_what_the_engine_plays(cases, tmp_path):
    """The driver's bytes are the ctypes kernel's (NativeEngine's calls), so the digests below test the engine."""
    from pendulum_dqn.training.engines import NativeEngine

    case = cases["standard"]
    config = case["config"]
    engine = NativeEngine([config.replay_capacity], [config.target_period], [case["initial"]], config, PENDULUM)
    parts = []
    for draws in case["episodes"]:
        rewards, losses, made = engine.episode(draws.initial_state[None], draws.explore_uniforms[None] < 0.5,
                                               draws.random_actions[None], draws.replay_uniforms[None])
        parts += [rewards.tobytes(), losses.tobytes(), np.int64(made).tobytes()]
    parts.append(engine.kernel.greedy_rewards(engine.online, case["states"], PENDULUM).tobytes())
    parts += [array.tobytes() for array in (engine.online, engine.target, engine.exp_avg, engine.exp_avg_sq)]
    expected = hashlib.sha256(b"".join(parts)).hexdigest()
    driver = build_driver(tmp_path, build._compiler(), list(build.target_flags("native")))
    assert run_driver([str(driver)], tmp_path, [case]) == [expected]


EMULATED = {f"emulated-{width}": [f"-DDQN_EMULATE_WIDTH={width}", "-Wno-psabi"] for width in (16, 8)}
"""The 16- and 8-float targets' blocks, transposes and logical lanes in generic vectors with libm's fmaf
(native/dqn.c's DQN_EMULATE_WIDTH): their arithmetic checked on a CPU without those registers. The
psabi warning, the kernel's guard against vectors wider than the registers, is off for these alone."""


def builds() -> list[tuple[str, str]]:
    """(compiler, target) pairs: the system compiler for every target this machine runs and for the
    emulated widths, clang natively."""
    pairs = [("cc", target) for target in [*runnable_targets(), *EMULATED]]
    return pairs + ([("clang", "native")] if shutil.which("clang") else [])


def target_build_flags(target: str) -> list[str]:
    if target in EMULATED:
        return [*build.target_flags("native"), *EMULATED[target]]
    return list(build.target_flags(target))


@pytest.mark.parametrize("compiler, target", builds())
def test_every_target_gives_the_golden_bits(cases, tmp_path, compiler, target):
    """Builds without hardware FMA (x86-64-v2, the emulated widths: libm's fmaf lane by lane) are slow,
    so they play two cases."""
    slow = target == "x86-64-v2" or target in EMULATED
    names = ["standard", "gap-cell"] if slow else list(CASES)
    driver = build_driver(tmp_path, compiler, target_build_flags(target))
    digests = dict(zip(names, run_driver([str(driver)], tmp_path, [cases[name] for name in names])))
    assert digests == {name: GOLDEN_KERNEL[name] for name in names}


DIAGNOSTIC_FIELDS = ("eval_greedy_value", "eval_parameter_norm")
"""RunResult's fields added after GOLDEN_RUNS was recorded: their digest is GOLDEN_DIAGNOSTICS."""


def run_digest(result, fields: Sequence[str]) -> str:
    """SHA-256 of the named fields of a RunResult (weights included), in the dataclass's order."""
    digest = hashlib.sha256()
    for field in dataclasses.fields(result):
        if field.name not in fields:
            continue
        value = getattr(result, field.name)
        arrays = value if isinstance(value, dict) else {"": value} if isinstance(value, np.ndarray) else {}
        for key in sorted(arrays):
            digest.update(f"{field.name}.{key}".encode() + np.ascontiguousarray(arrays[key]).tobytes())
    return digest.hexdigest()


def test_trained_runs_give_the_golden_bits():
    """The trainer's runs, the Python around the kernel included (draws, protocol, checkpoints)."""
    specs = [RunSpec("standard" if name == "gap-cell" else name, 3, config) for name, config in CASES.items()]
    results = [train([spec], engine="native")[0] for spec in specs]
    recorded = [field.name for field in dataclasses.fields(results[0]) if field.name not in DIAGNOSTIC_FIELDS]
    assert {name: run_digest(result, recorded) for name, result in zip(CASES, results)} == GOLDEN_RUNS
    assert {name: run_digest(result, DIAGNOSTIC_FIELDS) for name, result in zip(CASES, results)} == GOLDEN_DIAGNOSTICS


@pytest.mark.parametrize("width", list(EMULATED))
def test_trained_runs_on_the_emulated_widths_give_the_golden_bits(width, monkeypatch):
    """The 16-float (AVX-512) and 8-float logic, emulated, through the whole trainer: the driver above
    plays episodes only, this covers the evaluations' greedy values too."""
    monkeypatch.setitem(build.TARGETS, width, build.Target(build.host_machine(),
                                                             (*build.target_flags("native"), *EMULATED[width])))
    monkeypatch.setenv(build.TARGET_VARIABLE, width)
    built = bindings.kernel(SHORT.hidden_size, PENDULUM.n_actions, SHORT.batch_size)
    assert built.vector_width == int(width.split("-")[1])
    test_trained_runs_give_the_golden_bits()


@pytest.mark.integration
def test_aarch64_under_qemu_gives_the_golden_bits(cases, tmp_path):
    compiler, emulator = shutil.which("aarch64-linux-gnu-gcc"), shutil.which("qemu-aarch64")
    if compiler is None or emulator is None:
        pytest.skip("needs Debian's gcc-aarch64-linux-gnu and qemu-user (.ci/run installs them)")
    driver = build_driver(tmp_path, compiler, [*build.TARGETS["armv8-a"].flags, "-static"])
    digests = dict(zip(CASES, run_driver([emulator, str(driver)], tmp_path, list(cases.values()))))
    assert digests == GOLDEN_KERNEL
