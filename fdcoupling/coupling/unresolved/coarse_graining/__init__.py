# SPDX-License-Identifier: MIT
"""Coarse graining: particle quantities (volume, momentum, force) to fields on the fluid
mesh, and fields back to the particles.

Each method is a file with one class, made by name (:data:`METHODS`, :func:`make`). All
share one form: ``deposit(centres, quantities)`` turns extensive particle quantities q_i
into a density field rho with int rho dx = sum_i q_i (volume, momentum and force are
conserved), and ``interpolate(field)`` is its adjoint, u_i = int W_i u dx with the same
particle kernels W_i, so that sum_i q_i u_i = int rho u dx: what the fluid gives the
particles, the particles give back (momentum is exchanged without loss). Particles are
replicated on every rank; fields are distributed as the mesh is.

- :mod:`.centroid`: the cell holding the centre (PCM): simple, but not smooth in space
  or time once cells are near the particle size;
- :mod:`.kernel`: a Gaussian of bandwidth b over the cells, renormalised at walls;
- :mod:`.diffusion`: the point sources diffused for a pseudo-time T = b^2 / 4 in implicit
  steps with no-flux walls (Sun & Xiao 2015, J. Comput. Phys. 297:149).
"""

from __future__ import annotations

import importlib

import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx
from fdcoupling.errors import InputError

__all__ = ["METHODS", "make", "owned_cells"]

#: name -> module
METHODS = {"centroid": "centroid", "kernel": "kernel", "diffusion": "diffusion"}


def make(method: str, mesh, **parameters):
    """The coarse graining ``method`` on ``mesh`` (its parameters by keyword)."""
    if method not in METHODS:
        raise InputError(f"coupling: unknown coarse graining {method!r}; known: "
                         f"{', '.join(sorted(METHODS))}")
    module = importlib.import_module(f"{__name__}.{METHODS[method]}")
    return module.METHOD(mesh, **parameters)


def owned_cells(mesh, points: np.ndarray) -> np.ndarray:
    """For each point (n x 3), the local index of the owned cell holding it on the one rank
    that takes it (the lowest that has one), -1 on the others (collective)."""
    tdim = mesh.topology.dim
    owned = np.arange(mesh.topology.index_map(tdim).size_local, dtype=np.int32)
    points = np.ascontiguousarray(points, dtype=float)
    cells = np.full(len(points), -1, dtype=np.int32)
    if len(owned) and len(points):
        tree = dolfinx.geometry.bb_tree(mesh, tdim, entities=owned)
        candidates = dolfinx.geometry.compute_collisions_points(tree, points)
        colliding = dolfinx.geometry.compute_colliding_cells(mesh, candidates, points)
        found = np.diff(colliding.offsets) > 0
        cells[found] = colliding.array[colliding.offsets[:-1][found]]
    rank = np.where(cells >= 0, mesh.comm.rank, mesh.comm.size).astype(np.int64)
    first = np.empty_like(rank)
    mesh.comm.Allreduce(rank, first, op=MPI.MIN)
    if np.any(first == mesh.comm.size):
        i = int(np.argmax(first == mesh.comm.size))
        raise InputError(f"coupling: particle {i} at {points[i].tolist()} lies outside the "
                         "fluid mesh")
    return np.where(first == mesh.comm.rank, cells, -1)
