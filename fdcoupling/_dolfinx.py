# SPDX-License-Identifier: MIT
"""Import DOLFINx in the order its PyPI wheel needs, and the same way on conda-forge.

The ``dolfinx-solver-*`` wheels ship a ``dolfinx_solver`` package that must be imported
before ``dolfinx`` or ``petsc4py`` (it orders ``mpi4py.MPI`` ahead of the compiled
bindings). conda-forge installs do not have it; there the plain imports are right.
Every module of fdcoupling that needs DOLFINx imports it from here.
"""

try:  # PyPI wheel route
    import dolfinx_solver  # noqa: F401
except ModuleNotFoundError:  # conda-forge or source builds
    pass

import dolfinx  # noqa: E402
import dolfinx.fem.petsc  # noqa: E402,F401
import dolfinx.geometry  # noqa: E402,F401
import dolfinx.io  # noqa: E402,F401
import ufl  # noqa: E402
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

__all__ = ["MPI", "PETSc", "dolfinx", "ufl"]
