# SPDX-License-Identifier: MIT
"""Point evaluation of fields in parallel: every rank gets the values at every point."""

from __future__ import annotations

import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx

__all__ = ["Probe"]


class Probe:
    """Evaluate Functions at fixed points; the search for the cells is done once.

    Args:
        mesh: the mesh the functions live on.
        points: shape (n, gdim) or (n, 3).
    """

    def __init__(self, mesh: dolfinx.mesh.Mesh, points: np.ndarray) -> None:
        pts = np.zeros((len(points), 3))
        pts[:, : np.shape(points)[1]] = points
        self.mesh, self.points = mesh, pts
        tdim = mesh.topology.dim
        ncells = mesh.topology.index_map(tdim).size_local
        tree = dolfinx.geometry.bb_tree(mesh, tdim, padding=1e-10,
                                        entities=np.arange(ncells, dtype=np.int32))
        candidates = dolfinx.geometry.compute_collisions_points(tree, pts)
        colliding = dolfinx.geometry.compute_colliding_cells(mesh, candidates, pts)
        self._local = np.array([i for i in range(len(pts)) if len(colliding.links(i)) > 0],
                               dtype=np.int64)
        self._cells = np.array([colliding.links(i)[0] for i in self._local], dtype=np.int32)
        # each point is evaluated by the lowest rank that owns a cell containing it
        mine = np.full(len(pts), mesh.comm.size, dtype=np.int32)
        mine[self._local] = mesh.comm.rank
        owner = np.empty_like(mine)
        mesh.comm.Allreduce(mine, owner, op=MPI.MIN)
        if np.any(owner == mesh.comm.size):
            missing = pts[owner == mesh.comm.size][:3]
            raise ValueError(f"probe points outside the mesh, e.g. {missing.tolist()}")
        keep = owner[self._local] == mesh.comm.rank
        self._local, self._cells = self._local[keep], self._cells[keep]

    def __call__(self, func: dolfinx.fem.Function) -> np.ndarray:
        """Values of ``func`` at the points, shape (n, value size), on every rank."""
        size = int(np.prod(func.ufl_shape, dtype=int)) if func.ufl_shape else 1
        values = np.zeros((len(self.points), size))
        if len(self._local):
            values[self._local] = func.eval(self.points[self._local], self._cells).reshape(-1, size)
        out = np.zeros_like(values)
        self.mesh.comm.Allreduce(values, out, op=MPI.SUM)
        return out
