# SPDX-License-Identifier: MIT
"""The scaling bench's measurement (one rank here; `fdcoupling bench scaling` launches the
others)."""

import pytest
from mpi4py import MPI

from fdcoupling.verify.scaling import measure


@pytest.mark.slow
def test_a_scaling_measurement_reports_time_iterations_memory_and_shares():
    row = measure(MPI.COMM_WORLD, 5.0, 1)
    assert row["ranks"] == MPI.COMM_WORLD.size and row["steps"] == 1 and row["dofs"] > 0
    assert row["wall_per_step_s"] > 0 and row["peak_memory_mb_per_rank"] > 0
    # the counters restart after the warm-up: one step's iterations of each solve
    assert all(0 < n < 500 for n in row["iterations_per_step"].values())
    assert sum(row["shares"].values()) == pytest.approx(1.0)


def test_the_bench_refuses_to_run_inside_mpiexec(monkeypatch):
    from fdcoupling.errors import InputError
    from fdcoupling.verify.scaling import bench_scaling

    class Two:
        size = 2

    with pytest.raises(InputError, match="launches mpiexec itself"):
        bench_scaling(Two())
