# SPDX-License-Identifier: MIT
import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.fluid.spd import SPD_RTOL, solve, spd_solver


def _mass(comm):
    domain = meshing.box(comm, (0.0, 0.0), (1.0, 1.0), (24, 24))
    space = dolfinx.fem.functionspace(domain.mesh, ("Lagrange", 1))
    u, v = ufl.TrialFunction(space), ufl.TestFunction(space)
    mass = dolfinx.fem.petsc.assemble_matrix(dolfinx.fem.form(u * v * ufl.dx))
    mass.assemble()
    return space, mass


@pytest.mark.mpi
def test_a_mass_matrix_is_solved_by_cg_to_its_field_and_the_same_bits_again():
    """CG + Jacobi on any number of ranks (MUMPS' dynamic scheduling rounds differently
    from run to run on several, its factor is slower on one): it gives the field whose
    mass-weighted load it is given, and the same bits when asked again."""
    comm = MPI.COMM_WORLD
    space, mass = _mass(comm)
    ksp = spd_solver(comm, mass, "test_spd_")
    assert (ksp.getType(), ksp.getPC().getType()) == ("cg", "jacobi")
    field = dolfinx.fem.Function(space)
    field.interpolate(lambda x: 1.0 + x[0] * x[1] + np.sin(3 * x[1]))
    load, solved = mass.createVecLeft(), dolfinx.fem.Function(space)
    mass.mult(field.x.petsc_vec, load)
    answers = []
    for _ in range(2):
        solve(ksp, load, solved.x.petsc_vec)
        answers.append(solved.x.array[: space.dofmap.index_map.size_local].copy())
    n = space.dofmap.index_map.size_local
    np.testing.assert_allclose(answers[0], field.x.array[:n], rtol=0,
                               atol=100 * SPD_RTOL * np.abs(field.x.array).max())
    assert np.array_equal(answers[0], answers[1])


@pytest.mark.mpi
def test_a_vector_written_through_numpy_after_a_zero_solve_is_solved_into_correctly():
    """A solve that gave zero leaves PETSc believing the vector is zero; values written
    through numpy since must not become the Krylov method's unstated first guess."""
    comm = MPI.COMM_WORLD
    space, mass = _mass(comm)
    ksp = spd_solver(comm, mass, "test_spd_stale_")  # CG: what the stale guess misleads
    n = space.dofmap.index_map.size_local
    load, target = mass.createVecLeft(), dolfinx.fem.Function(space)
    load.set(1.0)
    solve(ksp, load, target.x.petsc_vec)
    expected = target.x.array[:n].copy()
    load.set(0.0)
    solve(ksp, load, target.x.petsc_vec)  # zero: PETSc now takes the vector for zero
    target.x.array[:] = 7.0  # e.g. a state restored through numpy
    load.set(1.0)
    solve(ksp, load, target.x.petsc_vec)
    np.testing.assert_allclose(target.x.array[:n], expected, rtol=0, atol=1e-8)
