# SPDX-License-Identifier: MIT
"""Every demo runs at a reduced size and writes its output; those of the fluid on two ranks
(mpiexec -n 2), but for the longest ones: a second rank doubles their share of CI's cores,
while their scenes (and the Stokes-drag runs of the convergence demo) run on two ranks in the
MPI tests anyway."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from mpi4py import MPI

DEMOS = Path(__file__).parent.parent / "demos"
MPIEXEC = Path(sys.executable).with_name("mpiexec")

REDUCED = {  # demo: (arguments, outputs, ranks)
    "lid_driven_cavity.py": (["--n", "8", "--re", "100"], ["velocity.bp", "cavity_Re100.png"], 2),
    "dfg_cylinder.py": (["--h", "0.08", "--t-end", "0.05", "--dt", "0.01"],
                        ["velocity.bp", "dfg_2d_2_coefficients.png"], 2),
    "dem_packing.py": (["--n", "100", "--t-end", "0.02"],
                       ["particles.pvd", "particles_000002.vtu", "dem_packing.png"], 1),
    "sedimenting_sphere.py": (["--t-end", "0.1"],
                              ["velocity.bp", "particles.pvd", "ten_cate_E1_velocity.png"], 1),
    "stokes_drag_convergence.py": (["--sizes", "4"],
                                   ["errors.csv", "stokes_drag_convergence.png"], 1),
    "dkt_2d.py": (["--t-end", "0.03", "--d-over-h", "5"],
                  ["velocity.bp", "particles.pvd", "tracks.csv", "dkt_2d_trajectories.png"], 1),
    "scene_api.py": (["--t-end", "0.05"], ["velocity.bp", "particles.pvd", "tracks.csv",
                                            "summary.json", "particles_velocity.png"], 2),
    "fluidized_bed.py": (["--n", "400", "--t-end", "0.05"],
                         ["velocity.bp", "fluid_fraction_exchange_coefficient.bp",
                          "particles.pvd", "fluidized_bed.csv", "pressure_profile.csv",
                          "fluidized_bed.png"], 2),
    "intruder_in_fluidized_bed.py": (["--t-end", "0.008"],
                                     ["velocity.bp", "fluid_fraction.bp", "particles.pvd",
                                      "intruder.csv", "intruder.png"], 1),
    "packed_bed_ergun.py": (["--n", "600", "--steps", "20"],
                            ["velocity.bp", "fluid_fraction.bp", "particles.pvd",
                             "pressure_drop.csv", "pressure_drop.png"], 1),
    "sedimentation_disks_2d.py": (["--rows", "2", "--t-end", "0.05"],
                                  ["velocity.bp", "particles.pvd", "history.csv",
                                   "summary.json", "sedimentation_disks_2d.png"], 2),
    "sedimentation_spheres_3d.py": (["--side", "2", "--t-end", "0.02"],
                                    ["velocity.bp", "particles.pvd", "history.csv",
                                     "summary.json", "sedimentation_spheres_3d.png"], 1),
    "sedimenting_disk_2d.py": (["--d-over-h", "5", "--t-end", "0.1"],
                               ["velocity.bp", "particles.pvd", "track.csv",
                                "sedimenting_disk_2d.png"], 2),
}


def test_every_demo_has_a_reduced_size():
    assert sorted(p.name for p in DEMOS.glob("*.py")) == sorted(REDUCED)


@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="launches its own mpiexec")
@pytest.mark.parametrize("demo", sorted(REDUCED))
def test_demo_runs(demo, tmp_path):
    args, outputs, ranks = REDUCED[demo]
    launch = [str(MPIEXEC), "-n", str(ranks)] if ranks > 1 else []
    cmd = [*launch, sys.executable, str(DEMOS / demo), *args, "--out", str(tmp_path)]
    env = os.environ | {"OMP_NUM_THREADS": "1"}
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stderr[-3000:]
    for name in outputs:
        assert (tmp_path / name).exists(), f"{demo} did not write {name}"
