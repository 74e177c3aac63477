# SPDX-License-Identifier: MIT
"""The DEM stands on its own: importing it brings in no dolfinx; its benchmark runs."""

import subprocess
import sys


def test_dem_does_not_import_dolfinx():
    code = ("import sys, fdcoupling.dem, fdcoupling.dem.bench; "
            "print(any(m.split('.')[0] in ('dolfinx', 'petsc4py', 'ufl') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_bench_dem_settle_quick_reports_its_metrics():
    from fdcoupling.dem.bench import bench_dem_settle

    result = bench_dem_settle(level="quick", n=300, steps=300)
    m = result.metrics
    assert m["particle_steps_per_s"].value > 0 and m["contacts"].value >= 0
    assert 0.0 < m["mean_height"].value < 0.2
