"""The bound on training: the kernel's statement of an update's multiply-adds, and a share of the bound."""

from __future__ import annotations

import dataclasses

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.agent.factors import cell_config
from pendulum_dqn.analysis import phase2_design
from pendulum_dqn.training.native import throughput
from pendulum_dqn.training.protocol import RunSpec


def test_the_kernel_states_the_plans_multiply_adds_per_update():
    for config in (DQNConfig(), DQNConfig(double_q=True), variant_config("no-replay"),
                   cell_config((1, 1, 1, 1, 1, 1))):
        assert throughput.update_multiply_adds(config) == phase2_design.update_multiply_adds(config)
    assert throughput.update_multiply_adds(DQNConfig()) == 128 * (4288 + 6208 + 8448)


def test_a_runs_multiply_adds_count_its_updates():
    spec = RunSpec("standard", 0, dataclasses.replace(DQNConfig(), episodes=3))
    assert throughput.run_multiply_adds([spec, spec]) == 2 * (300 - 128 + 1) * 128 * (4288 + 6208 + 8448)
    assert throughput.run_multiply_adds([spec]) == phase2_design.run_multiply_adds(spec)


def test_the_fma_rate_is_measured_on_one_core_and_on_all():
    bound = throughput.fma_bound(2, seconds=0.02)
    assert bound["per_core"] > 0 and bound["all_cores"] > 0 and bound["cores"] == 2
    assert bound["vector_width"] in (4, 8, 16)


def test_the_efficiency_line_is_the_floor_over_the_time():
    line = throughput.efficiency_line(40e12, 400.0, 200e9, 2)
    assert line == "40.00 T multiply-adds in 400 s; the bound is 200.0 G/s over 2 cores (200 s): 50% of it"


def test_the_bound_beside_the_batches_weighs_each_cores_rate_by_its_batchs_time():
    batches = [{"seconds": 10.0, "fma_rate": 100e9}, {"seconds": 30.0, "fma_rate": 60e9}]
    assert throughput.beside_bound(batches, 2) == 2 * (10 * 100e9 + 30 * 60e9) / 40


def test_a_cores_rate_is_measured_in_a_short_run():
    assert throughput.core_rate(throughput.default_kernel(), seconds=0.01) > 0
