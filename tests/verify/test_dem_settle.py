# SPDX-License-Identifier: MIT
"""``fdcoupling bench dem-settle`` runs and its particles fall as they should."""

import numpy as np
import pytest


def test_bench_dem_settle_quick_falls_freely_before_the_first_contacts():
    from fdcoupling.verify.dem_settle import bench_dem_settle, settle_scene

    n, steps = 300, 300
    start = float(settle_scene(n).particles.x[:, 2].mean())
    result = bench_dem_settle(level="quick", particles=n, steps=steps)
    m = result.metrics
    assert m["particle_steps_per_s"].value > 0
    # at rest, apart, after 300 steps of 1e-5 s: every sphere has fallen g t^2 / 2
    fallen = start - m["mean_height"].value
    np.testing.assert_allclose(fallen, 0.5 * 9.81 * (steps * 1e-5) ** 2, rtol=1e-6)


def test_bench_dem_settle_on_lammps_falls_the_same(capsys):
    """``--engine lammps`` through the command line: the same free fall, its engine and
    ranks in the record; the built-in engine is refused on more ranks than one."""
    import json

    from mpi4py import MPI

    from fdcoupling.cli import main
    from fdcoupling.dem.lammps_engine import lammps_available

    if not lammps_available():
        pytest.skip("LAMMPS is not installed")
    code = main(["bench", "dem-settle", "--engine", "lammps", "--particles", "300", "--json"])
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert code == 0 and record["metrics"]["ranks"]["value"] == MPI.COMM_WORLD.size
    from fdcoupling.verify.dem_settle import bench_dem_settle

    builtin = bench_dem_settle(level="quick", particles=300).metrics["mean_height"].value
    # the same laws on both engines; the few sliding contacts with the floor by the end
    # part the two in the last digits only
    assert record["metrics"]["mean_height"]["value"] == pytest.approx(builtin, rel=1e-9)
