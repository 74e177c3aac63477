# SPDX-License-Identifier: MIT
"""Hybrid coupling: the classification and its refusals, the small particles' fields kept
out of the large ones without losing volume or momentum, and the two limits (no small
particles: the resolved step; no large ones: the unresolved step)."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling.base import SMOOTH_COARSE_GRAININGS
from fdcoupling.coupling.hybrid import HybridStep, classify
from fdcoupling.coupling.resolved.direct import DirectForcing
from fdcoupling.coupling.resolved.penalty import PenaltyForcing
from fdcoupling.coupling.step import CoupledStep
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.packing import lattice
from fdcoupling.dem.walls import box_walls
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, ProjectionSolver

from .exchange import assert_exchange_balances

L = 0.04
D = 2e-3
METHODS = ["centroid", "divided-volume", "kernel", "diffusion"]


def test_particles_are_classified_by_their_size_against_the_cells():
    d = np.array([1.0, 0.1, 0.05])
    classes = classify(d, np.array([0.2, 0.2, 0.2]), smallest_cell=0.1)
    assert classes.resolved.tolist() == [True, False, False]
    assert np.allclose(classes.cells_per_diameter, [5.0, 0.5, 0.25])
    lines = classes.lines(np.array([1.0, 0.1, 0.1]))
    assert lines == ["d = 0.1: 2 unresolved (1 smallest cells per diameter, <= 2)",
                     "d = 1: 1 resolved (5 cells per diameter or more, >= 4)"]
    # on a following mesh the resolved ones get the size it is asked for, not yet measured
    followed = classify(d, np.array([0.2, 0.2, 0.2]), smallest_cell=0.1, refined=8.0)
    assert followed.resolved.tolist() == [True, False, False]
    assert followed.lines(d)[-1] == "d = 1: 1 resolved (d / 8 asked of the following mesh, >= 4)"


def test_a_particle_between_the_modes_is_refused_with_both_ways_out():
    with pytest.raises(InputError) as err:
        classify(np.array([1.0, 0.6]), np.array([0.2, 0.2]), smallest_cell=0.2)
    message = str(err.value)
    assert "particle 1 (d = 0.6) is neither resolved nor unresolved" in message
    assert "3.00 cells per diameter" in message and "h <= 0.15" in message
    assert "h >= 0.3" in message


def _fields(method, n=6):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (L, L, L), n=(n, n, n))
    fields = PhaseFields(domain.mesh, D, coarse_graining=method)
    solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                              density=1000.0, viscosity=1e-3, dt=0.01, elements="P1/P1",
                              volume_averaging=fields.volume_averaging)
    return fields, solver


@pytest.mark.mpi
@pytest.mark.parametrize("method", METHODS)
def test_fields_kept_out_of_a_large_particle_conserve_volume_and_momentum(method):
    fields, solver = _fields(method)
    fields.attach(solver)
    centre, radius = np.array([[0.5 * L, 0.5 * L, 0.45 * L]]), np.array([0.22 * L])
    rng = np.random.default_rng(3)
    x = rng.uniform(0.05 * L, 0.95 * L, (60, 3))
    x = x[np.linalg.norm(x - centre, axis=1) > radius[0] + D / 2][:30]
    v = rng.uniform(-0.01, 0.01, x.shape)
    volume = np.full(len(x), np.pi * D**3 / 6)
    drag = np.linspace(1e-3, 3e-3, len(x))
    fields.deposit(x, volume, drag, v)
    leaked = fields.method.integral(np.where(_inside(fields, centre, radius),
                                             fields.solid.x.array, 0.0))
    fields.exclude(centre, radius)
    fields.deposit(x, volume, drag, v)
    if method in SMOOTH_COARSE_GRAININGS:  # without the exclusion the kernel leaks inside
        assert leaked > 0.01 * volume.sum()
    assert fields.solid_volume() == pytest.approx(volume.sum(), rel=1e-12)
    inside = _inside(fields, centre, radius)
    assert np.all(fields.solid.x.array[inside] == 0.0)
    assert np.all(fields.exchange.x.array[inside] == 0.0)
    # the fluid reads stay the deposit's adjoint: what the fluid loses the particles gain
    assert_exchange_balances(fields, solver, x, v, drag)


def _inside(fields, centre, radius):
    coords = fields.method.space.tabulate_dof_coordinates()
    return np.linalg.norm(coords - centre, axis=1) < radius[0]


def _sphere_box(comm=MPI.COMM_WORLD):
    """A 1 x 1 x 1.5 box of 1/8 cubes (sizes 0.177): a sphere of d = 0.75 has 4.2 cells
    across."""
    return meshing.box(comm, (0, 0, 0), (1.0, 1.0, 1.5), n=(8, 8, 12))


def _solver(domain, forcing=None, fields=None):
    return ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                            density=1.0, viscosity=0.05, dt=0.02,
                            extra_terms=forcing.terms if forcing is not None else None,
                            volume_averaging=(fields.volume_averaging if fields is not None
                                              else None))


def _dem(x, radius, density):
    return DEM(Particles.create(x, radius, density), [Material(1e5)],
               walls=box_walls((0, 0, 0), (1.0, 1.0, 1.5)), gravity=(0, 0, -1.0),
               fluid_density=1.0)


@pytest.mark.parametrize("kind", ["penalty", "direct"])
def test_without_small_particles_the_hybrid_step_is_the_resolved_one(kind):
    runs = []
    for hybrid in (False, True):
        domain = _sphere_box()
        fields = PhaseFields(domain.mesh, 0.1) if hybrid else None
        if kind == "penalty":
            forcing = PenaltyForcing(domain.mesh)
            solver = _solver(domain, forcing, fields)
        else:  # made after the solver: it corrects the tentative velocity
            solver = _solver(domain, None, fields)
            forcing = DirectForcing(solver)
        dem = _dem([[0.55, 0.5, 0.9]], 0.375, 1.5)
        dem.particles.v[0, 0] = 0.05  # closing on the side wall 0.075 away: a film
        if hybrid:
            step = HybridStep(solver, dem, forcing, fields, resolved=np.array([True]))
        else:
            step = CoupledStep(solver, dem, forcing)
        assert dem.models.lubrication and dem.interactions.lubrication_range > 0.075
        for _ in range(4):
            step.step()
        runs.append((dem.particles.x.copy(), dem.particles.v.copy(), solver.u.x.array.copy()))
    assert runs[0][1][0, 2] < -1e-3  # it sinks
    for a, b in zip(*runs, strict=True):
        # the same flow up to the solvers' tolerances (the fluid fraction 1 is a field)
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9 * np.abs(a).max())


def test_without_large_particles_the_hybrid_step_is_the_unresolved_one():
    x = lattice((0.2, 0.2, 0.3), (0.8, 0.8, 1.2), 0.15)
    runs = []
    for hybrid in (False, True):
        domain = _sphere_box()
        fields = PhaseFields(domain.mesh, 0.05)
        forcing = PenaltyForcing(domain.mesh) if hybrid else None
        solver = _solver(domain, forcing, fields)
        dem = _dem(x, 0.025, 3.0)
        if hybrid:
            step = HybridStep(solver, dem, forcing, fields, resolved=np.zeros(len(x), bool))
        else:
            step = UnresolvedStep(solver, dem, fields)
        for _ in range(4):
            step.step()
        runs.append((dem.particles.x.copy(), dem.particles.v.copy(), solver.u.x.array.copy()))
    assert np.mean(runs[0][1][:, 2]) < -1e-3
    for a, b in zip(*runs, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-13 * np.abs(a).max())


def test_the_hybrid_step_refuses_what_it_cannot_do():
    domain = _sphere_box()
    forcing = PenaltyForcing(domain.mesh)
    fields = PhaseFields(domain.mesh, 0.05)
    solver = _solver(domain, forcing, fields)
    dem = _dem([[0.5, 0.5, 0.9], [0.1, 0.1, 0.2]], [0.375, 0.025], 1.5)
    with pytest.raises(InputError, match="one resolved flag per particle"):
        HybridStep(solver, dem, forcing, fields, resolved=np.array([True]))
    with pytest.raises(InputError, match="only resolved particles can be held"):
        HybridStep(solver, dem, forcing, fields, resolved=np.array([True, False]),
                   held=np.array([False, True]))
    with pytest.raises(InputError, match="give a DEM"):
        HybridStep(solver, None, forcing, fields, resolved=np.array([True, False]))
