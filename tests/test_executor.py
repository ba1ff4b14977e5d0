"""The Dask executor: batches, the same bits as one process, a real cluster with a killed worker,
workers that cannot train, and no port beyond loopback.

Every scheduler and worker a test starts listens on 127.0.0.1, is bounded in time and is
ended by the test, by process id.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.pipeline.cli import main
from pendulum_dqn.storage.store import run_filename, save_run
from pendulum_dqn.training import executor
from pendulum_dqn.training.executor import ExecutorError, batch_cost, batches, dask_client, run_specs
from pendulum_dqn.training.native.build import cpu_features
from pendulum_dqn.training.native.throughput import run_multiply_adds
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

TINY = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=4, n_test_states=8)
STUDY = ["--variants", "standard,no-target", "--seeds", "3", "--episodes", "150", "--eval-every-episodes", "50",
         "--n-eval-states", "8", "--n-test-states", "16", "--quiet"]
"""Six runs of about a second each: long enough to kill a worker in the middle."""


def study_specs(config: DQNConfig) -> list[RunSpec]:
    return [RunSpec(v, s, variant_config(v, config)) for v in ("standard", "no-target") for s in range(3)]


STUDY_CONFIG = DQNConfig(episodes=150, eval_every_episodes=50, n_eval_states=8, n_test_states=16)


def in_process_files(folder: Path) -> dict[str, bytes]:
    """The study trained in this process, one batch, saved: what every executor must reproduce."""
    folder.mkdir()
    for result in train(study_specs(STUDY_CONFIG)):
        save_run(folder / run_filename(result.spec), result)
    return {path.stem: path.read_bytes() for path in sorted(folder.glob("*.npz"))}


def run_files(folder: Path) -> dict[str, bytes]:
    """'GROUP-seedN' → the bytes of its run file, whose name ``train`` ends with the run's cache key."""
    return {path.stem.rsplit("-", 1)[0]: path.read_bytes() for path in sorted(folder.glob("*.npz"))}


def test_batches_share_their_config_and_keep_the_order():
    specs = study_specs(TINY) + [RunSpec("standard", 9, DQNConfig(episodes=5))]
    chunks = batches(specs, 4)
    assert [spec for chunk in chunks for spec in chunk] == specs
    assert [len(chunk) for chunk in chunks] == [2, 2, 1, 1, 1]  # six of one config in four, the odd one alone


def test_batch_cost_counts_episodes_and_doubles_double_q():
    standard, double = DQNConfig(episodes=5), DQNConfig(episodes=5, double_q=True)
    assert batch_cost([RunSpec("standard", 0, standard)] * 3) == 15
    assert batch_cost([RunSpec("standard+double", 0, double)] * 2) == 20


@pytest.mark.integration
def test_the_local_cluster_gives_the_bits_of_one_process(tmp_path):
    expected = in_process_files(tmp_path / "one-process")
    assert main(["train", *STUDY, "--workers", "2", "--out", str(tmp_path / "dask")]) == 0
    assert run_files(tmp_path / "dask") == expected


@pytest.mark.integration
def test_the_local_cluster_listens_on_loopback_only():
    import psutil

    with dask_client(None, 2) as client:
        assert client.scheduler_info()["workers"]
        processes = [psutil.Process()] + psutil.Process().children(recursive=True)
        listening = [c.laddr for p in processes for c in p.net_connections(kind="inet") if c.status == "LISTEN"]
    assert listening, "the cluster opened no port at all?"
    assert {address.ip for address in listening} <= {"127.0.0.1", "::1"}, listening


def test_local_workers_run_without_the_profiler_and_with_slower_monitors():
    import dask

    from pendulum_dqn.training.executor import QUIET_WORKERS

    with dask_client(None, 1) as client:
        seen = client.run(lambda: {key: dask.config.get(key) for key in QUIET_WORKERS})
    assert list(seen.values()) == [QUIET_WORKERS]


@pytest.mark.integration
def test_two_local_clusters_at_once_warn_of_no_port(recwarn):
    """A second command while one runs: its scheduler's HTTP server takes a free port, not 8787,
    and says nothing (Dask's default warns "Port 8787 is already in use")."""
    def too_long(*arguments):
        raise TimeoutError("two local clusters took over 120 s to start")

    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(120)
    try:
        with dask_client(None, 1) as first, dask_client(None, 1) as second:
            ports = {client.scheduler_info()["services"]["dashboard"] for client in (first, second)}
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert 8787 not in ports and len(ports) == 2, ports
    assert not [w for w in recwarn if "8787" in str(w.message) or "already in use" in str(w.message)], \
        [str(w.message) for w in recwarn]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Cluster:
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1, ended by process id."""

    def __init__(self, tmp_path: Path):
        self.tmp_path, self.processes = tmp_path, []
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.scheduler = self.start("distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(self.port),
                                    "--no-dashboard")
        self.wait(lambda: self.accepts())

    def start(self, module: str, *args: str, env: dict | None = None) -> subprocess.Popen:
        log = open(self.tmp_path / f"{module.rsplit('.', 1)[-1]}-{len(self.processes)}.log", "w")
        process = subprocess.Popen([sys.executable, "-m", module, *args], stdout=log, stderr=subprocess.STDOUT,
                                   env={**os.environ, "OPENBLAS_NUM_THREADS": "1", **(env or {})},
                                   start_new_session=True)
        self.processes.append(process)
        return process

    def worker(self, env: dict | None = None, preload: str | None = None) -> subprocess.Popen:
        extra = ["--preload", preload] if preload else []
        return self.start("distributed.cli.dask_worker", self.address, "--nthreads", "1", "--host", "127.0.0.1",
                          "--no-dashboard", "--no-nanny", *extra, env=env)

    def wait_for_workers(self, n: int, timeout: float = 120.0) -> None:
        """Until the scheduler holds ``n`` workers: a worker whose preload imports the package can
        register seconds after its process starts, after a study's preflight has already run."""
        from distributed import Client

        with Client(self.address, timeout=timeout) as client:
            client.wait_for_workers(n, timeout=timeout)

    def accepts(self) -> bool:
        with socket.socket() as probe:
            return probe.connect_ex(("127.0.0.1", self.port)) == 0

    @staticmethod
    def wait(condition, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise TimeoutError("the cluster did not come up in time")
            time.sleep(0.2)

    def close(self) -> None:
        for process in reversed(self.processes):
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGTERM)
        for process in self.processes:
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


@pytest.fixture
def cluster(tmp_path):
    running = Cluster(tmp_path)
    try:
        yield running
    finally:
        running.close()


@pytest.mark.integration
def test_a_cluster_with_a_worker_killed_midway_gives_the_local_files(cluster, tmp_path):
    expected = in_process_files(tmp_path / "one-process")
    doomed = cluster.worker()
    cluster.worker()
    cluster.wait_for_workers(2)
    out = tmp_path / "cluster"
    command = subprocess.Popen([sys.executable, "-m", "pendulum_dqn", "train", *STUDY, "--scheduler", cluster.address,
                                "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
    cluster.processes.append(command)
    cluster.wait(lambda: len(list(out.glob("*.npz"))) >= 1 or command.poll() is not None, timeout=120)
    assert command.poll() is None, f"the study ended before a worker could be killed: {command.stdout.read()}"
    os.kill(doomed.pid, signal.SIGKILL)  # mid-study: its running task is lost with it
    cluster.worker()  # another takes its place
    output, _ = command.communicate(timeout=240)
    assert command.returncode == 0, output
    assert run_files(out) == expected


SLOW_PREFLIGHT = """import os, pathlib, threading
from pendulum_dqn.training import executor

def _preflight(*args):
    pathlib.Path(os.environ["PREFLIGHT_STARTED"]).touch()
    threading.Event().wait()  # never set: the test kills this worker once the file exists

executor._preflight = _preflight
"""
"""A worker's preload whose preflight marks that it started, then blocks until the worker is killed."""


@pytest.mark.integration
def test_a_worker_killed_during_the_preflight_is_dropped_and_the_study_gives_the_local_files(cluster, tmp_path):
    expected = in_process_files(tmp_path / "one-process")
    preload, started = tmp_path / "slow_preflight.py", tmp_path / "preflight-started"
    preload.write_text(SLOW_PREFLIGHT)
    cluster.worker()
    doomed = cluster.worker(env={"PREFLIGHT_STARTED": str(started)}, preload=str(preload))
    cluster.wait_for_workers(2)  # else the preflight may run before the doomed worker has joined
    out = tmp_path / "cluster"
    command = subprocess.Popen([sys.executable, "-m", "pendulum_dqn", "train", *STUDY, "--scheduler", cluster.address,
                                "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
    cluster.processes.append(command)
    cluster.wait(lambda: started.exists() or command.poll() is not None, timeout=120)
    assert command.poll() is None, f"the study ended before its preflight reached the doomed worker: " \
                                   f"{command.stdout.read()}"
    os.kill(doomed.pid, signal.SIGKILL)  # during the preflight: no task has reached it
    output, _ = command.communicate(timeout=240)
    assert command.returncode == 0, output
    assert "left before training" in output, output
    assert run_files(out) == expected


@pytest.mark.integration
@pytest.mark.parametrize("problem, named", [("import", "ModuleNotFoundError"), ("compiler", "NativeBuildError")])
def test_a_worker_that_cannot_train_is_named_with_its_cause(cluster, tmp_path, capsys, problem, named):
    if problem == "import":  # a worker whose Python cannot import the package
        preload = tmp_path / "no_package.py"
        preload.write_text("import sys\nsys.modules['pendulum_dqn'] = None\n")
        worker = cluster.worker(preload=str(preload))
    else:  # a worker with no C compiler and an empty kernel cache
        worker = cluster.worker(env={"CC": "no-such-compiler", "PENDULUM_DQN_NATIVE_CACHE": str(tmp_path / "cache")})
    assert main(["train", "--variants", "standard", "--seeds", "1", "--episodes", "2", "--eval-every-episodes", "2",
                 "--n-eval-states", "2", "--quiet", "--scheduler", cluster.address, "--out", str(tmp_path / "s")]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1, error
    assert "127.0.0.1" in error and named in error and "--scheduler" in error
    assert not (tmp_path / "s" / "manifest.json").exists()
    assert worker.poll() is None


@pytest.mark.integration
def test_an_unreachable_scheduler_is_one_line(tmp_path):
    with pytest.raises(ExecutorError, match="cannot reach the Dask scheduler"):
        run_specs(study_specs(TINY), scheduler=f"tcp://127.0.0.1:{free_port()}")


@pytest.mark.integration
def test_progress_arrives_from_inside_a_batch_before_it_ends():
    """One batch of two runs: the worker reports its episodes as it plays them, so progress is
    called with the batch in flight before any run is done, and last with every run done."""
    reports = []
    run_specs(study_specs(DQNConfig(episodes=40, eval_every_episodes=20, n_eval_states=4, n_test_states=8))[:2],
              workers=1, progress=lambda report: reports.append(report), progress_interval_s=0.0)
    inside = [report for report in reports if report["done"] == 0 and report["in_flight"]]
    assert inside and all(0 < report["in_flight"][0] <= 40 for report in inside)
    assert reports[-1]["done"] == reports[-1]["total"] == 2 and reports[-1]["in_flight"] == []
    assert all(report["run_steps_per_s"] > 0 for report in inside)


@pytest.mark.integration
def test_each_kernel_batch_reports_its_time_and_its_cores_rate_and_not_as_where_it_ran():
    timings, wheres = [], []
    specs = study_specs(TINY)
    run_specs(specs, workers=1, on_batch=timings.append, on_result=lambda result, where: wheres.append(where))
    assert len(timings) == len(batches(specs, executor.TASKS_PER_WORKER))
    assert all(timing["seconds"] > 0 and timing["fma_rate"] == (timing["before"] + timing["after"]) / 2 > 0
               for timing in timings)
    assert sum(timing["runs"] for timing in timings) == len(specs)
    assert sum(timing["multiply_adds"] for timing in timings) == run_multiply_adds(specs)
    assert all(executor.BATCH_TIMING not in where for where in wheres) and len(wheres) == len(specs)


@pytest.mark.integration
def test_a_spec_listed_twice_gets_its_result_twice():
    spec = study_specs(TINY)[0]
    first, second = run_specs([spec, spec], workers=1)
    assert first.spec == second.spec == spec and (first.test_return == second.test_return).all()


@pytest.mark.integration
@pytest.mark.skipif("avx2" not in cpu_features().split(), reason="needs an x86-64 CPU with AVX2 for two of the targets")
def test_workers_with_different_kernel_targets_give_the_same_run_file(cluster, tmp_path):
    """A mixed cluster: one worker's kernel is built for AVX2 (8-float vectors), the other's for x86-64-v2
    (4 floats, no FMA); a run trained on either is the same file."""
    from distributed import Client

    from pendulum_dqn.env.dynamics import PendulumConfig
    from pendulum_dqn.training.executor import train_batch

    for target in ("x86-64-v3", "x86-64-v2"):
        cluster.worker(env={"PENDULUM_DQN_CPU": target, "PENDULUM_DQN_NATIVE_CACHE": str(tmp_path / target)})
    spec = RunSpec("standard", 5, variant_config("standard", TINY))
    with Client(cluster.address, timeout="30s") as client:
        client.wait_for_workers(2, timeout=60)
        targets = client.run(lambda: os.environ["PENDULUM_DQN_CPU"])
        files, kernels = {}, {}
        for worker, target in targets.items():
            future = client.submit(train_batch, [spec], PendulumConfig(), None, 1, workers=[worker], pure=False)
            (result,), where = future.result(timeout=120)
            save_run(tmp_path / f"{target}.npz", result)
            files[target], kernels[target] = (tmp_path / f"{target}.npz").read_bytes(), where["kernel"]
    assert kernels == {"x86-64-v3": {"target": "x86-64-v3", "vector_width": 8, "hardware_fma": True},
                       "x86-64-v2": {"target": "x86-64-v2", "vector_width": 4, "hardware_fma": False}}
    assert files["x86-64-v3"] == files["x86-64-v2"]
