# SPDX-License-Identifier: MIT
"""Walls: planes (optionally moving), inner surfaces of cylinders and triangulated surfaces
(:class:`~fdcoupling.dem.trimesh.TriangleMesh`), in the contact laws of the particles
(LIGGGHTS' ``fix wall/gran`` primitives and meshes)."""

from __future__ import annotations

import typing
from collections.abc import Sequence

import numpy as np

from fdcoupling.dem.trimesh import TriangleMesh
from fdcoupling.errors import InputError

__all__ = ["Cylinder", "Plane", "Walls", "box_walls"]


class Plane(typing.NamedTuple):
    """The plane through ``point`` with unit ``normal`` pointing into the domain."""

    point: Sequence[float]
    normal: Sequence[float]
    velocity: Sequence[float] = (0.0, 0.0, 0.0)
    material: int = 0
    name: str = ""


class Cylinder(typing.NamedTuple):
    """The inside of a cylinder of ``radius`` around the line through ``point`` along ``axis``."""

    point: Sequence[float]
    axis: Sequence[float]
    radius: float
    material: int = 0
    name: str = ""


class Walls:
    """The walls of a DEM system as arrays for the kernels."""

    def __init__(self, planes: Sequence[Plane] = (), cylinders: Sequence[Cylinder] = (),
                 meshes: Sequence[TriangleMesh] = ()):
        self.planes = list(planes)
        self.cylinders = list(cylinders)
        self.meshes = list(meshes)
        verts, tris, info, offset = [], [], [], 0
        for k, mesh in enumerate(self.meshes):
            v = np.asarray(mesh.vertices, float)
            t = np.asarray(mesh.triangles, np.int64)
            if t.size and (t.min() < 0 or t.max() >= len(v)):
                raise InputError(f"wall mesh {mesh.name or k}: triangle vertex index out of range")
            verts.append(v)
            tris.append(t + offset)
            offset += len(v)
            info.append(np.tile([k, mesh.material, *np.pad(np.asarray(mesh.velocity, float),
                                                           (0, 3 - len(mesh.velocity)))],
                                (len(t), 1)))
        self.vertices = np.concatenate(verts) if verts else np.zeros((0, 3))
        self.triangles = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
        #: per triangle: mesh index, material, velocity (3)
        self.triangle_info = np.concatenate(info) if info else np.zeros((0, 5))
        self._vertex_velocity = (np.concatenate([np.tile(np.pad(np.asarray(m.velocity, float),
                                 (0, 3 - len(m.velocity))), (len(m.vertices), 1))
                                 for m in self.meshes]) if self.meshes else np.zeros((0, 3)))
        rows = []
        for p in self.planes:
            n = np.asarray(p.normal, float)
            if np.linalg.norm(n) == 0:
                raise InputError(f"wall {p.name or p}: the normal must not be zero")
            rows.append([*np.pad(np.asarray(p.point, float), (0, 3 - len(p.point))),
                         *np.pad(n / np.linalg.norm(n), (0, 3 - len(n))),
                         *np.pad(np.asarray(p.velocity, float), (0, 3 - len(p.velocity))),
                         p.material])
        self.plane_array = np.array(rows, dtype=float).reshape(-1, 10)
        rows = []
        for c in self.cylinders:
            e = np.asarray(c.axis, float)
            if np.linalg.norm(e) == 0 or not c.radius > 0:
                raise InputError(f"wall {c.name or c}: needs a nonzero axis and a positive radius")
            rows.append([*c.point, *(e / np.linalg.norm(e)), c.radius, c.material])
        self.cylinder_array = np.array(rows, dtype=float).reshape(-1, 8)

    def __len__(self) -> int:
        return len(self.planes) + len(self.cylinders) + len(self.meshes)

    @property
    def num_primitives(self) -> int:
        """Planes and cylinders (the rows before the meshes in ``wall_force``)."""
        return len(self.planes) + len(self.cylinders)

    @property
    def names(self) -> list[str]:
        walls = self.planes + self.cylinders + self.meshes
        return [w.name or f"wall{k}" for k, w in enumerate(walls)]

    @property
    def materials(self) -> np.ndarray:
        return np.concatenate([self.plane_array[:, 9], self.cylinder_array[:, 7],
                               [m.material for m in self.meshes]]).astype(int)

    @property
    def moving(self) -> bool:
        return bool(np.any(self.plane_array[:, 6:9] != 0)
                    or np.any(self.triangle_info[:, 2:5] != 0))

    def distances(self, x: np.ndarray) -> np.ndarray:
        """Signed distance of each point to each plane and cylinder (n_points x
        num_primitives), > 0 inside. Meshes have no inside: see ``mesh_distances``."""
        out = []
        for row in self.plane_array:
            out.append((x - row[:3]) @ row[3:6])
        for row in self.cylinder_array:
            rel = x - row[:3]
            radial = rel - np.outer(rel @ row[3:6], row[3:6])
            out.append(row[6] - np.linalg.norm(radial, axis=1))
        return np.column_stack(out) if out else np.zeros((len(x), 0))

    def mesh_distances(self, x: np.ndarray, radius: np.ndarray, reach: float) -> tuple:
        """(particle, triangle, distance) of every pair closer than r + reach."""
        from fdcoupling.dem.trimesh import closest_points, triangle_candidates

        cp, ct = triangle_candidates(x, radius, reach, self.vertices, self.triangles)
        _, dist = closest_points(x, cp, ct, self.vertices, self.triangles)
        return cp, ct, dist

    def gaps(self, x: np.ndarray, radius: np.ndarray, reach: float) -> np.ndarray:
        """Surface gap of each particle to its nearest wall of any kind (planes, cylinders,
        triangle meshes); ``inf`` where no wall is nearer than ``reach`` beyond the
        particle's surface (meshes are searched only that far)."""
        gap = np.full(len(x), np.inf)
        if self.num_primitives:
            gap = np.minimum(gap, (self.distances(x) - radius[:, None]).min(axis=1))
        if len(self.triangles) and len(x):
            cp, _, dist = self.mesh_distances(x, radius, reach)
            np.minimum.at(gap, cp, dist - radius[cp])
        return np.where(gap <= reach, gap, np.inf)

    def move(self, dt: float) -> None:
        """Move the planes and meshes with their velocities."""
        self.plane_array[:, :3] += dt * self.plane_array[:, 6:9]
        if len(self.vertices):
            self.vertices += dt * self._vertex_velocity


def box_walls(lower: Sequence[float], upper: Sequence[float], material: int = 0) -> Walls:
    """The planes bounding an axis-aligned box (4 in 2D, 6 in 3D), normals inward."""
    dim = len(lower)
    names = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]
    planes = []
    for d in range(dim):
        for side, bound in ((0, lower), (1, upper)):
            n = np.zeros(3)
            n[d] = 1.0 if side == 0 else -1.0
            p = np.zeros(3)
            p[d] = bound[d]
            planes.append(Plane(p, n, material=material, name=names[2 * d + side]))
    return Walls(planes)
