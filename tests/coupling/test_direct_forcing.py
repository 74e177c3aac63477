# SPDX-License-Identifier: MIT
"""The direct forcing leaves alone the dofs a boundary condition fixes and the fluid
between two particles closer than a cell (as the penalty forcing does)."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling import DirectForcing, RigidBodies
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, ProjectionSolver

N = 16
H = 1.0 / N


def _forced(centres, indicator="smoothed"):
    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), (N, N))
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=1.0, dt=1e-3)
    forcing = DirectForcing(solver, indicator=indicator, width=1.0)
    n = len(centres)
    x = np.zeros((n, 3))
    x[:, :2] = centres
    v = np.tile([1.0, 0.0, 0.0], (n, 1))
    forcing.update(RigidBodies(x, v, np.zeros((n, 3)), np.full(n, 0.15)))
    solver.u_star.x.array[:] = 0.0
    forcing(solver)
    u = solver.u_star.x.array.reshape(-1, 2)[:, 0]
    return solver, forcing, u, forcing.locator.points


def test_no_forcing_at_no_slip_dofs_next_to_a_particle():
    solver, forcing, u, pts = _forced([[0.5, 0.16]])  # 0.16 H from the bottom
    fixed = solver.prescribed_velocity_dofs()
    near = fixed & (np.linalg.norm(pts - [0.5, 0.16], axis=1) < 0.15 + H)
    assert MPI.COMM_WORLD.allreduce(int(near.sum())) > 0  # the band reaches the wall
    assert np.all(u[fixed] == 0.0)
    inside = np.linalg.norm(pts - [0.5, 0.16], axis=1) < 0.05
    assert np.allclose(u[inside], 1.0)


def test_no_forcing_between_two_particles_closer_than_a_cell():
    gap = 0.2 * H
    a, b = [0.5 - 0.15 - gap / 2, 0.5], [0.5 + 0.15 + gap / 2, 0.5]
    _, _, u, pts = _forced([a, b])
    between = np.linalg.norm(pts - [0.5, 0.5], axis=1) < 0.5 * H
    assert MPI.COMM_WORLD.allreduce(int(between.sum())) > 0
    assert np.all(u[between] == 0.0)
    for centre in (a, b):
        assert np.allclose(u[np.linalg.norm(pts - centre, axis=1) < 0.05], 1.0)


@pytest.mark.mpi
def test_in_a_volume_averaged_fluid_the_force_is_the_fluid_momentum_the_correction_moves():
    """The fluid's momentum is rho eps u there: F = -(rho a0/dt) int eps du_h dx and
    T = -(rho a0/dt) int eps (x - X) x du_h dx for the correction du_h (a fraction that
    varies across the forcing's band, P1 like the velocity; a0 = 3/2 of BDF2 after the
    first step: the correction is a change of the momentum solve's unknown)."""
    from fdcoupling._dolfinx import dolfinx, ufl
    from fdcoupling.fluid import VolumeAveraging

    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), (N, N))
    eps = dolfinx.fem.Function(dolfinx.fem.functionspace(domain.mesh, ("Lagrange", 1)))
    eps.interpolate(lambda x: 0.55 + 0.4 * x[0] * x[1])
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=2.0,
                              viscosity=1.0, dt=1e-3, elements="P1/P1",
                              volume_averaging=VolumeAveraging(eps))
    forcing = DirectForcing(solver, indicator="smoothed", width=1.0)
    for _ in range(2):  # a liquid at rest; BDF2 from the second step
        solver.step()
    assert solver.time_coefficient == 1.5
    X = np.array([[0.45, 0.55, 0.0]])
    forcing.update(RigidBodies(X, np.array([[1.0, -0.5, 0.0]]), np.array([[0, 0, 3.0]]),
                               np.array([0.2])))
    solver.u_star.interpolate(lambda x: np.vstack([np.sin(3 * x[1]), x[0] * x[1]]))
    before = solver.u_star.copy()
    forcing(solver)
    du = solver.u_star - before
    x = ufl.SpatialCoordinate(domain.mesh)
    scale = -solver.density * 1.5 / solver.dt

    def integral(expr):
        return MPI.COMM_WORLD.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(
            expr * ufl.dx)), op=MPI.SUM)

    force = [scale * integral(eps * du[k]) for k in range(2)]
    torque = scale * integral(eps * ((x[0] - X[0, 0]) * du[1] - (x[1] - X[0, 1]) * du[0]))
    assert abs(force[0]) > 1.0 and abs(torque) > 0.01
    np.testing.assert_allclose(forcing.force[0, :2], force, rtol=1e-10)
    assert forcing.torque[0, 2] == pytest.approx(torque, rel=1e-10)


@pytest.mark.parametrize("iterations", [0, 1.5])
def test_iterations_below_one_or_fractional_are_refused(iterations):
    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), (4, 4))
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names], density=1.0,
                              viscosity=1.0, dt=1e-3)
    with pytest.raises(InputError, match="iterations must be an integer >= 1"):
        DirectForcing(solver, iterations=iterations)


def test_the_stokes_drag_of_the_direct_forcing_improves_with_its_iterations():
    """The stokes-drag-2d disk at d/h = 8, nu dt / h^2 = 0.5: the explicit correction's
    drag is low (the implicit momentum solve lets the fluid inside the disk accelerate
    freely, so the viscous stress at its surface comes out smaller); each further
    iteration feeds the correction back as a source. Measured -18.5 % with one, -7.8 %
    with three (without BDF2's a0 in the force it was -46 %)."""
    from fdcoupling.verify import stokes_drag

    errors = []
    for iterations in (1, 3):
        h = 2 * stokes_drag.R1 / 8
        drag, *_ = stokes_drag.stokes_drag_2d_run(
            MPI.COMM_WORLD, 8, u=1e-2, dt=0.5 * h * h * stokes_drag.RHO / stokes_drag.MU,
            forcing_options={"kind": "direct", "iterations": iterations})
        errors.append(drag / stokes_drag.exact_2d(1e-2, 0.0)[0] - 1.0)
    assert -0.25 < errors[0] < -0.1
    assert -0.1 < errors[1] < 0.0
