# SPDX-License-Identifier: MIT
"""The direct forcing leaves alone the dofs a boundary condition fixes and the fluid
between two particles closer than a cell (as the penalty forcing does)."""

import numpy as np
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling import DirectForcing, RigidBodies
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
