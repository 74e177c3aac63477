# SPDX-License-Identifier: MIT
"""Distributed particles: each rank gives the phase fields only the particles it owns
(split across the ranks otherwise than the mesh is), and the fields and what the
particles read back are those of every particle on every rank, to round-off."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.coupling.routing import Route
from fdcoupling.coupling.unresolved.coarse_graining import OwnedCells
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import Material, Particles
from fdcoupling.dem.engine import make_dem
from fdcoupling.dem.lammps_engine import lammps_available
from fdcoupling.dem.walls import box_walls
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, ProjectionSolver

L = 0.04
D = 2e-3
NEEDS_LAMMPS = pytest.mark.skipif(not lammps_available(), reason="LAMMPS is not installed")


def _cloud(n=60, seed=5):
    rng = np.random.default_rng(seed)
    return (rng.uniform(0.05 * L, 0.95 * L, (n, 3)), rng.uniform(-0.01, 0.01, (n, 3)),
            np.linspace(1e-3, 3e-3, n))


def _owned(n, comm, split="interleaved"):
    """Rows a DEM rank might own: every size-th particle, so that a rank's particles lie
    all over the box, in cells of every rank; or all on the first rank (the others give
    and, where no particle lies in their cells, take none)."""
    if split == "first":
        return np.arange(n) if comm.rank == 0 else np.arange(0)
    return np.arange(comm.rank, n, comm.size)


@pytest.mark.mpi
def test_a_route_takes_each_particle_to_its_cells_rank_and_back():
    comm = MPI.COMM_WORLD
    domain = meshing.box(comm, (0, 0, 0), (L, L, L), n=(5, 5, 5))
    mesh = domain.mesh
    x, _, _ = _cloud()
    mine = _owned(len(x), comm)
    route = Route(OwnedCells(mesh, distributed=True), x[mine])
    assert comm.allreduce(len(route)) == len(x)
    owned = mesh.topology.index_map(mesh.topology.dim).size_local
    assert np.all((route.cells >= 0) & (route.cells < owned))
    tree = dolfinx.geometry.bb_tree(mesh, mesh.topology.dim)
    colliding = dolfinx.geometry.compute_colliding_cells(
        mesh, dolfinx.geometry.compute_collisions_points(tree, route.points), route.points)
    assert all(route.cells[i] in colliding.links(i) for i in range(len(route)))
    ids = mine.astype(float)[:, None] * np.ones((1, 2))
    assert np.array_equal(route.backward(route.forward(ids)), ids)  # the senders' order
    with pytest.raises(InputError, match="outside the fluid mesh"):
        Route(OwnedCells(mesh, distributed=True),
              np.array([[2 * L, 0.5 * L, 0.5 * L]]) if comm.rank == 0 else np.zeros((0, 3)))


@pytest.mark.mpi
def test_a_route_from_the_last_one_finds_what_a_route_from_scratch_finds():
    """Moved particles looked for where their cells were (most still are; some crossed
    into another cell or another rank's), also from a route of other rows (wrong guesses),
    with one rank's rows changed, and with none leaving its cell: the same ranks and cells
    as a search from scratch."""
    comm = MPI.COMM_WORLD
    mesh = meshing.box(comm, (0, 0, 0), (L, L, L), n=(5, 5, 5)).mesh
    locator = OwnedCells(mesh, distributed=True)
    rng = np.random.default_rng(8)
    x = rng.uniform(0.02 * L, 0.98 * L, (300, 3))
    mine = _owned(len(x), comm)
    first = Route(locator, x[mine])
    moved = np.clip(x + rng.normal(0.0, 0.05 * L, x.shape), 0.01 * L, 0.99 * L)
    shuffled = np.random.default_rng(comm.rank).permutation(len(mine))
    fewer = mine[:-1] if comm.rank == comm.size - 1 else mine
    nudged = x + 1e-6 * L  # every particle stays in its cell: the last route's rows
    for points, previous in [(moved[mine], first), (moved[mine][shuffled], first),
                             (moved[fewer], first), (nudged[mine], first)]:
        scratch, again = Route(locator, points), Route(locator, points, previous)
        assert np.array_equal(again.rank_of, scratch.rank_of)
        assert np.array_equal(again.cell_of, scratch.cell_of)
        assert np.array_equal(again.points, scratch.points)
        assert np.array_equal(again.cells, scratch.cells)
    crossed = np.count_nonzero(Route(locator, moved[mine]).rank_of != first.rank_of)
    if comm.size > 1:
        assert comm.allreduce(crossed) > 0  # some changed rank


@pytest.mark.mpi
@pytest.mark.parametrize("method", ["centroid", "diffusion"])
@pytest.mark.parametrize(("split", "count"), [("interleaved", 60), ("first", 60),
                                              ("first", 2)])
def test_distributed_particles_give_the_replicated_fields_and_reads(method, split, count):
    comm = MPI.COMM_WORLD
    domain = meshing.box(comm, (0, 0, 0), (L, L, L), n=(6, 6, 6))
    x, v, drag = _cloud(count)
    volume = np.full(len(x), np.pi * D**3 / 6)
    mine = _owned(len(x), comm, split)
    results = []
    for distributed in (False, True):
        fields = PhaseFields(domain.mesh, D, coarse_graining=method, distributed=distributed)
        solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                                  density=1000.0, viscosity=1e-3, dt=0.01,
                                  elements="P1/P1", volume_averaging=fields.volume_averaging)
        solver.u.interpolate(lambda p: np.stack([np.sin(50 * p[1]), p[0] * p[2] * 400,
                                                 np.cos(40 * p[0])]))
        fields.attach(solver, {"grad_p": ufl.grad(solver.u[0])})
        rows = mine if distributed else slice(None)
        fields.deposit(x[rows], volume[rows], drag[rows], v[rows], dt=0.01)
        read = fields.fluid_at(x[rows])
        results.append((fields, read))
    (whole, everywhere), (split, owned) = results
    for name in ("solid", "exchange", "exchange_momentum", "fraction"):
        a, b = getattr(whole, name).x.array, getattr(split, name).x.array
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(a).max()), name
    assert split.solid_volume() == pytest.approx(volume.sum(), rel=1e-12)
    assert split.extremes == pytest.approx(whole.extremes, rel=1e-12)
    for a, b in [(everywhere.velocity[mine], owned.velocity),
                 (everywhere.fraction[mine], owned.fraction),
                 (everywhere.values["grad_p"][mine], owned.values["grad_p"])]:
        assert np.allclose(a, b, rtol=1e-10, atol=1e-12 * np.abs(a).max(initial=1.0))
    assert comm.allreduce(float(np.abs(owned.velocity).max(initial=0.0)),
                          op=MPI.MAX) > 0.1  # a field that varies, read somewhere


@pytest.mark.mpi
def test_the_route_is_made_again_on_every_rank_when_one_ranks_particles_move():
    """Only the first rank has particles; they move and the others' (none) do not: every
    rank must make the new route (it is collective), or the run would hang."""
    comm = MPI.COMM_WORLD
    domain = meshing.box(comm, (0, 0, 0), (L, L, L), n=(4, 4, 4))
    fields = PhaseFields(domain.mesh, D, coarse_graining="centroid", distributed=True)
    x, v, drag = _cloud(10)
    mine = _owned(len(x), comm, "first")
    volume = np.full(len(mine), np.pi * D**3 / 6)
    for shift in (0.0, 0.1 * L):
        fields.deposit(x[mine] + [shift, 0, 0] * (x[mine, :1] < 0.8 * L),
                       volume, drag[mine], v[mine])
        assert fields.solid_volume() == pytest.approx(len(x) * np.pi * D**3 / 6, rel=1e-12)


@pytest.mark.mpi
@pytest.mark.parametrize("method", ["kernel", "divided-volume"])
def test_methods_that_reach_other_ranks_refuse_distributed_particles(method):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (L, L, L), n=(4, 4, 4))
    with pytest.raises(InputError, match="every particle on every rank"):
        PhaseFields(domain.mesh, D, coarse_graining=method, distributed=True)


@NEEDS_LAMMPS
@pytest.mark.mpi
def test_a_distributed_lammps_bed_runs_as_the_gathered_one():
    """Spheres thrown sideways through water in a closed box, coupled on a LAMMPS engine
    that gathers every particle on every rank and on one that keeps each on its owner
    (three change rank on the way on two ranks): the same motion to round-off, and the
    coupling's per-particle state followed them (without it, this fails)."""
    comm = MPI.COMM_WORLD
    rng = np.random.default_rng(11)
    n = 40
    x0 = rng.uniform(0.1 * L, 0.9 * L, (n, 3))
    v0 = np.column_stack([rng.uniform(-0.08, 0.08, (n, 2)), np.zeros(n)])
    runs = {}
    for gather in (True, False):
        domain = meshing.box(comm, (0, 0, 0), (L, L, L), n=(6, 6, 6))
        fields = PhaseFields(domain.mesh, D, coarse_graining="diffusion",
                             distributed=not gather)
        solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                                  density=1000.0, viscosity=1e-3, dt=0.01,
                                  elements="P1/P1", volume_averaging=fields.volume_averaging)
        p = Particles.create(x0, D / 2, 2500.0, velocities=v0)
        dem = make_dem(comm, "lammps", p, [Material(1e7, 0.3, restitution=0.5)],
                       walls=box_walls((0, 0, 0), (L, L, L)), fluid_density=1000.0,
                       gather=gather)
        step = UnresolvedStep(solver, dem, fields)
        start = dem.owned_rows.copy()
        moved = 0
        for _ in range(15):
            step.step()
            moved += len(np.setdiff1d(dem.owned_rows, start))
        dem.gather()
        runs[gather] = (p.x.copy(), p.v.copy(), p["hydro_force"].copy(),
                        comm.allreduce(moved), solver.u.x.array.copy())
        dem.close()
    (x, v, force, _, u), (xd, vd, forced, moved, ud) = runs[True], runs[False]
    if comm.size > 1:
        assert moved > 0  # particles changed rank: the registry had to follow them
    assert np.abs(v - v0).max() > 0.01  # the water slowed them
    assert np.allclose(xd, x, rtol=0, atol=1e-12)
    assert np.allclose(vd, v, rtol=0, atol=1e-10)
    assert np.allclose(forced, force, rtol=1e-8, atol=1e-12 * np.abs(force).max())
    assert np.allclose(ud, u, rtol=0, atol=1e-10)
