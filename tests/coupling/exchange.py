# SPDX-License-Identifier: MIT
"""The check the unresolved and hybrid tests share: the momentum the fluid loses to the
particles is what they gain, to round-off."""

import numpy as np
from mpi4py import MPI

from fdcoupling._dolfinx import dolfinx, ufl


def assert_exchange_balances(fields, solver, x, v, drag) -> None:
    """With a fluid velocity in ``solver.u`` (P1 vector), int beta u - beta v_s dx equals
    sum K_i (u_i - v_i) for the particles at ``x``, ``v`` deposited with ``drag``."""
    solver.u.interpolate(lambda p: np.vstack([np.sin(40 * p[1]), p[0] * p[2] * 300,
                                              np.cos(30 * p[0])]))
    solver.u.x.scatter_forward()
    u_i, _, _ = fields.fluid_at(x)
    beta, m = fields.exchange, fields.exchange_momentum
    fluid = np.array([MPI.COMM_WORLD.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(
        (beta * solver.u[k] - m[k]) * ufl.dx)), op=MPI.SUM) for k in range(3)])
    particles = (drag[:, None] * (u_i - v)).sum(axis=0)
    assert np.allclose(fluid, particles, rtol=1e-11, atol=1e-14 * np.abs(particles).max())
