# SPDX-License-Identifier: MIT
"""Coarse graining: every method conserves what it deposits, its interpolation is the
adjoint of its deposit (no momentum lost between the phases), the smooth methods have the
variance of their bandwidth and converge as the mesh is refined, the centroid method
does not."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.coupling.unresolved.coarse_graining import OwnedCells, _across_facets, make
from fdcoupling.errors import InputError

B = 0.15
METHODS = [("centroid", {}), ("divided-volume", {}), ("kernel", {"bandwidth": B}),
           ("diffusion", {"bandwidth": B})]


def _particles(n=40, seed=1):
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 3))
    x[:, :2] = rng.uniform(0.01, 0.99, (n, 2))  # some within a bandwidth of the walls
    return x, rng.uniform(1e-4, 3e-4, n)


def _integral(mesh, integrand):
    form = dolfinx.fem.form(integrand * ufl.dx)
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)


@pytest.mark.mpi
@pytest.mark.parametrize(("name", "options"), METHODS)
def test_deposit_conserves_and_interpolation_is_its_adjoint(name, options):
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), h=0.05)
    cg = make(name, domain.mesh, **options)
    x, volume = _particles()
    radii = np.full(len(x), 0.03)  # the divided-volume method's sub-points reach walls
    rho = cg.deposit(x, volume, radii)
    assert cg.integral(rho) == pytest.approx(volume.sum(), rel=1e-12)
    # vectors too: a momentum per particle, each component conserved
    momentum = np.column_stack([volume, -2 * volume])
    assert np.allclose(cg.integral(cg.deposit(x, momentum, radii)), momentum.sum(axis=0),
                       rtol=1e-12)
    # sum_i q_i u(X_i)~ = int rho u dx for any field u
    u = cg.field()
    u.interpolate(lambda p: np.sin(3 * p[0]) + p[1] ** 2)
    f = cg.field()
    f.x.array[:] = rho
    assert float(volume @ cg.interpolate(x, u.x.array, radii)) == pytest.approx(
        _integral(domain.mesh, f * u), rel=1e-12)


@pytest.mark.mpi
@pytest.mark.parametrize("dim", [2, 3])
def test_the_diffusion_method_reads_a_linear_field_exactly_at_the_centres(dim):
    # its point source is the P1 basis at the centre: wrong weights or a wrong vertex
    # order would still sum to one (and conserve), but not reproduce x
    domain = meshing.box(MPI.COMM_WORLD, (0,) * dim, (1,) * dim, n=(5,) * dim)
    cg = make("diffusion", domain.mesh, bandwidth=B)
    x, _ = _particles(60)
    if dim == 3:
        x[:, 2] = np.random.default_rng(2).uniform(0.01, 0.99, len(x))
    u = cg.field()
    u.interpolate(lambda p: 1.0 + 2.0 * p[0] - 3.0 * p[1] + 0.5 * p[2])
    read = cg.evaluate(x, u.x.array)
    assert np.allclose(read, 1.0 + 2.0 * x[:, 0] - 3.0 * x[:, 1] + 0.5 * x[:, 2],
                       rtol=0, atol=1e-12)
    assert np.array_equal(cg.evaluate(x, u.x.array), read)  # from the kept basis


@pytest.mark.parametrize("name", ["kernel", "diffusion"])
def test_the_smooth_methods_spread_with_the_variance_of_their_bandwidth(name):
    # one particle far from the walls: variance b^2 / 2 per direction, the Gaussian
    # exp(-r^2 / b^2) / (pi b^2)'s, as diffusion for a pseudo-time b^2 / 4 gives
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), h=B / 6)
    cg = make(name, domain.mesh, bandwidth=B)
    f = cg.field()
    f.x.array[:] = cg.deposit(np.array([[0.5, 0.5, 0.0]]), np.array([1.0]))
    x = ufl.SpatialCoordinate(domain.mesh)
    for k in range(2):
        variance = _integral(domain.mesh, f * (x[k] - 0.5) ** 2)
        assert variance == pytest.approx(B**2 / 2, rel=0.02)
    if name == "kernel":
        peak = MPI.COMM_WORLD.allreduce(float(f.x.array.max()), op=MPI.MAX)
        assert peak == pytest.approx(1 / (np.pi * B**2), rel=0.01)


def test_refining_the_mesh_converges_the_smooth_methods_but_not_the_centroid():
    peaks = {}
    for h in (B / 3, B / 6):
        domain = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), h=h)
        for name, options in METHODS:
            cg = make(name, domain.mesh, **options)
            rho = cg.deposit(np.array([[0.5, 0.5, 0.0]]), np.array([1.0]), np.array([0.01]))
            peaks.setdefault(name, []).append(
                MPI.COMM_WORLD.allreduce(float(rho.max()), op=MPI.MAX))
    ratio = {name: p[1] / p[0] for name, p in peaks.items()}
    assert ratio["centroid"] > 3.0  # one cell's share: grows like h^-2
    assert abs(ratio["kernel"] - 1) < 0.01 and abs(ratio["diffusion"] - 1) < 0.1


def test_bad_coarse_graining_is_refused():
    domain = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), h=0.2)
    with pytest.raises(InputError, match="unknown coarse graining 'smooth'"):
        make("smooth", domain.mesh)
    with pytest.raises(InputError, match="bandwidth must be positive"):
        make("kernel", domain.mesh, bandwidth=0.0)
    with pytest.raises(InputError, match="outside the fluid mesh"):
        make("centroid", domain.mesh).deposit(np.array([[2.0, 0.5, 0.0]]), np.array([1.0]))


@pytest.mark.mpi
@pytest.mark.parametrize("dim", [2, 3])
def test_points_that_moved_are_found_from_their_last_cells_as_from_scratch(dim):
    domain = meshing.box(MPI.COMM_WORLD, (0,) * dim, (1,) * dim, n=(6,) * dim)
    rng = np.random.default_rng(4)
    x = np.zeros((500, 3))
    x[:, :dim] = rng.uniform(0.02, 0.98, (500, dim))
    cells = OwnedCells(domain.mesh)
    cells(x)
    # most stay in their cell, some cross into a neighbour (h = 0.17), a few go far
    moved = x.copy()
    moved[:, :dim] = np.clip(x[:, :dim] + rng.normal(0.0, 0.03, (500, dim)), 0.0, 1.0)
    moved[:20, :dim] = rng.uniform(0.0, 1.0, (20, dim))
    assert np.array_equal(cells(moved), OwnedCells(domain.mesh)(moved))
    found = cells(moved)
    assert MPI.COMM_WORLD.allreduce(int(np.count_nonzero(found >= 0)), op=MPI.SUM) == 500


@pytest.mark.mpi
@pytest.mark.parametrize("dim", [2, 3])
def test_the_walk_steps_into_the_cell_beyond_the_facet_it_faces(dim):
    # the table the walk follows: beyond the facet of cell c opposite its vertex k lies an
    # owned cell with every vertex of c but k (or none: a wall, another rank's cell)
    mesh = meshing.box(MPI.COMM_WORLD, (0,) * dim, (1,) * dim, n=(5,) * dim).mesh
    owned = mesh.topology.index_map(dim).size_local
    across = _across_facets(mesh, owned)
    nodes = mesh.geometry.dofmaps[0][:owned]
    c, k = np.nonzero(across >= 0)
    beyond = nodes[across[c, k]]
    for vertex in range(dim + 1):
        shared = (nodes[c, vertex][:, None] == beyond).any(axis=1)
        assert np.array_equal(shared, vertex != k)
    if mesh.comm.size == 1:  # every facet but the walls' leads somewhere
        walls = dolfinx.mesh.exterior_facet_indices(mesh.topology)
        assert np.count_nonzero(across < 0) == len(walls) > 0


def test_divided_volume_spreads_a_particle_larger_than_the_cells():
    # a sphere of 13 tetrahedra's volume: the centroid method puts it all in one cell
    # (solid fraction 13), the divided volume spreads it over the cells it covers; sampled
    # by 81 points, a cell takes a multiple of V / 81 (here up to 9 of them: 1.43), so the
    # fluid's bound on the fraction still has work when cells are this small
    domain = meshing.box(MPI.COMM_WORLD, (0, 0, 0), (1, 1, 1), n=(8, 8, 8))
    x, r = np.array([[0.52, 0.47, 0.51]]), np.array([0.1])
    volume = 4 / 3 * np.pi * r**3
    peaks = {}
    for name in ("centroid", "divided-volume"):
        cg = make(name, domain.mesh)
        peaks[name] = MPI.COMM_WORLD.allreduce(float(cg.deposit(x, volume, r).max()),
                                               op=MPI.MAX)
    assert peaks["centroid"] > 10 and peaks["divided-volume"] < 1.5
    with pytest.raises(InputError, match="needs the particles' radii"):
        make("divided-volume", domain.mesh).deposit(x, volume)
