# SPDX-License-Identifier: MIT
"""The DEM stands on its own: importing every module of it brings in no dolfinx."""

import subprocess
import sys


def test_dem_does_not_import_dolfinx():
    code = ("import sys, pkgutil, importlib, fdcoupling.dem as d\n"
            "for m in pkgutil.walk_packages(d.__path__, 'fdcoupling.dem.'):\n"
            "    importlib.import_module(m.name)\n"
            "print(any(m.split('.')[0] in ('dolfinx', 'petsc4py', 'ufl') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
