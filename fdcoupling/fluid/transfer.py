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
all-to-all of the old nodes inside each rank's box of unmatched ones).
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


def interpolate_onto(targets: Sequence[dolfinx.fem.Function],
                     sources: Sequence[dolfinx.fem.Function]) -> tuple[int, int]:
    """Set each target to its source interpolated onto the target's mesh.

    The targets share one Lagrange space and the sources another on the old mesh (same
    element, same domain). Returns this rank's cells interpolated and its cells in all
    (what the copy saved). Collective.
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
    for k, target in enumerate(targets):
        target.x.array.reshape(-1, bs)[same] = values[same, k * bs:(k + 1) * bs]
    cell_nodes = space.dofmap.list
    cells = np.flatnonzero(~same[cell_nodes].all(axis=1)).astype(np.int32)
    data = dolfinx.fem.create_interpolation_data(space, old_space, cells)
    for target, source in zip(targets, sources, strict=True):
        target.interpolate_nonmatching(source, cells, data)
        target.x.scatter_forward()
    return len(cells), len(cell_nodes)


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
