# SPDX-License-Identifier: MIT
"""Lagrange functions moved onto another mesh of the same domain (a remesh).

DOLFINx's non-matching interpolation locates every interpolation point of the new mesh
in the old one (bounding-box tree, then a distance test per candidate cell): for a 3D
P2 velocity that was two thirds of a remesh. A mesh re-made from the same base by edge
bisection keeps most points of the old one (all of them away from the particles, and the
vertices and midpoints of the cells both meshes refined alike), and a Lagrange function's
value at one of its own nodes is its coefficient there: those coefficients are copied,
and only the cells that hold a new point are interpolated. The nodes are matched on each
rank alone: under MPI the new mesh is partitioned anew, and a node whose old copy is on
another rank goes the interpolation's way.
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
    nodes = space.tabulate_dof_coordinates()
    old_nodes = old_space.tabulate_dof_coordinates()
    extent = space.mesh.comm.allreduce(float(np.ptp(nodes, axis=0).max()) if len(nodes)
                                       else 0.0, op=MPI.MAX)
    same = np.zeros(len(nodes), dtype=bool)
    index = np.zeros(len(nodes), dtype=np.int64)
    if len(nodes) and len(old_nodes):
        distance, index = cKDTree(old_nodes).query(nodes, distance_upper_bound=COINCIDENT
                                                   * extent)
        same = np.isfinite(distance)
    bs, old_bs = space.dofmap.bs, old_space.dofmap.bs
    for target, source in zip(targets, sources, strict=True):
        values = target.x.array.reshape(-1, bs)
        values[same] = source.x.array.reshape(-1, old_bs)[index[same]]
    cell_nodes = space.dofmap.list
    cells = np.flatnonzero(~same[cell_nodes].all(axis=1)).astype(np.int32)
    data = dolfinx.fem.create_interpolation_data(space, old_space, cells)
    for target, source in zip(targets, sources, strict=True):
        target.interpolate_nonmatching(source, cells, data)
        target.x.scatter_forward()
    return len(cells), len(cell_nodes)

