# SPDX-License-Identifier: MIT
"""Slip walls: no normal velocity, no shear. Between two slip walls a uniform inflow stays
uniform (with no-slip walls it would not), and a curved slip boundary is refused."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, Outflow, ProjectionSolver, Slip, Velocity


def _channel(walls):
    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (2.0, 1.0), h=0.2)
    inflow = Velocity("left", lambda x, t: np.vstack([np.ones(x.shape[1]),
                                                      np.zeros(x.shape[1])]))
    solver = ProjectionSolver(domain, [inflow, Outflow("right"), walls("bottom"),
                                       walls("top")], density=1.0, viscosity=0.1, dt=0.1)
    solver.set_initial(lambda x: np.vstack([np.ones(x.shape[1]), np.zeros(x.shape[1])]))
    for _ in range(10):
        solver.step()
    u = solver.u.x.array.reshape(-1, 2)
    local = float(np.max(np.abs(u - [1.0, 0.0]), initial=0.0))
    return MPI.COMM_WORLD.allreduce(local, op=MPI.MAX)


@pytest.mark.mpi
def test_uniform_flow_between_slip_walls_stays_uniform():
    assert _channel(Slip) < 1e-6
    assert _channel(NoSlip) > 0.1  # the walls hold the flow back: a profile develops


def test_a_curved_slip_boundary_is_refused():
    domain = meshing.tube(MPI.COMM_WORLD, 0.5, 1.0, 0.4)
    with pytest.raises(InputError, match="not a plane normal to x, y or z"):
        ProjectionSolver(domain, [Slip("wall"), Outflow("outlet"), NoSlip("inlet")],
                         density=1.0, viscosity=0.1, dt=0.1)
