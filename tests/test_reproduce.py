"""reproduce's analysis graph, derived from the build files each job declares: the order of today,
and an undeclared read, a file two jobs write or a cycle refused with the jobs and the file named."""

import pytest

from pendulum_dqn.agent.config import VARIANTS
from pendulum_dqn.pipeline import errors, notebooks, reproduce, study_definition


def declared_jobs(build) -> dict:
    """analyse's jobs and their declared files, for a smoke build in ``build``."""
    files = {f"baselines {part}": ((), written) for part, written in notebooks.BASELINES.items()}
    for _, name, parameters in notebooks.notebook_runs(build, study_definition.SMOKE):
        files[f"notebook {name}"] = notebooks.declared_files(name, parameters, build)
    return files


def test_the_declared_files_give_the_order_of_today(tmp_path):
    needs = reproduce.job_needs(declared_jobs(tmp_path.resolve()))
    both = ["baselines q-learning", "baselines optimum"]
    waits = {"notebook 03_baselines": both, "notebook 05_gap_study": ["baselines optimum"],
             **{f"notebook {notebooks.ablation_notebook(variant)}": ["baselines optimum"]  # Q* beside Q
                for variant in VARIANTS},
             "notebook 06_phase2": ["baselines optimum", "baselines finite-horizon"],  # the optimum it divides by
             "notebook 07_report": [*both, "baselines finite-horizon", "notebook 05_gap_study",
                                    "notebook 06_phase2"]}  # 07 reads gap.json and phase2.json
    assert needs == {job: waits.get(job, []) for job in declared_jobs(tmp_path.resolve())}
    order = list(needs)
    for job, before in needs.items():
        assert all(order.index(need) < order.index(job) for need in before), job


def test_the_stage_prefers_the_critical_path_and_leaves_short_independent_notebooks_for_last(tmp_path):
    preferred = reproduce.start_order(reproduce.job_needs(declared_jobs(tmp_path.resolve())))
    assert preferred[0] == "baselines optimum"  # it heads the longest chain: optimum → 05 → 07
    assert set(preferred[1:5]) == {"baselines q-learning", "baselines finite-horizon", "notebook 05_gap_study",
                                   "notebook 06_phase2"}  # what the report's notebook waits for
    assert preferred[5] == "notebook 07_report"  # before every notebook that nothing waits for
    assert preferred[-2:] == ["notebook 01_environment", "notebook 02_agent"]  # they wait on nothing


def test_the_start_order_follows_chains_then_needs_then_declaration():
    needs = {"a": [], "b": [], "c": ["a"], "d": ["c"], "e": ["b"]}
    assert reproduce.start_order(needs) == ["a", "c", "b", "d", "e"]


def test_an_undeclared_read_is_refused():
    files = {"notebook a": (("runs/", "results/nothing.json"), ("figures/a.pdf",))}
    with pytest.raises(errors.PipelineError, match=r"notebook a reads results/nothing\.json, which no earlier step "
                                                   r"declares it writes"):
        reproduce.job_needs(files)
    assert reproduce.job_needs({"notebook a": (("runs/",), ())}) == {"notebook a": []}  # trained before
    assert reproduce.job_needs(files, existing=("runs/", "results/")) == {"notebook a": []}


def test_a_file_two_jobs_write_is_refused():
    files = {"baselines": ((), ("baselines/",)), "notebook a": ((), ("baselines/optimal.npz",))}
    with pytest.raises(errors.PipelineError, match=r"baselines and notebook a both declare they write "
                                                   r"baselines/optimal\.npz"):
        reproduce.job_needs(files)


def test_a_cycle_is_refused():
    files = {"notebook a": (("results/b.json",), ("results/a.json",)),
             "notebook b": (("results/c.json",), ("results/b.json",)),
             "notebook c": (("results/a.json",), ("results/c.json",))}
    with pytest.raises(errors.PipelineError, match="form a cycle: notebook a → notebook b → notebook c → notebook a"):
        reproduce.job_needs(files)


def test_a_folder_read_waits_for_every_file_written_in_it():
    files = {"notebook report": (("figures/",), ()), "notebook a": ((), ("figures/a.pdf",)),
             "notebook b": (("results/a.json",), ("figures/b.pdf", "results/b.json")),
             "notebook c": ((), ("results/a.json",))}
    needs = reproduce.job_needs(files)
    assert needs == {"notebook a": [], "notebook c": [], "notebook b": ["notebook c"],
                     "notebook report": ["notebook a", "notebook b"]}
    assert list(needs) == ["notebook a", "notebook c", "notebook b", "notebook report"]


def test_analyse_refuses_an_undeclared_path_before_any_cluster_starts(tmp_path, monkeypatch):
    import pendulum_dqn.training.executor as executor

    build = tmp_path.resolve()

    def runs(build, budget):
        return [("02_agent.py", "02_agent", {"figures_dir": str(build / "figures"), "secret_dir": str(build / "x")})]

    def no_cluster(*arguments):
        raise AssertionError("a cluster was started")

    monkeypatch.setattr(reproduce, "notebook_runs", runs)
    monkeypatch.setattr(executor, "dask_client", no_cluster)
    with pytest.raises(errors.PipelineError, match="parameter 'secret_dir'"):
        reproduce.analyse(build, study_definition.SMOKE, workers=1, log=print)


def test_the_training_share_is_taken_against_both_bounds_and_names_the_commit_that_trained():
    import dataclasses

    from pendulum_dqn.agent.config import DQNConfig
    from pendulum_dqn.pipeline.run_store import TrainingPass
    from pendulum_dqn.training.native.throughput import run_multiply_adds
    from pendulum_dqn.training.protocol import RunSpec

    specs = tuple(RunSpec("standard", seed, dataclasses.replace(DQNConfig(), episodes=3)) for seed in range(2))
    batches = ({"seconds": 1.0, "fma_rate": 50e9}, {"seconds": 3.0, "fma_rate": 30e9})
    line, record = reproduce.training_efficiency([TrainingPass(specs, 2.0, 2, batches, "abc1234")])
    assert record["beside_bound"] == 2 * (50e9 + 3 * 30e9) / 4 and record["commit"] == "abc1234"
    assert record["beside_share"] == pytest.approx(run_multiply_adds(specs) / record["beside_bound"] / 2.0)
    assert "its batches' cores measured beside them" in line and record["machine"]["kernel"]["vector_width"] > 0
    assert line.endswith(f"The lower, {min(record['share'], record['beside_share']):.0%}, is the share to quote")
    line, record = reproduce.training_efficiency([TrainingPass(specs, 2.0, 2)])
    assert "beside" not in line and "beside_share" not in record and "to quote" not in line
