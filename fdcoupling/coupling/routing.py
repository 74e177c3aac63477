# SPDX-License-Identifier: MIT
"""Particles a rank owns taken to the ranks whose cells hold them, and back.

A distributed DEM (LAMMPS' spatial decomposition) and the fluid mesh (DOLFINx's graph
partition) split the domain differently: a particle's DEM owner need not hold the cell
its centre lies in. :class:`Route` asks the ranks whose part of the mesh could hold a
particle (the bounding boxes of their cells, DOLFINx's global bounding-box tree) which
cell does, and keeps the lowest rank that has one, as the replicated search does; from the
next step on, each particle is first looked for where its cell was. It then moves
per-particle rows there (:meth:`Route.forward`) and the answers back
(:meth:`Route.backward`). Neither side keeps every particle: a rank sends and receives
only the particles it owns or whose cells it could hold.

DOLFINx's own :func:`dolfinx.geometry.determine_point_ownership` answers the same
question, but took 44 µs per point here (10⁴ points on one rank, beside a two-rank run;
its distance test for every candidate cell), 13 times the barycentric search of
:class:`~fdcoupling.coupling.unresolved.coarse_graining.OwnedCells` that this route uses,
measured together while that was numpy's (it is compiled since).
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
        previous: the route of these particles (the same rows, in the same order) at the
            last step, or None. Each particle is then first sent to the rank its cell was
            on and walked there from that cell (a particle moves less than a cell per
            step); only those it misses are searched from scratch. Any route whose rows
            are of as many particles serves: a wrong first guess costs that search, not
            the answer, since a cell is taken only where it holds the point.

    A point in no cell is refused on every rank, with its coordinates. The rows arrive
    grouped by the rank that sent them, each group in the sender's order; :attr:`points`
    and :attr:`cells` are those of the arrived rows. From scratch the lowest rank that
    holds a point takes it, as the replicated search does; from a previous route the rank
    that took it keeps it while its cells hold it (within the search's tolerance, on a
    facet between two ranks' cells, both do).
    """

    def __init__(self, locator, points: np.ndarray, previous: Route | None = None) -> None:
        self.comm = comm = locator.mesh.comm
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        n = len(points)
        #: per point of this rank, the rank whose cell holds it and that cell there
        self.rank_of = np.full(n, -1, dtype=np.int64)
        self.cell_of = np.full(n, -1, dtype=np.int64)
        walked = None if previous is None else self._walk(locator, points, previous)
        lost = np.flatnonzero(self.cell_of < 0)
        if comm.allreduce(len(lost)):
            self._search(locator, points, lost)
        elif walked is not None:  # every particle still on its rank: the same rows arrive
            self._order, self._sent, self._received = (previous._order, previous._sent,
                                                       previous._received)
            self.points, self.cells = walked
            return
        # the rows in the order they are sent: grouped by the cells' rank, each group in
        # this rank's order
        self._order = np.lexsort((np.arange(n), self.rank_of))
        self._sent = np.bincount(self.rank_of, minlength=comm.size).astype(np.int64)
        self._received = np.empty_like(self._sent)
        comm.Alltoall(self._sent, self._received)
        arrived = self.forward(np.column_stack([points, self.cell_of]))
        #: the arrived rows' cells (local, owned) and centres
        self.cells = np.rint(arrived[:, 3]).astype(np.int32)
        self.points = np.ascontiguousarray(arrived[:, :3])

    def _walk(self, locator, points: np.ndarray, previous: Route
              ) -> tuple[np.ndarray, np.ndarray] | None:
        """Each point sent to the rank its cell was on at ``previous`` and walked there
        from that cell (collective; a rank whose rows are not as many as then sends
        none). Where every rank sent its rows: the arrived points and the cells the walk
        found them in; else None."""
        usable = len(previous.rank_of) == len(points)
        senders = np.array(self.comm.allgather(usable))
        sent = previous._sent if usable else np.zeros_like(previous._sent)
        received = np.where(senders, previous._received, 0)
        source = np.repeat(np.arange(self.comm.size), previous._received)
        rows = points[previous._order] if usable else np.zeros((0, 3))
        arrived = self._exchange(rows, sent, received)
        cells = locator.walk(arrived, previous.cells[senders[source]])
        back = np.rint(self._exchange(cells.astype(float), received, sent))
        if usable:
            self.cell_of[previous._order] = back
            self.rank_of[self.cell_of >= 0] = previous.rank_of[self.cell_of >= 0]
        return (arrived, cells) if senders.all() else None

    def _search(self, locator, points: np.ndarray, lost: np.ndarray) -> None:
        """The ranks and cells of the ``lost`` points from scratch: each is asked of every
        rank whose cells' bounding box holds it, and the lowest whose cell does keeps it
        (collective)."""
        comm, size = self.comm, self.comm.size
        point, rank = locator.candidate_ranks(points[lost])
        order = np.lexsort((point, rank))
        point, rank = point[order], rank[order]
        asked_count = np.bincount(rank, minlength=size).astype(np.int64)
        asking_count = np.empty_like(asked_count)
        comm.Alltoall(asked_count, asking_count)
        cells = locator.find(self._exchange(points[lost][point], asked_count, asking_count))
        answer = np.rint(self._exchange(cells.astype(float), asking_count, asked_count))
        found = answer >= 0
        owner = np.full(len(lost), size, dtype=np.int64)
        np.minimum.at(owner, point[found], rank[found])
        nowhere = np.flatnonzero(owner == size)
        if comm.allreduce(len(nowhere)):  # refused on every rank, not only where it is
            first = [q for q in comm.allgather(points[lost[nowhere[0]]].tolist()
                                               if len(nowhere) else None) if q is not None]
            raise InputError(f"coupling: a particle at {first[0]} lies outside the fluid "
                             f"mesh ({comm.allreduce(len(nowhere))} such)")
        chosen = found & (rank == owner[point])
        self.rank_of[lost[point[chosen]]] = rank[chosen]
        self.cell_of[lost[point[chosen]]] = answer[chosen]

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
