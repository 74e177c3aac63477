# SPDX-License-Identifier: MIT
"""Walls: planes (optionally moving) and inner surfaces of cylinders, in the contact laws
of the particles (LIGGGHTS' ``fix wall/gran`` primitives)."""

from __future__ import annotations

import typing
from collections.abc import Sequence

import numpy as np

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

    def __init__(self, planes: Sequence[Plane] = (), cylinders: Sequence[Cylinder] = ()):
        self.planes = list(planes)
        self.cylinders = list(cylinders)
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
        return len(self.planes) + len(self.cylinders)

    @property
    def names(self) -> list[str]:
        return [w.name or f"wall{k}" for k, w in enumerate(self.planes + self.cylinders)]

    @property
    def materials(self) -> np.ndarray:
        return np.concatenate([self.plane_array[:, 9], self.cylinder_array[:, 7]]).astype(int)

    def distances(self, x: np.ndarray) -> np.ndarray:
        """Signed distance of each point to each wall (n_points x n_walls), > 0 inside."""
        out = []
        for row in self.plane_array:
            out.append((x - row[:3]) @ row[3:6])
        for row in self.cylinder_array:
            rel = x - row[:3]
            radial = rel - np.outer(rel @ row[3:6], row[3:6])
            out.append(row[6] - np.linalg.norm(radial, axis=1))
        return np.column_stack(out) if out else np.zeros((len(x), 0))

    def move(self, dt: float) -> None:
        """Move the planes with their velocities."""
        self.plane_array[:, :3] += dt * self.plane_array[:, 6:9]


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
