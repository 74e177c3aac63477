# SPDX-License-Identifier: MIT
"""``fdcoupling bench fluidized-bed`` (quick): the metrics it promises, the liquid it lets
in leaves at the top, and the bed rises off its plate."""

import pytest
from conftest import run_cli
from mpi4py import MPI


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
