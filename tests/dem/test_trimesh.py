# SPDX-License-Identifier: MIT
"""Triangulated walls behave like the plane they represent; shared edges count once."""

import numpy as np
import pytest

from fdcoupling.dem import DEM, Material, Particles, Plane, TriangleMesh, Walls
from fdcoupling.errors import InputError

R, RHO, V0 = 1e-3, 2500.0, 0.5
MAT = Material(1e7, 0.3, restitution=0.5, friction=0.3)
SQUARE = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]) * 0.01,
                      np.array([[0, 1, 2], [0, 2, 3]]), name="floor")


def _bounce(walls, x0, v0):
    p = Particles.create([x0], R, RHO, velocities=[v0])
    dem = DEM(p, [MAT], walls=walls, gravity=(0, 0, 0), dt=2e-7)
    t0 = None
    for _ in range(20000):
        dem.step()
        if dem.contacts:
            assert dem.contacts == 1
            t0 = t0 or dem.time
        elif t0 is not None:
            break
    return p


@pytest.mark.parametrize("x0", [(0.002, -0.004, 1.001 * R), (0.003, 0.003, 1.001 * R)],
                         ids=["face", "shared-edge"])
def test_mesh_floor_matches_plane(x0):
    v0 = (0.3, 0.1, -V0)
    on_plane = _bounce(Walls([Plane((0, 0, 0), (0, 0, 1))]), x0, v0)
    on_mesh = _bounce(Walls(meshes=[SQUARE]), x0, v0)
    assert np.allclose(on_mesh.v, on_plane.v, rtol=1e-9, atol=1e-12)
    assert np.allclose(on_mesh.omega, on_plane.omega, rtol=1e-9, atol=1e-9)


def test_gap_to_a_mesh_wall_is_that_to_the_plane():
    """The coupling's near-wall drag growth (R / gap) sees triangle-mesh walls."""
    x = np.array([[0.002, -0.004, 1.3 * R], [0.003, 0.003, 1.8 * R], [0.0, 0.0, 5 * R]])
    radius = np.full(3, R)
    on_plane = Walls([Plane((0, 0, 0), (0, 0, 1))]).gaps(x, radius, reach=R)
    on_mesh = Walls(meshes=[SQUARE]).gaps(x, radius, reach=R)
    assert np.allclose(on_plane[:2], [0.3 * R, 0.8 * R])
    assert np.allclose(on_mesh[:2], on_plane[:2])
    assert np.isinf(on_plane[2]) and np.isinf(on_mesh[2])  # beyond reach


def test_mesh_from_stl_file_and_force_on_it(tmp_path):
    import meshio

    path = tmp_path / "floor.stl"
    meshio.write(path, meshio.Mesh(SQUARE.vertices, [("triangle", SQUARE.triangles)]))
    mesh = TriangleMesh.from_file(path)
    assert mesh.name == "floor" and len(mesh.triangles) == 2
    p = Particles.create([[0, 0, R * 0.999]], R, RHO)
    dem = DEM(p, [MAT], walls=Walls(meshes=[mesh]), dt=1e-6)
    dem.run(30000)  # the bounce on the slightly overlapping start dies out
    assert dem.wall_force[0, 2] == pytest.approx(-p.mass[0] * 9.81, rel=1e-3)


def test_mesh_errors(tmp_path):
    with pytest.raises(InputError, match="wall mesh file not found"):
        TriangleMesh.from_file(tmp_path / "none.stl")
    p = Particles.create([[0, 0, 0.5 * R]], R, RHO)
    with pytest.raises(InputError, match="overlaps wall mesh 'floor'"):
        DEM(p, [MAT], walls=Walls(meshes=[SQUARE]))
