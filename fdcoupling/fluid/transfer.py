# SPDX-License-Identifier: MIT
"""Lagrange functions moved onto another mesh of the same domain (a remesh).

DOLFINx's non-matching interpolation locates every interpolation point of the new mesh
in the old one (bounding-box tree, then a distance test per candidate cell): for a 3D
P2 velocity that was two thirds of a remesh. A mesh re-made from the same base by edge
bisection keeps most points of the old one (all of them away from the particles, and the
vertices and midpoints of the cells both meshes refined alike), and a Lagrange function's
value at one of its own nodes is its coefficient there: those coefficients are copied,
and only the cells that hold a new point are interpolated. Under MPI the new mesh is
partitioned anew: a node whose old copy another rank owns is matched there (one
all-to-all of the old nodes inside each rank's box of unmatched ones). The new nodes (a
mesh made anew by gmsh shares almost none) are located in the old cells by a k-d tree
over their midpoints and barycentric coordinates (affine simplices), on this rank or on
the ranks whose box of old cells holds them, and the old functions evaluated there; only
what that does not find (a node just outside the old mesh at a curved boundary) goes
through DOLFINx's search.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from fdcoupling._dolfinx import MPI, dolfinx

__all__ = ["interpolate_onto"]

#: two nodes are the same point when closer than this times the domain's extent (round-off
#: of the geometry map; cells are many orders of magnitude larger)
COINCIDENT = 1e-10
#: old cells tried per new node, those with the nearest midpoints: first the few, then the
#: many for the nodes not found (a small cell's node beside large ones); a node in none of
#: them is left to DOLFINx's search
CANDIDATES = (8, 64)
#: nodes located at once (bounds the candidates' arrays: 9 numbers per node and candidate)
CHUNK = 4096


def interpolate_onto(targets: Sequence[dolfinx.fem.Function],
                     sources: Sequence[dolfinx.fem.Function]) -> tuple[int, int]:
    """Set each target to its source interpolated onto the target's mesh.

    The targets share one Lagrange space and the sources another on the old mesh (same
    element, same domain). Returns this rank's cells left to DOLFINx's search and its
    cells in all (what the copy and the location saved). Collective.
    """
    space, old_space = targets[0].function_space, sources[0].function_space
    comm = space.mesh.comm
    nodes = space.tabulate_dof_coordinates()
    old_nodes = old_space.tabulate_dof_coordinates()
    local = float(np.ptp(nodes, axis=0).max()) if len(nodes) else 0.0
    tolerance = COINCIDENT * comm.allreduce(local, op=MPI.MAX)
    bs = space.dofmap.bs
    old = np.hstack([f.x.array.reshape(-1, old_space.dofmap.bs) for f in sources])
    values = np.full((len(nodes), old.shape[1]), np.nan)
    index = _coincident(nodes, old_nodes, tolerance)
    same = index >= 0
    values[same] = old[index[same]]
    if comm.size > 1:  # the nodes whose old copy another rank owns
        owned = old_space.dofmap.index_map.size_local
        missing = np.flatnonzero(~same)
        found, remote = _from_other_ranks(comm, nodes[missing], old_nodes[:owned],
                                          old[:owned], tolerance)
        values[missing[found]] = remote
        same[missing[found]] = True
    for source in sources:  # the old cells' values, ghosts included, for eval
        source.x.scatter_forward()
    locator = _Locator(old_space.mesh)
    missing = np.flatnonzero(~same)
    found, local = locator.evaluate(nodes[missing], sources)
    values[missing[found]] = local
    same[missing[found]] = True
    if comm.size > 1:  # the nodes in another rank's old cells: located and evaluated there
        missing = np.flatnonzero(~same)
        found, remote = _evaluated_elsewhere(comm, locator, nodes[missing], sources)
        values[missing[found]] = remote
        same[missing[found]] = True
    for k, target in enumerate(targets):
        target.x.array.reshape(-1, bs)[same] = values[same, k * bs:(k + 1) * bs]
    cell_nodes = space.dofmap.list
    cells = np.flatnonzero(~same[cell_nodes].all(axis=1)).astype(np.int32)
    if comm.allreduce(len(cells)):  # collective: every rank, or none
        data = dolfinx.fem.create_interpolation_data(space, old_space, cells)
        for target, source in zip(targets, sources, strict=True):
            target.interpolate_nonmatching(source, cells, data)
    for target in targets:
        target.x.scatter_forward()
    return len(cells), len(cell_nodes)


class _Locator:
    """The local cells of a mesh of affine simplices that hold given points: the cells with
    the nearest midpoints (:data:`CANDIDATES`), tested by barycentric coordinates."""

    def __init__(self, mesh) -> None:
        tdim, gdim = mesh.topology.dim, mesh.geometry.dim
        imap = mesh.topology.index_map(tdim)
        count = imap.size_local + imap.num_ghosts
        affine = (mesh.geometry.cmaps[0].degree == 1 and tdim == gdim
                  and mesh.topology.cell_type.name in ("interval", "triangle", "tetrahedron"))
        self.gdim, self.count = gdim, count if affine else 0
        if not self.count:  # not affine: every point is left to DOLFINx's search
            self.box = None
            return
        geometry = dolfinx.mesh.entities_to_geometry(mesh, tdim,
                                                     np.arange(count, dtype=np.int32))
        self.corners = mesh.geometry.x[geometry][:, :, :gdim]  # (cells, tdim + 1, gdim)
        self.inverse = np.linalg.inv(np.swapaxes(self.corners[:, 1:] - self.corners[:, :1],
                                                 1, 2))
        self.tree = cKDTree(self.corners.mean(axis=1))
        flat = self.corners.reshape(-1, gdim)
        self.box = np.vstack([flat.min(axis=0), flat.max(axis=0)])

    def cells(self, points: np.ndarray) -> np.ndarray:
        """For each point the local cell that holds it; -1 where none of the candidates
        does."""
        found = np.full(len(points), -1, dtype=np.int32)
        if not (len(points) and self.count):
            return found
        for k in CANDIDATES:
            left = np.flatnonzero(found < 0)
            for start in range(0, len(left), CHUNK):
                rows = left[start:start + CHUNK]
                found[rows] = self._in_candidates(points[rows, :self.gdim], min(k, self.count))
        return found

    def evaluate(self, points: np.ndarray, sources) -> tuple[np.ndarray, np.ndarray]:
        """Which points this rank's cells hold, and the sources' values there."""
        cell = self.cells(points)
        found = cell >= 0
        if not found.any():
            return found, np.zeros((0, sum(f.function_space.dofmap.bs for f in sources)))
        return found, np.hstack([f.eval(points[found], cell[found]) for f in sources])

    def _in_candidates(self, points: np.ndarray, k: int) -> np.ndarray:
        _, candidates = self.tree.query(points, k=k)
        candidates = candidates.reshape(len(points), k)
        offset = points[:, None, :] - self.corners[candidates, 0]  # (points, k, gdim)
        lam = np.einsum("pkij,pkj->pki", self.inverse[candidates], offset)
        lowest = np.minimum(lam.min(axis=2), 1.0 - lam.sum(axis=2))  # the smallest coordinate
        best = np.argmax(lowest, axis=1)
        rows = np.arange(len(points))
        # a node on a face or an edge lies in several cells, any of which gives its value;
        # the coordinates are relative to the cell: round-off on a face is ~1e-15
        return np.where(lowest[rows, best] >= -1e-10, candidates[rows, best], -1)


def _evaluated_elsewhere(comm, locator: _Locator, points: np.ndarray,
                         sources) -> tuple[np.ndarray, np.ndarray]:
    """Which of ``points`` another rank's old cells hold, and the sources' values there:
    each rank sends the points inside another's box of old cells to it, which locates and
    evaluates them (two all-to-alls)."""
    width = sum(f.function_space.dofmap.bs for f in sources)
    asked = []
    for rank, box in enumerate(comm.allgather(locator.box)):
        inside = (np.zeros(len(points), dtype=bool) if box is None or rank == comm.rank
                  else np.all((points[:, :locator.gdim] >= box[0])
                              & (points[:, :locator.gdim] <= box[1]), axis=1))
        asked.append(np.flatnonzero(inside))
    received = comm.alltoall([points[rows] for rows in asked])
    answers = comm.alltoall([locator.evaluate(p, sources) for p in received])
    found = np.zeros(len(points), dtype=bool)
    values = np.zeros((len(points), width))
    for rows, (hit, vals) in zip(asked, answers, strict=True):
        new = ~found[rows[hit]]  # the first rank to hold a point gives its value
        values[rows[hit][new]] = vals[new]
        found[rows[hit][new]] = True
    return found, values[found]


def _coincident(nodes: np.ndarray, old_nodes: np.ndarray, tolerance: float) -> np.ndarray:
    """For each node the index of the old node at the same point; -1 where none is."""
    index = np.full(len(nodes), -1, dtype=np.int64)
    if len(nodes) and len(old_nodes):
        distance, nearest = cKDTree(old_nodes).query(nodes, distance_upper_bound=tolerance)
        hit = np.isfinite(distance)
        index[hit] = nearest[hit]
    return index


def _from_other_ranks(comm, nodes: np.ndarray, old_nodes: np.ndarray, old: np.ndarray,
                      tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Which of ``nodes`` another rank holds in its owned old nodes, and their values:
    each rank sends every other the owned old nodes inside that rank's box of missing
    nodes (one all-to-all; the boxes of a partition overlap little)."""
    box = (np.vstack([nodes.min(axis=0) - tolerance, nodes.max(axis=0) + tolerance])
           if len(nodes) else None)
    parcels = []
    for rank, other in enumerate(comm.allgather(box)):
        inside = (np.zeros(len(old_nodes), dtype=bool) if other is None or rank == comm.rank
                  else np.all((old_nodes >= other[0]) & (old_nodes <= other[1]), axis=1))
        parcels.append((old_nodes[inside], old[inside]))
    received = comm.alltoall(parcels)
    points = np.vstack([p for p, _ in received])
    index = _coincident(nodes, points, tolerance)
    found = index >= 0
    return found, np.vstack([v for _, v in received])[index[found]]
