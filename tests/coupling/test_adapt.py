# SPDX-License-Identifier: MIT
"""Dynamic refinement: the mesh that follows the particles."""

import weakref

import numpy as np
import pytest
from mpi4py import MPI
from scene.scenes import FOLLOWED_DISK, scene

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx
from fdcoupling.coupling import FollowingMesh
from fdcoupling.errors import InputError
from fdcoupling.scene import Scene, Simulation


def _base():
    return meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=0.2)


def test_remesh_is_due_after_the_trigger_distance_or_new_particles():
    following = FollowingMesh(_base(), cells_per_diameter=4, shell=1.0, trigger=0.5)
    x, r = np.array([[0.5, 0.5, 0.0]]), np.array([0.1])
    following.mesh_around(x, r)
    assert not following.due(x + [0.099, 0.0, 0.0], r)  # 0.5 x shell x d = 0.1
    assert following.due(x + [0.101, 0.0, 0.0], r)
    assert following.due(np.vstack([x, x + 0.3]), np.array([0.1, 0.1]))
    assert following.due(x, np.array([0.05]))


def _sizes_near(domain, point, reach):
    """The mean edges of the local cells whose midpoints lie within ``reach`` of ``point``."""
    mesh = domain.mesh
    cells = np.arange(mesh.topology.index_map(2).size_local, dtype=np.int32)
    mid = dolfinx.mesh.compute_midpoints(mesh, 2, cells)
    near = np.linalg.norm(mid[:, :2] - point[:2], axis=1) < reach
    return meshing.mean_edges(mesh, cells[near])


def test_a_mesher_makes_each_mesh_anew_around_the_particles():
    """With gmsh as the mesher the zone is meshed at its size and the rest at the base's,
    the boundaries named as the base's: behind a particle that moved the cells are the
    base's again, and the same particles give a mesh of as many cells."""
    comm = MPI.COMM_WORLD

    def mesher(balls):
        return meshing.box(comm, (0.0, 0.0), (1.0, 1.0), h=0.2, refinements=balls)

    following = FollowingMesh(_base(), cells_per_diameter=5, shell=0.5, transition=0.2,
                              mesher=mesher)
    r = np.array([0.1])
    start, moved = np.array([0.3, 0.3, 0.0]), np.array([0.7, 0.7, 0.0])
    first = following.mesh_around(start[None, :], r)
    again = following.mesh_around(moved[None, :], r)
    assert first.boundary_names == again.boundary_names == _base().boundary_names
    size = 2 * r[0] / 5
    for domain, fine, coarse in ((first, start, moved), (again, moved, start)):
        near, behind = _sizes_near(domain, fine, 0.15), _sizes_near(domain, coarse, 0.1)
        assert near.size == 0 or np.median(near) < 1.5 * size  # the zone at its size
        assert behind.size == 0 or np.median(behind) > 3 * size  # coarse again behind it
    cells = comm.allreduce(_sizes_near(again, moved, 0.15).size)
    assert cells > 50
    same = following.mesh_around(moved[None, :], r)
    assert np.array_equal(*(comm.allreduce(d.mesh.topology.index_map(2).size_local)
                            for d in (again, same)))


@pytest.mark.parametrize("kwargs, match", [
    ({"trigger": 0.0}, "trigger"), ({"trigger": 1.5}, "trigger"), ({"shell": -1.0}, "shell"),
    ({"cells_per_diameter": 0.5}, "cells_per_diameter"),
])
def test_bad_parameters_are_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        FollowingMesh(_base(), **kwargs)


@pytest.mark.parametrize("remesh", ["bisect", "gmsh"])
def test_a_neutrally_buoyant_disk_stays_at_rest_across_remeshes(remesh, shared_tmp,
                                                                  monkeypatch):
    """Re-made at every step, the mesh hands on a flow at rest and the held forces: the
    transfer adds no momentum to the fluid or the disk (remeshing on 2 ranks: the restart
    test of the runner); a replaced solver's matrices are destroyed before the new mesh's
    are built (else the process holds both at once: 64 spheres in 3D grew 0.5 GB per
    remesh); and the replaced solver is freed by the next remesh at the latest (it sits
    in reference cycles: 150 MB per remesh of 8 spheres in 3D until Python's collector
    ran)."""
    doc = scene(FOLLOWED_DISK, numerics__t_end=0.05)
    doc["domain"]["adapt"]["remesh"] = remesh
    doc["particles"][0]["density"] = doc["fluid"]["density"]
    doc["output"] = {"fields_every": 0.025, "checkpoint_every": 0.0}
    sim = Simulation(Scene.from_dict(doc), out=shared_tmp / "neutral", quiet=True)
    sim.plan()
    monkeypatch.setattr(sim.following, "due", lambda x, r: True)
    replaced, remesh_once = [], sim.following.remesh

    def remesh_and_watch(coupled, build):  # the runner drops its own hold after a remesh
        replaced.append(weakref.ref(coupled.solver))

        def build_once_freed(domain):
            assert coupled.solver.A.handle == coupled.solver.ksp_pressure.handle == 0
            return build(domain)

        remesh_once(coupled, build_once_freed)
        assert len(replaced) < 2 or replaced[-2]() is None

    monkeypatch.setattr(sim.following, "remesh", remesh_and_watch)
    summary = sim.run()
    assert summary["adapt"]["remeshes"] == sim.steps_done == 5 == len(replaced)
    assert np.abs(sim.particles.v).max() < 1e-12
    umax = MPI.COMM_WORLD.allreduce(float(np.abs(sim.solver.u.x.array).max()), op=MPI.MAX)
    assert umax < 1e-12
