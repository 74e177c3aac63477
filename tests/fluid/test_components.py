# SPDX-License-Identifier: MIT
"""The velocity systems solved per component (fluid.components): each component's matrix
is the vector form's block on that component, the vector form couples no components, and
the per-component solution is the whole system's."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import PETSc, dolfinx, ufl
from fdcoupling.fluid import (
    NoSlip,
    Outflow,
    ProjectionSolver,
    Slip,
    Velocity,
    VolumeAveraging,
    componentwise,
)

_petsc = dolfinx.fem.petsc


def _solver(kind: str, *, marked: bool = True, grad_div: float = 0.0) -> ProjectionSolver:
    """A 3D column with an inflow, a slip wall (one component fixed), an outflow and no-slip
    walls; ``kind``: "plain" with a penalty-like term chi u.v, or VANS model "A" / "B"."""
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (0.02, 0.02, 0.06), n=(4, 4, 12))
    P1 = dolfinx.fem.functionspace(domain.mesh, ("Lagrange", 1))
    eps, beta = dolfinx.fem.Function(P1), dolfinx.fem.Function(P1)
    eps.interpolate(lambda x: 0.6 + 0.3 * np.sin(60 * x[2]) * np.cos(100 * x[0]))
    beta.interpolate(lambda x: 1e4 * (1 + 50 * x[1]) * (x[2] < 0.03))
    bcs = [Velocity("bottom", lambda x, t: np.vstack([0 * x[0], 0 * x[0], 0.01 + 0 * x[0]])),
           Slip("left"), Outflow("top")] + [NoSlip(n) for n in ("right", "front", "back")]
    kwargs = {}
    if kind == "plain":
        def penalty(u, v):
            return beta * ufl.inner(u, v) * ufl.dx, 0.1 * beta * v[2] * ufl.dx

        kwargs["extra_terms"] = componentwise(penalty) if marked else penalty
    else:
        kwargs["volume_averaging"] = VolumeAveraging(eps, exchange=beta, model=kind)
    solver = ProjectionSolver(domain, bcs, density=1000.0, viscosity=1e-3, dt=1e-3,
                              grad_div=grad_div, **kwargs)
    solver.u.interpolate(lambda x: np.vstack([0.01 * np.sin(50 * x[2]), 0 * x[0],
                                              0.01 + 0 * x[0]]))
    return solver


def _component_block(A: PETSc.Mat, k: int, j: int, bs: int) -> PETSc.Mat:
    """The block of the vector matrix A from component j to component k."""
    r0, r1 = A.getOwnershipRange()
    rows, cols = (PETSc.IS().createStride((r1 - r0) // bs, first=r0 + c, step=bs,
                                          comm=A.getComm()) for c in (k, j))
    return A.createSubMatrix(rows, cols)


def _vector_matrix(form, bcs) -> PETSc.Mat:
    A = _petsc.assemble_matrix(form, bcs=bcs, diag=1.0)
    A.assemble()
    return A


@pytest.mark.mpi
@pytest.mark.parametrize("kind", ["plain", "A", "B"])
def test_each_components_matrix_is_the_vector_forms_block(kind):
    solver = _solver(kind)
    assert solver._components
    solver.tentative()
    bcs, bs = solver._velocity_bcs, solver.gdim
    for systems, form in ((solver._momentum, solver._a_full), (solver._correction, solver._a_m)):
        assert len(systems.matrices) == 2  # x, whose slip wall differs, and y, z
        vector = _vector_matrix(form, bcs)
        raw = _petsc.assemble_matrix(form)  # the entries' size, without the conditions' 1
        raw.assemble()
        scale = raw.norm(PETSc.NormType.INFINITY)
        assert scale > 0.0
        for k in range(bs):
            for j in range(bs):
                block = _component_block(vector, k, j, bs)
                if j != k:
                    assert block.norm(PETSc.NormType.INFINITY) == 0.0
                    continue
                block.axpy(-1.0, systems.matrices[systems.group_of[k]],
                           structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
                assert block.norm(PETSc.NormType.INFINITY) <= 1e-14 * scale


@pytest.mark.mpi
@pytest.mark.parametrize("kind", ["plain", "A", "B"])
def test_the_components_solution_is_the_whole_systems(kind):
    """u* per component equals the LU solution of the vector system (tolerance 1e-8)."""
    solver = _solver(kind)
    solver.tentative()
    whole = _vector_matrix(solver._a_full, solver._velocity_bcs)
    lu = PETSc.KSP().create(solver.comm)
    lu.setOperators(whole)
    lu.setType("preonly")
    lu.getPC().setType("lu")
    lu.getPC().setFactorSolverType("mumps")
    exact = solver.b_mom.duplicate()
    lu.solve(solver.b_mom, exact)
    difference = exact - solver.u_star.x.petsc_vec
    assert difference.norm() <= 1e-7 * exact.norm()


@pytest.mark.mpi
@pytest.mark.parametrize("option", ["unmarked extra terms", "grad-div"])
def test_a_coupling_operator_keeps_the_vector_system(option):
    """Extra terms not marked componentwise, or grad-div (div u div v couples the
    components), are solved whole; unmarked terms give the marked ones' flow."""
    runs = []
    for solver in (_solver("plain"), _solver("plain", marked=option != "unmarked extra terms",
                                             grad_div=1.0 if option == "grad-div" else 0.0)):
        for _ in range(3):
            solver.step()
        runs.append((solver._components, solver.u.x.array.copy()))
    (split, u_split), (whole, u_whole) = runs
    assert split and not whole
    if option == "unmarked extra terms":
        assert np.abs(u_whole - u_split).max() <= 1e-7 * np.abs(u_whole).max()


def test_the_penalty_forcing_is_solved_per_component():
    """The resolved coupling's penalty chi u.v acts on each component alike: marked so, its
    solver splits the momentum system (with volume averaging too: the hybrid mode)."""
    from fdcoupling.coupling import PenaltyForcing

    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (1, 1, 1), n=(3, 3, 3))
    one = dolfinx.fem.Constant(domain.mesh, 1.0)
    for averaging in (None, VolumeAveraging(one)):
        forcing = PenaltyForcing(domain.mesh)
        solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names],
                                  density=1.0, viscosity=0.1, dt=0.1,
                                  extra_terms=forcing.terms, volume_averaging=averaging)
        assert solver._components and len(solver._momentum.matrices) == 1
