# SPDX-License-Identifier: MIT
import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.errors import InputError


def _area(tm, name=None):
    mesh = tm.mesh
    if name is None:
        measure = ufl.dx(domain=mesh)
    else:
        measure = ufl.ds(domain=mesh, subdomain_data=tm.facet_tags, subdomain_id=tm.facet_tag(name))
    one = dolfinx.fem.Constant(mesh, 1.0)
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(one * measure)))


@pytest.mark.mpi
def test_dfg_2d_tags_and_geometry():
    tm = meshing.dfg_channel_2d(MPI.COMM_WORLD, h=0.05)
    assert tm.boundary_names == ["cylinder", "inlet", "outlet", "walls"]
    assert np.isclose(_area(tm), 2.2 * 0.41 - np.pi * 0.05**2, rtol=2e-3)
    assert np.isclose(_area(tm, "inlet"), 0.41)
    assert np.isclose(_area(tm, "walls"), 4.4)
    assert np.isclose(_area(tm, "cylinder"), 2 * np.pi * 0.05, rtol=5e-3)  # inscribed polygon


@pytest.mark.mpi
@pytest.mark.parametrize("builder, names, volume", [
    (lambda c: meshing.box(c, (0, 0), (2, 1), (4, 2)), ["bottom", "left", "right", "top"], 2.0),
    (lambda c: meshing.box(c, (0, 0, 0), (1, 1, 2), (2, 2, 3)),
     ["back", "bottom", "front", "left", "right", "top"], 2.0),
    (lambda c: meshing.dfg_channel_3d(c, h=0.12), ["cylinder", "inlet", "outlet", "walls"],
     2.5 * 0.41**2 - np.pi * 0.05**2 * 0.41),
    (lambda c: meshing.tube(c, 0.1, 0.5, 0.03), ["inlet", "outlet", "wall"], np.pi * 0.01 * 0.5),
])
def test_builders_name_every_boundary(builder, names, volume):
    tm = builder(MPI.COMM_WORLD)
    assert tm.boundary_names == names
    assert np.isclose(_area(tm), volume, rtol=3e-2)
    # every boundary facet carries a tag
    mesh = tm.mesh
    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, fdim + 1)
    exterior = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    assert np.all(np.isin(exterior, tm.facet_tags.indices))


def test_refinement_makes_cells_small_near_the_region():
    comm = MPI.COMM_WORLD
    plain = meshing.box(comm, (0, 0), (1, 1), h=0.1)
    fine = meshing.box(comm, (0, 0), (1, 1), h=0.1,
                       refinements=[meshing.Refinement((0.5, 0.5), 0.1, 0.01, 0.1)])
    ncells = [comm.allreduce(m.mesh.topology.index_map(2).size_local) for m in (plain, fine)]
    assert ncells[1] > 3 * ncells[0]
    mesh = fine.mesh
    n = mesh.topology.index_map(2).size_local
    h = mesh.h(2, np.arange(n, dtype=np.int32))
    mid = dolfinx.mesh.compute_midpoints(mesh, 2, np.arange(n, dtype=np.int32))
    near = np.linalg.norm(mid[:, :2] - 0.5, axis=1) < 0.08
    if near.any():
        assert h[near].max() < 0.03


def test_unknown_tag_lists_the_tags_the_mesh_has():
    tm = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), (2, 2))
    with pytest.raises(InputError, match="no boundary tag named 'lid'.*bottom, left, right, top"):
        tm.facets("lid")


def test_load_msh(shared_tmp):
    comm = MPI.COMM_WORLD
    path = shared_tmp / "square.msh"
    if comm.rank == 0:
        import gmsh

        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)
        gmsh.model.occ.synchronize()
        curves = [t for _, t in gmsh.model.getEntities(1)]
        gmsh.model.addPhysicalGroup(1, curves[:1], 1, name="inlet")
        gmsh.model.addPhysicalGroup(1, curves[1:], 2, name="walls")
        gmsh.model.addPhysicalGroup(2, [1], 3, name="fluid")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.2)
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))
        gmsh.finalize()
    comm.barrier()
    tm = meshing.load_msh(comm, path, gdim=2, required=["inlet", "walls"])
    assert tm.boundary_names == ["inlet", "walls"]
    assert np.isclose(_area(tm, "inlet"), 1.0)
    with pytest.raises(InputError, match=r"no boundary tag named 'outlet'.*inlet, walls"):
        meshing.load_msh(comm, path, gdim=2, required=["outlet"])


def test_load_msh_missing_file(shared_tmp):
    with pytest.raises(InputError, match="mesh file not found"):
        meshing.load_msh(MPI.COMM_WORLD, shared_tmp / "nope.msh")


@pytest.mark.mpi
def test_a_failure_on_the_meshing_rank_is_raised_on_every_rank():
    # rank 0 builds the gmsh model while the others wait to receive the mesh: what goes
    # wrong there must reach them (it hung under mpiexec -n 2)
    with pytest.raises(InputError, match="box: n needs 3 entries"):
        meshing.box(MPI.COMM_WORLD, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), n=(2, 2))
    # and the next mesh is built as usual
    assert meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), n=(2, 2)).mesh is not None


def test_the_size_estimate_of_the_3d_dfg_channel_is_its_mesh():
    """Estimated before meshing from the builder's own geometry and sizes: 7011 against
    the 7086 tetrahedra gmsh makes at h = 0.08 (2026-12-16)."""
    from fdcoupling.scene.sizes import _dfg_cells

    mesh = meshing.dfg_channel_3d(MPI.COMM_WORLD, h=0.1).mesh
    cells, dim = _dfg_cells("dfg_channel_3d", 0.1, None)
    assert dim == 3 and 0.8 < cells / mesh.topology.index_map(3).size_global < 1.25


def _sizes(mesh):
    n = mesh.topology.index_map(mesh.topology.dim).size_local
    return meshing.mean_edges(mesh, np.arange(n, dtype=np.int32))


@pytest.mark.mpi
@pytest.mark.parametrize("dim", [2, 3])
def test_local_refinement_reaches_the_size_in_its_ball_and_keeps_the_boundary(dim):
    """Inside the ball the cells (mean edge) end within about sqrt(2) of the size; far from it the
    base cells stay (at most bisected once, where the closure that keeps the mesh conforming
    reaches: 3D); the volume and every boundary's area are those of the base, and every
    exterior facet keeps a tag (the box's planes)."""
    comm = MPI.COMM_WORLD
    if dim == 2:
        base = meshing.box(comm, (0, 0), (2, 3), h=0.25)
        ball = meshing.Refinement((0.5, 1.5), 0.3, 0.03, 0.3)  # 0.2 from the left wall
    else:
        base = meshing.box(comm, (0, 0, 0), (1, 1, 1.5), h=0.25)
        ball = meshing.Refinement((0.5, 0.5, 0.75), 0.15, 0.06, 0.15)
    fine = meshing.refine_locally(base, [ball])
    mesh = fine.mesh
    n = mesh.topology.index_map(dim).size_local
    mid = dolfinx.mesh.compute_midpoints(mesh, dim, np.arange(n, dtype=np.int32))
    edge = _sizes(mesh)
    dist = np.linalg.norm(mid[:, :dim] - np.asarray(ball.center), axis=1)
    inside = dist < ball.radius - edge
    assert comm.allreduce(int(inside.sum())) > 50
    largest = comm.allreduce(float(edge[inside].max(initial=0)), op=MPI.MAX)
    assert largest <= meshing.REFINE_TOLERANCE * ball.size
    assert comm.allreduce(float(edge[inside].min(initial=1)), op=MPI.MIN) > 0.35 * ball.size
    far = dist > ball.radius + ball.transition + 0.5
    base_edges = _sizes(base.mesh)
    assert comm.allreduce(float(edge[far].min(initial=1)), op=MPI.MIN) >= 0.7 * comm.allreduce(
        float(base_edges.min()), op=MPI.MIN)
    assert np.isclose(_area(fine), _area(base), rtol=1e-12)
    assert fine.boundary_names == base.boundary_names
    for name in base.boundary_names:
        assert np.isclose(_area(fine, name), _area(base, name), rtol=1e-12)
    mesh.topology.create_connectivity(dim - 1, dim)
    exterior = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    assert comm.allreduce(len(np.setdiff1d(exterior, fine.facet_tags.indices))) == 0


def test_local_refinement_without_balls_is_the_mesh_itself():
    base = meshing.box(MPI.COMM_WORLD, (0, 0), (1, 1), (2, 2))
    assert meshing.refine_locally(base, []) is base


@pytest.mark.mpi
def test_a_ball_is_tagged_wall_and_fills_its_sphere():
    """The 3D counterpart of the disk: its volume and its wall's area those of the sphere to
    the polyhedral approximation's few per cent, every boundary facet tagged wall."""
    comm = MPI.COMM_WORLD
    ball = meshing.ball(comm, 0.5, 0.1, center=(1.0, 0.0, 0.0))
    assert ball.mesh.geometry.dim == 3 and ball.boundary_names == ["wall"]
    assert 0.95 < _area(ball) / (4 / 3 * np.pi * 0.5**3) < 1.0
    assert 0.95 < _area(ball, "wall") / (4 * np.pi * 0.5**2) < 1.0
    radius = np.linalg.norm(ball.mesh.geometry.x - [1.0, 0.0, 0.0], axis=1)
    assert comm.allreduce(radius.max(), op=MPI.MAX) < 0.5 + 1e-9
    mesh = ball.mesh
    mesh.topology.create_connectivity(2, 3)
    exterior = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    assert comm.allreduce(len(np.setdiff1d(exterior, ball.facet_tags.indices))) == 0


def test_local_refinement_of_a_disk_keeps_its_polygon_and_its_wall_tag():
    """A curved boundary: the bisected facets lie on the base mesh's polygon (its length is
    the base's, not the circle's) and all carry the wall's tag."""
    base = meshing.disk(MPI.COMM_WORLD, 1.0, 0.3)
    fine = meshing.refine_locally(base, [meshing.Refinement((0.8, 0.0), 0.3, 0.05, 0.2)])
    assert np.isclose(_area(fine, "wall"), _area(base, "wall"), rtol=1e-12)
    assert _area(base, "wall") < 2 * np.pi
    mesh = fine.mesh
    mesh.topology.create_connectivity(1, 2)
    exterior = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    assert MPI.COMM_WORLD.allreduce(len(np.setdiff1d(exterior, fine.facet_tags.indices))) == 0
    assert MPI.COMM_WORLD.allreduce(len(exterior)) > MPI.COMM_WORLD.allreduce(
        len(dolfinx.mesh.exterior_facet_indices(base.mesh.topology)))
