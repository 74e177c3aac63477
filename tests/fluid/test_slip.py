# SPDX-License-Identifier: MIT
"""Slip walls: no normal velocity, no shear. Between two slip walls a uniform inflow stays
uniform (with no-slip walls it would not), on planes normal to an axis (strongly) and on
oblique and curved walls (Nitsche); a liquid at rest behind curved slip walls stays at
rest under gravity, its pressure hydrostatic."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.fluid.projection import VolumeAveraging


def _max(comm, values) -> float:
    return comm.allreduce(float(np.max(np.abs(values), initial=0.0)), op=MPI.MAX)


def _channel(walls, angle: float = 0.0):
    """The largest departure from the uniform inflow after 10 steps along a 2 x 1 channel
    turned by ``angle`` (rad)."""
    domain = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (2.0, 1.0), h=0.2)
    c, s = np.cos(angle), np.sin(angle)
    x = domain.mesh.geometry.x
    x[:, :2] = x[:, :2] @ np.array([[c, s], [-s, c]])  # rows: x -> R x
    along = np.array([c, s])
    inflow = Velocity("left", lambda x, t: np.outer(along, np.ones(x.shape[1])))
    solver = ProjectionSolver(domain, [inflow, Outflow("right"), walls("bottom"),
                                       walls("top")], density=1.0, viscosity=0.1, dt=0.1)
    solver.set_initial(lambda x: np.outer(along, np.ones(x.shape[1])))
    for _ in range(10):
        solver.step()
    return _max(MPI.COMM_WORLD, solver.u.x.array.reshape(-1, 2) - along)


@pytest.mark.mpi
def test_uniform_flow_between_slip_walls_stays_uniform():
    assert _channel(Slip) < 1e-6
    assert _channel(NoSlip) > 0.1  # the walls hold the flow back: a profile develops


@pytest.mark.mpi
def test_uniform_flow_between_oblique_slip_walls_stays_uniform():
    """Nitsche's terms vanish on the exact solution: the same uniform flow as on walls
    normal to an axis, to the solvers' tolerance."""
    assert _channel(Slip, angle=np.pi / 6) < 1e-6
    assert _channel(NoSlip, angle=np.pi / 6) > 0.1


def _at_rest(domain, walls, gravity, volume_averaging=None, steps=20):
    """A liquid at rest in ``domain`` (rho = 1000, mu = 1e-3, dt = 0.01) under ``gravity``:
    the largest speed of the last step (the first steps, with a pressure still short of the
    hydrostatic one, move the liquid along the walls as a projection does on any wall)
    and the error of the pressure against rho eps g . x
    (model A: the fluid's weight eps rho g carried by eps grad p), relative to the largest
    hydrostatic difference."""
    rho, comm = 1000.0, domain.mesh.comm
    eps = 1.0 if volume_averaging is None else float(volume_averaging.fraction.value)
    weight = rho * np.asarray(gravity) * (eps if volume_averaging is not None else 1.0)
    solver = ProjectionSolver(domain, walls, density=rho, viscosity=1e-3, dt=0.01,
                              body_force=weight, volume_averaging=volume_averaging)
    speeds = []
    for _ in range(steps):
        solver.step()
        speeds.append(_max(comm, solver.u.x.array))
    # model A: eps grad p = eps rho g, so p = rho g . x up to a constant
    x = solver.Q.tabulate_dof_coordinates()[:, :domain.mesh.geometry.dim]
    exact = rho * x @ np.asarray(gravity)
    error = solver.p.x.array - exact
    n = comm.allreduce(len(error), op=MPI.SUM)
    error -= comm.allreduce(float(error.sum()), op=MPI.SUM) / n
    spread = (comm.allreduce(float(exact.max(initial=-np.inf)), op=MPI.MAX)
              - comm.allreduce(float(exact.min(initial=np.inf)), op=MPI.MIN))
    return speeds[-1], _max(comm, error) / spread


@pytest.mark.mpi
@pytest.mark.parametrize("averaged", [False, True])
def test_a_liquid_in_a_disk_with_slip_walls_stays_at_rest_under_gravity(averaged):
    """The wall holds the weight that pushes the liquid against it: without the pressure's
    wall term the liquid would run out through the wall (u . n = 0 weakly only) at about
    the speed of the free fall's first step, g dt = 0.1 m/s."""
    domain = meshing.disk(MPI.COMM_WORLD, 0.5, 0.08)
    va = None
    if averaged:
        va = VolumeAveraging(dolfinx.fem.Constant(domain.mesh, 0.6))
    speed, pressure = _at_rest(domain, [Slip("wall")], (0.0, -9.81), va)
    assert speed < 2e-3  # measured 5.8e-4 (4.8e-4 behind a no-slip wall)
    assert pressure < 1e-5  # measured 1e-7


@pytest.mark.mpi
def test_a_liquid_in_a_closed_tube_stays_at_rest_under_a_sideways_gravity():
    """The faceted wall's normal is not the nodes' (at which u . n = 0 is asked): the
    pressure differs from the hydrostatic one by less than a no-slip wall's does, and the
    liquid moves no more."""
    domain = meshing.tube(MPI.COMM_WORLD, 0.5, 1.0, 0.2)
    ends = [NoSlip("inlet"), NoSlip("outlet")]
    speed, pressure = _at_rest(domain, [Slip("wall"), *ends], (9.81, 0.0, 0.0), steps=10)
    held_speed, held_pressure = _at_rest(domain, [NoSlip("wall"), *ends], (9.81, 0.0, 0.0),
                                         steps=10)
    assert speed < held_speed  # measured 0.0114 and 0.0142 after 10 steps
    assert pressure < held_pressure  # 0.0059 and 0.025


def test_uniform_flow_through_a_tube_with_a_slip_wall_converges_to_uniform():
    """On the faceted wall of a tube a plug flow is not exact; it converges as h -> 0
    (with no-slip walls a boundary layer grows instead)."""
    errors = []
    for h in (0.4, 0.2):
        domain = meshing.tube(MPI.COMM_WORLD, 0.5, 2.0, h)
        plug = Velocity("inlet", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                          np.ones(x.shape[1])]))
        solver = ProjectionSolver(domain, [plug, Outflow("outlet"), Slip("wall")],
                                  density=1.0, viscosity=0.01, dt=0.1)
        solver.set_initial(lambda x: np.vstack([np.zeros((2, x.shape[1])),
                                                np.ones(x.shape[1])]))
        for _ in range(10):
            solver.step()
        errors.append(_max(MPI.COMM_WORLD, solver.u.x.array.reshape(-1, 3) - [0, 0, 1]))
    # measured 0.22 and 0.054 (with the facets' own normals: 1.03 and 0.73, locked)
    assert errors[1] < 0.35 * errors[0]
    assert errors[1] < 0.1


def test_a_boundary_force_the_residual_does_not_hold_is_refused():
    """boundary_force's residual has the plain equations' terms: on a weak slip wall (its
    Nitsche terms) and with volume averaging it would not be the consistent force."""
    disk = meshing.disk(MPI.COMM_WORLD, 0.5, 0.2)
    solver = ProjectionSolver(disk, [Slip("wall")], density=1.0, viscosity=0.1, dt=0.1)
    with pytest.raises(InputError, match="Nitsche slip or backflow"):
        solver.boundary_force("wall")
    box = meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=0.25)
    averaged = ProjectionSolver(box, [NoSlip(b) for b in ("left", "right", "bottom", "top")],
                                density=1.0, viscosity=0.1, dt=0.1, volume_averaging=(
                                    VolumeAveraging(dolfinx.fem.Constant(box.mesh, 0.6))))
    with pytest.raises(InputError, match="volume averaging"):
        averaged.boundary_force("left")
