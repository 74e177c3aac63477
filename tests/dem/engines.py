# SPDX-License-Identifier: MIT
"""Both DEM engines for the tests that hold for either (the LAMMPS one where installed)."""

import pytest

from fdcoupling.dem.engine import make_dem
from fdcoupling.dem.lammps_engine import lammps_available

__all__ = ["ENGINES", "NEEDS_LAMMPS", "make"]

NEEDS_LAMMPS = pytest.mark.skipif(not lammps_available(), reason="LAMMPS is not installed: "
                                  'pip install "fdcoupling[lammps]"')
ENGINES = ["builtin", pytest.param("lammps", marks=NEEDS_LAMMPS)]


def make(engine: str, particles, materials, **options):
    """The DEM of ``particles`` on ``engine`` (LAMMPS on every rank of the world)."""
    return make_dem(None, engine, particles, materials, **options)
