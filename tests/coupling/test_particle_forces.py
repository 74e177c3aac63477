# SPDX-License-Identifier: MIT
"""The fluid forces on unresolved particles besides drag: each closure against its
formula's limit, the fluid quantities they read at the particles exactly for fields the
mesh represents exactly, the virtual mass as implicit inertia, and bad names refused."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling.unresolved import forces
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, ProjectionSolver

RHO, MU, D = 1000.0, 1e-3, 1e-3
L = 0.04


def _state(slip, vorticity, d=D):
    n = len(slip)
    return forces.ForceState(np.full(n, np.pi * d**3 / 6), np.full(n, d), np.zeros((n, 3)),
                             np.asarray(slip, float), np.ones(n),
                             {"vorticity": np.asarray(vorticity, float)}, RHO, MU, 1e-3)


def test_saffman_mei_in_creeping_shear_is_saffmans_lift_toward_the_faster_fluid():
    # u = (G y, 0, 0): omega = curl u = (0, 0, -G); a sphere lagging by U (w = +U x) at
    # Re = U d / nu = 1e-4 feels Saffman's 6.46 mu a^2 U sqrt(G / nu) toward +y
    from fdcoupling.coupling.unresolved.forces import saffman_mei

    nu, shear = MU / RHO, 0.5
    speed = 1e-4 * nu / D
    lift = saffman_mei.force(_state([[speed, 0, 0]], [[0, 0, -shear]]))
    saffman = 6.46 * MU * (D / 2) ** 2 * speed * np.sqrt(shear / nu)
    assert lift[0, 1] == pytest.approx(saffman, rel=0.01)  # 1.61 vs Saffman's 1.615
    assert lift[0, 0] == 0 and lift[0, 2] == 0
    # a sphere ahead of the flow goes the other way; no slip or no shear: no lift
    assert saffman_mei.force(_state([[-speed, 0, 0]], [[0, 0, -shear]]))[0, 1] == pytest.approx(
        -lift[0, 1])
    assert np.all(saffman_mei.force(_state([[0, 0, 0], [speed, 0, 0]],
                                           [[0, 0, -shear], [0, 0, 0]])) == 0)


def test_mei_reduces_the_lift_at_finite_reynolds_numbers():
    from fdcoupling.coupling.unresolved.forces import saffman_mei

    nu, shear = MU / RHO, 20.0
    re = np.array([0.1, 5.0, 30.0, 100.0])
    slip = np.column_stack([re * nu / D, np.zeros(4), np.zeros(4)])
    lift = saffman_mei.force(_state(slip, np.tile([0, 0, -shear], (4, 1))))[:, 1]
    saffman = 1.61 * D**2 * RHO * np.sqrt(nu * shear) * slip[:, 0]
    ratio = lift / saffman
    assert np.all(np.diff(ratio) < 0) and ratio[0] > 0.95 and ratio[-1] < 0.3


def _solver(elements):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (L, L, L), n=(4, 4, 4))
    fields = PhaseFields(domain.mesh, 2e-3)
    solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                              density=RHO, viscosity=MU, dt=0.01, elements=elements,
                              volume_averaging=fields.volume_averaging)
    return fields, solver


@pytest.mark.mpi
def test_the_fluid_is_read_at_the_particles_exactly_where_the_mesh_holds_it():
    fields, solver = _solver("P2/P1")
    quantities = {}
    for name in ("pressure-gradient", "viscous-stress", "saffman-mei"):
        quantities.update(forces.make([name])[0][1].fields(solver))
    fields.attach(solver, quantities)
    x = np.array([[0.02, 0.02, 0.02], [0.015, 0.025, 0.018]])
    fields.deposit(x, np.full(2, 1e-9), np.zeros(2), np.zeros((2, 3)))
    shear, curvature, slope = 2.0, 300.0, 5.0
    # u = (G y + c y^2, 0, 0), p = a z: omega = (0, 0, -G - 2 c y), div tau = (2 c mu, 0, 0)
    solver.u.interpolate(lambda p: np.vstack([shear * p[1] + curvature * p[1] ** 2,
                                              0 * p[0], 0 * p[0]]))
    solver.p.interpolate(lambda p: slope * p[2])
    for f in (solver.u, solver.p):
        f.x.scatter_forward()
    values = fields.fluid_at(x).values
    assert np.allclose(values["pressure_gradient"], [0, 0, slope], rtol=1e-9, atol=1e-9)
    assert np.allclose(values["viscous_stress"], [2 * curvature * MU, 0, 0], rtol=1e-8,
                       atol=1e-12)
    # the vorticity is linear in y: its coarse-grained value is within the bandwidth's reach
    assert np.allclose(values["vorticity"][:, :2], 0, atol=1e-9)
    assert np.allclose(values["vorticity"][:, 2], -shear - 2 * curvature * x[:, 1], rtol=0.05)


def _first_velocity(names):
    fields, solver = _solver("P1/P1")
    p = Particles.create([[0.02, 0.02, 0.02]], D / 2, 1500.0)
    dem = DEM(p, [Material(1e6)], fluid_density=RHO)
    step = UnresolvedStep(solver, dem, fields, forces=names)
    k, dt = step.drag_coefficient[0], solver.dt
    step.step()
    return p.v[0, 2], k, dt, p.mass[0]


def test_virtual_mass_is_inertia_taken_implicitly():
    # from rest in fluid at rest: (m + m_a + dt K) v = dt W, W the buoyant weight; the
    # added mass m_a = rho V / 2 slows the start by (m + dt K) / (m + m_a + dt K)
    plain, k, dt, m = _first_velocity(["pressure-gradient"])
    added, _, _, _ = _first_velocity(["pressure-gradient", "virtual-mass"])
    m_a = 0.5 * RHO * m / 1500.0
    assert added / plain == pytest.approx((m + dt * k) / (m + m_a + dt * k), rel=1e-6)
    weight = -(m - RHO * m / 1500.0) * 9.81
    assert plain == pytest.approx(dt * weight / (m + dt * k), rel=1e-6)


def test_unknown_forces_and_unsupported_ones_are_refused():
    with pytest.raises(InputError, match="unknown particle force 'lift'.*saffman-mei"):
        forces.make(["pressure-gradient", "lift"])
    fields, solver = _solver("P1/P1")
    with pytest.raises(InputError, match="needs a P2 velocity"):
        forces.make(["viscous-stress"])[0][1].fields(solver)
    assert [name for name, _ in forces.make(["saffman-mei", "saffman-mei"])] == ["saffman-mei"]
    with pytest.raises(InputError, match="must be a vector"):
        fields.attach(solver, {"pressure": solver.p})
