# SPDX-License-Identifier: MIT
"""Particles a rank owns taken to the ranks whose cells hold them, and back.

A distributed DEM (LAMMPS' spatial decomposition) and the fluid mesh (DOLFINx's graph
partition) split the domain differently: a particle's DEM owner need not hold the cell
its centre lies in. :class:`Route` asks the ranks whose part of the mesh could hold a
particle (the bounding boxes of their cells, DOLFINx's global bounding-box tree) which
cell does, and keeps the lowest rank that has one, as the replicated search does. It then
moves per-particle rows there (:meth:`Route.forward`) and the answers back
(:meth:`Route.backward`). Neither side keeps every particle: a rank sends and receives
only the particles it owns or whose cells it could hold.

DOLFINx's own :func:`dolfinx.geometry.determine_point_ownership` answers the same
question, but took 44 µs per point here (10⁴ points on one rank, beside a two-rank run;
its distance test for every candidate cell), 13 times the barycentric search of
:class:`~fdcoupling.coupling.unresolved.coarse_graining.OwnedCells` that this route uses,
measured together.
"""

from __future__ import annotations

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.errors import InputError

__all__ = ["Route"]


class Route:
    """Where the cells of this rank's particles are (collective over the mesh's ranks).

    Args:
        locator: the owned cells' search on the fluid mesh
            (:class:`~fdcoupling.coupling.unresolved.coarse_graining.OwnedCells`).
        points: the centres of the particles this rank owns (n x 3).

    A point in no cell is refused on every rank, with its coordinates. The rows arrive
    grouped by the rank that sent them, each group in the sender's order; :attr:`points`
    and :attr:`cells` are those of the arrived rows.
    """

    def __init__(self, locator, points: np.ndarray) -> None:
        self.comm = comm = locator.mesh.comm
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        n, size = len(points), comm.size
        # each point to every rank whose cells' bounding box holds it
        point, rank = locator.candidate_ranks(points)
        order = np.lexsort((point, rank))
        point, rank = point[order], rank[order]
        asked_count = np.bincount(rank, minlength=size).astype(np.int64)
        asking_count = np.empty_like(asked_count)
        comm.Alltoall(asked_count, asking_count)
        asked = self._exchange(points[point], asked_count, asking_count)
        cells = locator.find(asked)
        found = self._exchange((cells >= 0).astype(float), asking_count, asked_count) > 0
        # the lowest rank whose cell holds it, as the replicated search keeps
        owner = np.full(n, size, dtype=np.int64)
        np.minimum.at(owner, point[found], rank[found])
        lost = np.flatnonzero(owner == size)
        if comm.allreduce(len(lost)):  # refused on every rank, not only where it is
            first = [q for q in comm.allgather(points[lost[0]].tolist() if len(lost)
                                               else None) if q is not None][0]
            raise InputError(f"coupling: a particle at {first} lies outside the fluid mesh "
                             f"({comm.allreduce(len(lost))} such)")
        chosen = found & (rank == owner[point])
        kept = self._exchange(chosen.astype(float), asked_count, asking_count) > 0
        #: this rank's rows in the order they are sent (grouped by the cells' rank)
        self._order = point[chosen]
        self._sent = np.bincount(rank[chosen], minlength=size).astype(np.int64)
        source = np.repeat(np.arange(size), asking_count)
        self._received = np.bincount(source[kept], minlength=size).astype(np.int64)
        #: the arrived rows' cells (local, owned) and centres
        self.cells = cells[kept].astype(np.int32)
        self.points = asked[kept]

    def __len__(self) -> int:
        """The number of arrived rows (the particles in this rank's cells)."""
        return len(self.cells)

    def _exchange(self, rows: np.ndarray, send: np.ndarray, receive: np.ndarray
                  ) -> np.ndarray:
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        shape = rows.shape[1:]
        width = int(np.prod(shape, dtype=np.int64))
        out = np.empty((int(receive.sum()), width))
        counts_out, counts_in = send * width, receive * width
        self.comm.Alltoallv(
            [rows.reshape(len(rows), width), (counts_out, _offsets(counts_out)), MPI.DOUBLE],
            [out, (counts_in, _offsets(counts_in)), MPI.DOUBLE])
        return out.reshape((len(out),) + shape)

    def forward(self, rows: np.ndarray) -> np.ndarray:
        """This rank's per-particle ``rows`` (n x ...) at the ranks of their cells: the
        arrived rows (len(self) x ...)."""
        rows = np.asarray(rows, dtype=np.float64)
        return self._exchange(rows[self._order], self._sent, self._received)

    def backward(self, rows: np.ndarray) -> np.ndarray:
        """Rows of the arrived particles (len(self) x ...) back to the ranks that own the
        particles, in their order."""
        back = self._exchange(rows, self._received, self._sent)
        out = np.empty_like(back)
        out[self._order] = back
        return out


def _offsets(counts: np.ndarray) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
