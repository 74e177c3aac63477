# SPDX-License-Identifier: MIT
"""``fdcoupling bench fluidized-bed`` (quick): the metrics it promises, the liquid it lets
in leaves at the top, the bed rises off its plate, and 1 and 2 ranks give the same bed."""

import pytest
from conftest import run_cli
from mpi4py import MPI

from fdcoupling.verify.fluidized_bed import bench_fluidized_bed


@pytest.mark.slow
def test_the_quick_fluidised_bed_conserves_the_liquid_and_expands(capsys, shared_tmp):
    code, record, _ = run_cli(["bench", "fluidized-bed", "--json", "--out", str(shared_tmp)],
                              capsys)
    assert code == 0
    if MPI.COMM_WORLD.rank != 0:
        return
    m = record["metrics"]
    for name in ("core_s_per_simulated_s", "fluid_fraction", "particle_steps_per_s",
                 "share_dem", "share_fluid", "share_forcing"):
        assert m[name]["value"] > 0, name
    assert m["fluid_fraction"]["reference"] == pytest.approx(0.65, abs=0.02)
    assert sum(m[f"share_{k}"]["value"] for k in ("dem", "fluid", "forcing")) == pytest.approx(1)
    # the outlet's superficial velocity is the inlet's: the coarse-grained bed does not reach
    # the inlet (with the plate lower, 5 % went missing there)
    assert m["superficial_velocity"]["rel_error"] < 0.02
    # above minimum fluidisation: the bed has lifted off its settled height
    assert m["bed_height"]["value"] > 1.2 * m["settled_height"]["value"]
    assert (shared_tmp / "fluidized_bed.csv").is_file()


@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_bed():
    # the particles are replicated, the fluid is split: the ranks' sums round differently
    # and the 2000 particles' paths part, but the bed's statistics must not. The first
    # 0.3 s of the quick level's 0.6 s (the bed still expanding) say so at half the cost
    # (measured 2026-12-18: fluid fraction 0.822239 / 0.822238, from the particles
    # 0.741243 / 0.741225, height 0.098301 m on both; at 0.6 s they differ by 4e-4)
    if MPI.COMM_WORLD.size < 2:
        pytest.skip("needs 2 ranks")
    # every rank: the same serial run
    alone = bench_fluidized_bed(MPI.COMM_SELF, duration=0.3).metrics
    together = bench_fluidized_bed(MPI.COMM_WORLD, duration=0.3).metrics
    for name in ("fluid_fraction", "fluid_fraction_particles", "bed_height",
                 "superficial_velocity"):
        assert together[name].value == pytest.approx(alone[name].value, rel=0.01), name
