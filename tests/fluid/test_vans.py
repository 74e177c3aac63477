# SPDX-License-Identifier: MIT
"""The volume-averaged solver: the plain solver where eps = 1, the exact Brinkman channel
with an exchange term, and (tests/verify) the orders of a manufactured solution."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.fluid import NoSlip, ProjectionSolver, Velocity, VolumeAveraging


def _taylor_green(x):
    return np.vstack([-np.cos(np.pi * x[0]) * np.sin(np.pi * x[1]),
                      np.sin(np.pi * x[0]) * np.cos(np.pi * x[1])])


@pytest.mark.mpi
def test_a_fluid_fraction_of_one_is_the_incompressible_solver():
    runs = []
    for averaging in (False, True):
        domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=1 / 8)
        one = dolfinx.fem.Constant(domain.mesh, 1.0)
        solver = ProjectionSolver(
            domain, [Velocity(n, lambda x, t: _taylor_green(x)) for n in domain.boundary_names],
            density=1.0, viscosity=0.05, dt=0.02,
            volume_averaging=VolumeAveraging(one) if averaging else None)
        solver.set_initial(u0=_taylor_green)
        for _ in range(5):
            solver.step()
        runs.append(solver.u.x.array.copy())
    assert np.allclose(runs[1], runs[0], rtol=1e-9, atol=1e-12)


def _brinkman_error(n: int, mu: float, beta: float, G: float, eps: float = 1.0,
                    model: str = "A", reference: str | None = None) -> float:
    # model A: eps mu u'' - beta u = -G; model B: mu u'' - beta u = -G (the run in
    # ``model``, measured against the exact channel of ``reference``, default the same)
    k = np.sqrt(beta / (mu * (eps if (reference or model) == "A" else 1.0)))

    def exact(x):
        u = G / beta * (1 - np.cosh(k * (x[1] - 0.5)) / np.cosh(k / 2))
        return np.vstack([u, np.zeros_like(u)])

    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=1 / n)
    mesh = domain.mesh
    averaging = VolumeAveraging(dolfinx.fem.Constant(mesh, eps),
                                exchange=dolfinx.fem.Constant(mesh, beta), model=model)
    bcs = [Velocity(name, lambda x, t: exact(x), time_dependent=False)
           for name in domain.boundary_names]
    solver = ProjectionSolver(domain, bcs, density=1.0, viscosity=mu, dt=0.05,
                              body_force=[G, 0.0], volume_averaging=averaging)
    for _ in range(40):  # from rest to the steady state (decay rate beta / rho + pi^2 nu)
        solver.step()
    x = ufl.SpatialCoordinate(mesh)
    u_ex = ufl.as_vector([G / beta * (1 - ufl.cosh(k * (x[1] - 0.5)) / np.cosh(k / 2)), 0.0])
    dx = ufl.dx(metadata={"quadrature_degree": 8})
    e2, n2 = (MPI.COMM_WORLD.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(f * dx)))
              for f in (ufl.inner(solver.u - u_ex, solver.u - u_ex), ufl.inner(u_ex, u_ex)))
    return float(np.sqrt(e2 / n2))


@pytest.mark.mpi
def test_the_exchange_term_gives_the_brinkman_channel():
    # steady flow between plates y = 0, 1 driven by G and held back by a drag beta (u - 0):
    # mu u'' - beta u = -G, u = G / beta (1 - cosh(k (y - 1/2)) / cosh(k / 2)), k^2 = beta / mu
    coarse, fine = (_brinkman_error(n, 0.1, 10.0, 1.0) for n in (8, 16))
    assert fine < 5e-4
    assert np.log2(coarse / fine) > 2.5  # P2: third order (measured 2.9)


@pytest.mark.parametrize("model", ["A", "B"])
def test_each_model_weights_the_viscous_stress_as_it_says(model):
    # at eps = 1/2 the two forms give different channels: the boundary layer's
    # k^2 = beta / (eps mu) in model A and beta / mu in model B; each must be exact to
    # third order, and the other model's profile is far off
    coarse, fine = (_brinkman_error(n, 0.1, 10.0, 1.0, eps=0.5, model=model) for n in (8, 16))
    assert fine < 1e-3
    assert np.log2(coarse / fine) > 2.5
    other = "B" if model == "A" else "A"
    assert _brinkman_error(8, 0.1, 10.0, 1.0, eps=0.5, model=model, reference=other) > 0.01


def test_bad_volume_averaging_options_are_refused():
    from fdcoupling.errors import InputError

    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=1 / 4)
    one = dolfinx.fem.Constant(domain.mesh, 1.0)
    bcs = [NoSlip(n) for n in domain.boundary_names]
    with pytest.raises(InputError, match=r"model must be one of \['A', 'B'\], got 'C'"):
        ProjectionSolver(domain, bcs, density=1.0, viscosity=0.1, dt=0.1,
                         volume_averaging=VolumeAveraging(one, model="C"))
    with pytest.raises(InputError, match="grad_div must be a number >= 0"):
        ProjectionSolver(domain, bcs, density=1.0, viscosity=0.1, dt=0.1, grad_div=-1.0)


def test_update_needs_volume_averaging():
    from fdcoupling.errors import InputError

    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=1 / 4)
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=0.1, dt=0.1)
    with pytest.raises(InputError, match="no volume averaging"):
        solver.update_fluid_fraction()
