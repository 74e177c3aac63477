# SPDX-License-Identifier: MIT
"""Unresolved coupling: the fields conserve the particles' volume and exchange momentum
without loss, the fluid fraction stays bounded and says how far it was, the step refuses
what it cannot do, and a settling sphere reaches its closure's terminal velocity."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling.unresolved.drag import terminal_velocity
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.walls import box_walls
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, ProjectionSolver

from .exchange import assert_exchange_balances

L = 0.04
D = 2e-3
METHODS = ["centroid", "divided-volume", "kernel", "diffusion"]


def _setup(method, n=6, **options):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (L, L, L), n=(n, n, n))
    fields = PhaseFields(domain.mesh, D, coarse_graining=method, **options)
    solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                              density=1000.0, viscosity=1e-3, dt=0.01, elements="P1/P1",
                              volume_averaging=fields.volume_averaging)
    return domain, fields, solver


def _cloud(n=30, seed=3):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.1 * L, 0.9 * L, (n, 3)), rng.uniform(-0.01, 0.01, (n, 3))


@pytest.mark.mpi
@pytest.mark.parametrize("method", METHODS)
def test_volume_is_conserved_and_momentum_exchanged_without_loss(method):
    domain, fields, solver = _setup(method)
    fields.attach(solver)
    x, v = _cloud()
    volume = np.full(len(x), np.pi * D**3 / 6)
    drag = np.linspace(1e-3, 3e-3, len(x))
    fields.deposit(x, volume, drag, v)
    assert fields.solid_volume() == pytest.approx(volume.sum(), rel=1e-12)
    # what the fluid loses, int beta u - beta v_s dx, the particles gain: sum K (u_i - v_i)
    assert_exchange_balances(fields, solver, x, v, drag)


def test_the_fluid_fraction_is_bounded_and_its_extremes_reported():
    # PCM with particles larger than the tetrahedra: a solid fraction above one
    _, fields, _ = _setup("centroid", n=12)
    x = np.array([[0.02, 0.02, 0.02], [0.0201, 0.02, 0.0199]])
    fields.deposit(x, np.full(2, 4 * np.pi * D**3 / 6), np.zeros(2), np.zeros((2, 3)))
    assert fields.extremes.minimum < 0.0 and fields.extremes.bounded > 0
    assert fields.fraction.x.array.min() >= fields.min_fluid_fraction
    assert fields.fraction.x.array.max() <= 1.0
    # the same particles by diffusion stay well inside (0, 1]: nothing bounded
    _, smooth, _ = _setup("diffusion", n=12)
    smooth.deposit(x, np.full(2, 4 * np.pi * D**3 / 6), np.zeros(2), np.zeros((2, 3)))
    assert smooth.extremes.bounded == 0 and 0.9 < smooth.extremes.minimum < 1.0


def test_bad_set_ups_are_refused_with_what_to_change():
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (L, L, L), n=(4, 4, 4))
    with pytest.raises(InputError, match="smaller than the particles' diameter"):
        PhaseFields(domain.mesh, D, bandwidth=0.5 * D)
    with pytest.raises(InputError, match="unknown coarse graining"):
        PhaseFields(domain.mesh, D, coarse_graining="nope")
    domain, fields, solver = _setup("diffusion", n=4)
    p = Particles.create([[0.02, 0.02, 0.02]], D / 2, 2500.0)
    with pytest.raises(InputError, match="fluid_density"):
        UnresolvedStep(solver, DEM(p.copy(), [Material(1e6)]), fields)
    with pytest.raises(InputError, match="unknown drag closure"):
        UnresolvedStep(solver, DEM(p.copy(), [Material(1e6)], fluid_density=1000.0), fields,
                       drag="nope")
    big = Particles.create([[0.02, 0.02, 0.02]], 0.011, 2500.0)  # 2.2 cells of 0.01
    with pytest.raises(InputError, match="resolved mode"):
        UnresolvedStep(solver, DEM(big, [Material(1e6)], fluid_density=1000.0), fields)
    with pytest.raises(InputError, match="model must be one of"):
        PhaseFields(domain.mesh, D, model="C")
    model_b = PhaseFields(domain.mesh, D, model="B")
    with pytest.raises(InputError, match="leave 'pressure-gradient' out of the forces"):
        UnresolvedStep(solver, None, model_b, particles=p.copy(), forces=["pressure-gradient"])


#: Lethe's unresolved sedimentation: d = 2 mm, rho_p = 1200 in rho = 1115.6, nu = 1.77e-6
SPHERE, DENSITY, FLUID, NU = 2e-3, 1200.0, 1115.6, 1.77e-6
WEIGHT = (DENSITY - FLUID) * 9.81 * np.pi * SPHERE**3 / 6


def _one_sphere(height, dt, z0, forces=None):
    """Lethe's sphere at height z0 in a closed 0.02 m wide column of 4 cells across."""
    width = 0.02
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (width, width, height),
                         n=(4, 4, round(4 * height / width)))
    fields = PhaseFields(domain.mesh, SPHERE)
    solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                              density=FLUID, viscosity=FLUID * NU, dt=dt, elements="P1/P1",
                              volume_averaging=fields.volume_averaging)
    p = Particles.create([[width / 2, width / 2, z0]], SPHERE / 2, DENSITY)
    dem = DEM(p, [Material(1e6)], walls=box_walls((0, 0, 0), (width, width, height)),
              fluid_density=FLUID)
    return p, dem, UnresolvedStep(solver, dem, fields, forces=forces)


@pytest.mark.mpi
def test_a_sphere_settles_at_its_closures_terminal_velocity():
    terminal = terminal_velocity("di-felice", SPHERE, DENSITY, FLUID, FLUID * NU, 9.81)
    p, _, step = _one_sphere(0.04, 0.02, 0.035)
    assert step.relaxation_time == pytest.approx(DENSITY * SPHERE**2 / (18 * FLUID * NU))
    for _ in range(20):
        step.step()
    assert -p.v[0, 2] == pytest.approx(terminal, rel=0.01)
    # at terminal velocity the force held for the DEM carries the buoyant weight
    assert step.hydro_force[0, 2] == pytest.approx(WEIGHT, rel=0.01)


@pytest.mark.parametrize("forces", [None, ("pressure-gradient", "virtual-mass")])
def test_a_sphere_resting_on_the_bottom_presses_with_its_buoyant_weight(forces):
    """The drag and added mass taken implicitly act on the velocity change the sphere had:
    held still by the bottom it presses with its whole buoyant weight, not with that
    divided by 1 + (dt K + m_a) / m (dt = 0.37 relaxation times here: 0.74 of it, 0.55
    with the added mass)."""
    p, dem, step = _one_sphere(0.02, 0.05, 0.999 * SPHERE / 2, forces)
    for _ in range(40):
        step.step()
    assert np.abs(p.v[0]).max() < 1e-6
    load = -dem.wall_force[:, 2].sum() + step.hydro_force[0, 2]
    assert load == pytest.approx(WEIGHT, rel=1e-3)
