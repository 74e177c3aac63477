# SPDX-License-Identifier: MIT
"""Coarse graining: particle quantities (volume, momentum, force) to fields on the fluid
mesh, and fields back to the particles.

Each method is a file with one class, made by name (:data:`METHODS`, :func:`make`). All
share one form (each takes the particles' ``radii`` too, which only the divided-volume
method uses): ``deposit(centres, quantities)`` turns extensive particle quantities q_i
into a density field rho with int rho dx = sum_i q_i (volume, momentum and force are
conserved), and ``interpolate(field)`` is its adjoint, u_i = int W_i u dx with the same
particle kernels W_i, so that sum_i q_i u_i = int rho u dx: what the fluid gives the
particles, the particles give back (momentum is exchanged without loss). Fields are
distributed as the mesh is; particles are either replicated on every rank or, for the
methods of :data:`~fdcoupling.coupling.base.DISTRIBUTED_COARSE_GRAININGS`, given to the
rank whose cell holds each (:class:`~fdcoupling.coupling.routing.Route`).

- :mod:`.centroid`: the cell holding the centre (PCM): simple, but not smooth in space
  or time once cells are near the particle size;
- :mod:`.divided_volume`: the particle's volume split over the cells it overlaps by
  sub-points (DPVM): no solid fraction above one from one particle, still cellwise;
- :mod:`.kernel`: a Gaussian of bandwidth b over the cells, renormalised at walls;
- :mod:`.diffusion`: the point sources diffused for a pseudo-time T = b^2 / 4 in implicit
  steps with no-flux walls (Sun & Xiao 2015, J. Comput. Phys. 297:149).
"""

from __future__ import annotations

import importlib

import numba
import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.base import COARSE_GRAININGS, DISTRIBUTED_COARSE_GRAININGS
from fdcoupling.errors import InputError

__all__ = ["METHODS", "OwnedCells", "component_loads", "make"]

#: name -> module (the names are the coupling layer's)
METHODS = {name: name.replace("-", "_") for name in COARSE_GRAININGS}


def make(method: str, mesh, distributed: bool = False, **parameters):
    """The coarse graining ``method`` on ``mesh`` (its parameters by keyword);
    ``distributed``: each rank gives it only the particles its cells hold
    (:class:`OwnedCells`), which the methods whose particle kernels reach past the
    particle's cell cannot take."""
    if method not in METHODS:
        raise InputError(f"coupling: unknown coarse graining {method!r}; known: "
                         f"{', '.join(sorted(METHODS))}")
    if distributed and method not in DISTRIBUTED_COARSE_GRAININGS:
        raise InputError(f"coupling: the {method} coarse graining spreads a particle over "
                         "cells of other ranks, so it needs every particle on every rank; "
                         "with distributed particles use one of "
                         f"{list(DISTRIBUTED_COARSE_GRAININGS)}")
    cls = importlib.import_module(f"{__name__}.{METHODS[method]}").METHOD
    return cls(mesh, distributed=distributed, **parameters)


#: the most cells a walk from a point's last cell visits before the tree is asked (a
#: particle moves less than a cell per step, so it is found within a cell or two)
WALK_CELLS = 4


@numba.njit(cache=True)
def _coordinate(inverse: np.ndarray, origin: np.ndarray, point: np.ndarray, a: int) -> float:
    """The barycentric coordinate of ``point`` for vertex a + 1 of the simplex of inverse
    affine map ``inverse`` and first vertex ``origin``."""
    coordinate = 0.0
    for b in range(origin.shape[0]):
        coordinate += inverse[a, b] * (point[b] - origin[b])
    return coordinate


@numba.njit(cache=True)
def _lowest(inverse: np.ndarray, origin: np.ndarray, point: np.ndarray) -> tuple:
    """The smallest barycentric coordinate of ``point`` in the simplex and its vertex (0:
    the origin)."""
    lowest, vertex, total = np.inf, 0, 0.0
    for a in range(origin.shape[0]):
        coordinate = _coordinate(inverse, origin, point, a)
        total += coordinate
        if coordinate < lowest:
            lowest, vertex = coordinate, a + 1
    if 1.0 - total < lowest:
        lowest, vertex = 1.0 - total, 0
    return lowest, vertex


@numba.njit(cache=True)
def _walk(start, points, across, inverse, origin, tolerance, steps):
    """Per point, the cell holding it found by walking from ``start`` (-1: no start)
    through the facet facing away from it, ``across[c, k]`` being the cell beyond the facet
    of c opposite its vertex k; -1 where the walk leaves the cells or takes more than
    ``steps`` cells."""
    found = np.full(len(start), -1, dtype=np.int32)
    for i in range(len(start)):
        c = start[i]
        for _ in range(steps):
            if c < 0:
                break
            lowest, vertex = _lowest(inverse[c], origin[c], points[i])
            if lowest >= -tolerance:
                found[i] = c
                break
            c = across[c, vertex]
    return found


@numba.njit(cache=True)
def _barycentric(cells, points, inverse, origin):
    """The barycentric coordinates (m x gdim + 1) of each point in its cell, the first
    vertex's first."""
    gdim = origin.shape[1]
    out = np.empty((len(cells), gdim + 1))
    for i in range(len(cells)):
        c = cells[i]
        for a in range(gdim):
            out[i, a + 1] = _coordinate(inverse[c], origin[c], points[i], a)
        out[i, 0] = 1.0 - out[i, 1:].sum()
    return out


@numba.njit(cache=True)
def _first_holding(offsets, candidates, points, inverse, origin, tolerance):
    """Per point, the first of its candidate cells (``candidates[offsets[i]:offsets[i +
    1]]``) that holds it, -1 where none does."""
    found = np.full(len(offsets) - 1, -1, dtype=np.int32)
    for i in range(len(found)):
        for k in range(offsets[i], offsets[i + 1]):
            c = candidates[k]
            if _lowest(inverse[c], origin[c], points[i])[0] >= -tolerance:
                found[i] = c
                break
    return found


def _across_facets(mesh, cells: int) -> np.ndarray:
    """(cells, tdim + 1): the owned cell beyond the facet of each owned cell opposite its
    k-th geometry vertex (-1: a boundary or another rank's cell); collective (facets)."""
    topology, tdim = mesh.topology, mesh.topology.dim
    topology.create_connectivity(tdim - 1, tdim)
    topology.create_connectivity(tdim, tdim - 1)
    own = np.arange(cells, dtype=np.int32)
    facets = topology.connectivity(tdim, tdim - 1).array.reshape(-1, tdim + 1)[:cells]
    # which vertex of the cell each facet lacks, in geometry nodes
    nodes = dolfinx.mesh.entities_to_geometry(mesh, tdim, own)[:, :tdim + 1]
    facet_nodes = dolfinx.mesh.entities_to_geometry(mesh, tdim - 1, facets.ravel())
    facet_nodes = facet_nodes[:, :tdim].reshape(cells, tdim + 1, tdim)
    held = (nodes[:, :, None, None] == facet_nodes[:, None, :, :]).any(axis=3)
    opposite = np.argmin(held, axis=1)  # (cells, facets): the vertex facet j lacks
    f2c = topology.connectivity(tdim - 1, tdim)
    start, count = f2c.offsets[facets], np.diff(f2c.offsets)[facets]
    first = f2c.array[start]
    second = np.where(count > 1, f2c.array[np.minimum(start + 1, len(f2c.array) - 1)], -1)
    beyond = np.where(first == own[:, None], second, first)
    beyond[beyond >= cells] = -1  # ghosts are another rank's
    across = np.full((cells, tdim + 1), -1, dtype=np.int32)
    np.put_along_axis(across, opposite, beyond.astype(np.int32), axis=1)
    return across


def component_loads(space, expression) -> list:
    """The forms int e_k v dx of each component e_k of the UFL ``expression`` (one for a
    scalar) tested with ``space``: the right-hand sides of its L2 projection there."""
    v = ufl.TestFunction(space)
    shape = expression.ufl_shape
    parts = [expression] if not shape else [expression[k] for k in range(shape[0])]
    return [dolfinx.fem.form(e * v * ufl.dx) for e in parts]


class OwnedCells:
    """Which owned cell holds each point, on the one rank that takes it (collective): a
    bounding-box tree of the owned cells, each cell's inverse affine map and the cell
    beyond each of its facets, built once, and the last answer kept, since a step
    deposits and interpolates at the same centres. Each point is first walked from the
    cell the last call found it in, across the facet of its most negative barycentric
    coordinate (particles move less than a cell per step); the tree is asked only for the
    points the walk misses. The loops are compiled. Affine (straight-sided) simplices.

    ``distributed``: each rank is given only the points its cells hold (the rows a
    :class:`~fdcoupling.coupling.routing.Route` brought, which :meth:`candidate_ranks`,
    :meth:`walk` and :meth:`find` serve), whose cells :meth:`seed` gives; nothing is then
    reduced over the ranks, and a point must lie in an owned cell.
    """

    #: a point this far outside a cell (in barycentric coordinates) still counts as in it
    TOLERANCE = 1e-10

    def __init__(self, mesh, distributed: bool = False) -> None:
        self.mesh = mesh
        self.distributed = bool(distributed)
        tdim, gdim = mesh.topology.dim, mesh.geometry.dim
        owned = np.arange(mesh.topology.index_map(tdim).size_local, dtype=np.int32)
        self.tree = dolfinx.geometry.bb_tree(mesh, tdim, entities=owned) if len(owned) else None
        vertices = mesh.geometry.x[mesh.geometry.dofmaps[0][owned]][:, :, :gdim]
        self._origin = np.ascontiguousarray(vertices[:, 0])
        edges = np.transpose(vertices[:, 1:] - vertices[:, :1], (0, 2, 1))
        self._inverse = np.linalg.inv(edges) if len(owned) else np.zeros((0, gdim, gdim))
        self._across = _across_facets(mesh, len(owned))
        self._last: tuple[np.ndarray, np.ndarray] | None = None
        #: the global tree of the ranks' bounding boxes (None: not built; False: every
        #: rank is a candidate)
        self._ranks = None
        #: the owned cell of each point of the last call found here (-1: none), the next
        #: call's first guess
        self._here = np.zeros(0, dtype=np.int32)

    def barycentric(self, cells: np.ndarray, points: np.ndarray) -> np.ndarray:
        """The barycentric coordinates (m x gdim + 1) of each point in the owned cell
        given for it, in the order of the cell's geometry nodes (that of its P1 dofs)."""
        return _barycentric(np.asarray(cells, dtype=np.int32),
                            np.ascontiguousarray(points, dtype=float), self._inverse,
                            self._origin)

    def candidate_ranks(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, rank) of every rank whose owned cells' bounding box holds a point
        (collective the first time: DOLFINx's global tree of the ranks' boxes)."""
        comm = self.mesh.comm
        if self._ranks is None:
            if comm.allreduce(self.tree is None, op=MPI.LOR):  # a rank without cells
                self._ranks = False
            else:
                self._ranks = self.tree.create_global_tree(comm)
        points = np.ascontiguousarray(points, dtype=np.float64)
        if self._ranks is False:
            return (np.repeat(np.arange(len(points)), comm.size),
                    np.tile(np.arange(comm.size), len(points)))
        hits = dolfinx.geometry.compute_collisions_points(self._ranks, points)
        return (np.repeat(np.arange(len(points)), np.diff(hits.offsets)),
                hits.array.astype(np.int64))

    def find(self, points: np.ndarray) -> np.ndarray:
        """The owned cell holding each point here (-1: none), searched from scratch."""
        return self._find(np.ascontiguousarray(points, dtype=float))

    def walk(self, points: np.ndarray, start: np.ndarray) -> np.ndarray:
        """The owned cell holding each point found by a walk of at most
        :data:`WALK_CELLS` cells from ``start`` (-1: not found so, or no start)."""
        return _walk(np.asarray(start, dtype=np.int32),
                     np.ascontiguousarray(points, dtype=float), self._across, self._inverse,
                     self._origin, self.TOLERANCE, WALK_CELLS)

    def _find(self, points: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
        """The owned cell holding each point here (-1: none); ``guess``: a cell per point
        to walk from (a particle mostly stays in its cell or a neighbour from one step to
        the next), the tree for the points the walk does not find (compiled: numpy's
        barycentric test was half the particles' work, the tree most of the rest)."""
        cells = np.full(len(points), -1, dtype=np.int32)
        if self.tree is None or not len(points):
            return cells
        todo = np.arange(len(points))
        if guess is not None:
            cells = self.walk(points, guess)
            todo = np.flatnonzero(cells < 0)
        candidates = dolfinx.geometry.compute_collisions_points(self.tree, points[todo])
        cells[todo] = _first_holding(candidates.offsets, candidates.array, points[todo],
                                     self._inverse, self._origin, self.TOLERANCE)
        return cells

    def __call__(self, points: np.ndarray, outside_ok: bool = False) -> np.ndarray:
        """For each point (n x 3), the local index of the owned cell holding it on the one
        rank that takes it (the lowest that has one), -1 on the others; a point outside
        the mesh is an error unless ``outside_ok`` (then -1 on every rank)."""
        points = np.ascontiguousarray(points, dtype=float)
        if self._last is not None and np.array_equal(self._last[0], points):
            return self._last[1]
        mesh = self.mesh
        guess = self._here if len(self._here) == len(points) else None
        cells = self._here = self._find(points, guess)
        if self.distributed:
            lost = np.flatnonzero(cells < 0)
            if len(lost) and not outside_ok:
                raise InputError(f"coupling: particle {int(lost[0])} at "
                                 f"{points[lost[0]].tolist()} is in no cell of rank "
                                 f"{mesh.comm.rank}, where it was sent")
            self._last = (points.copy(), cells)
            return cells
        rank = np.where(cells >= 0, mesh.comm.rank, mesh.comm.size).astype(np.int64)
        first = np.empty_like(rank)
        mesh.comm.Allreduce(rank, first, op=MPI.MIN)
        if not outside_ok and np.any(first == mesh.comm.size):
            i = int(np.argmax(first == mesh.comm.size))
            raise InputError(f"coupling: particle {i} at {points[i].tolist()} lies outside "
                             "the fluid mesh")
        result = np.where(first == mesh.comm.rank, cells, -1)
        self._last = (points.copy(), result)
        return result

    def seed(self, points: np.ndarray, cells: np.ndarray) -> None:
        """The owned cells of ``points`` known already (a route's): the next call at these
        points answers them without a search (distributed only)."""
        points = np.ascontiguousarray(points, dtype=float)
        self._here = np.asarray(cells, dtype=np.int32)
        self._last = (points.copy(), self._here)

    def combine(self, rows: np.ndarray) -> None:
        """Per-point ``rows`` each rank filled for the points it took, summed in place over
        the ranks where every rank is given every point (replicated); distributed, each
        rank's rows are its own points' already."""
        if not self.distributed:
            self.mesh.comm.Allreduce(MPI.IN_PLACE, rows, op=MPI.SUM)
