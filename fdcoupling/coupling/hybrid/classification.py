# SPDX-License-Identifier: MIT
"""Each particle treated as its size against the mesh requires.

A particle is *resolved* when the forcing's cells cover it finely enough (at least
:data:`~fdcoupling.coupling.base.MIN_CELLS_PER_DIAMETER` cells per diameter, the local
cell size measured as the forcing's up-front check does), *unresolved* when it spans at
most :data:`~fdcoupling.coupling.base.MAX_DIAMETER_PER_CELL` of the smallest cells (the
unresolved step's own check). In between, neither the penalty (it needs cells inside the
particle) nor the volume averaging (it needs many particles per cell volume) models it;
such particles are refused with the two ways out.
"""

from __future__ import annotations

import typing

import numpy as np

from fdcoupling.coupling.base import MAX_DIAMETER_PER_CELL, MIN_CELLS_PER_DIAMETER
from fdcoupling.errors import InputError

__all__ = ["Classification", "classify"]


class Classification(typing.NamedTuple):
    """Per particle: resolved or not, and the two measures it was judged by."""

    #: True for the particles the forcing resolves, False for the unresolved ones
    resolved: np.ndarray
    #: diameter over the local cell size (the forcing's measure)
    cells_per_diameter: np.ndarray
    #: diameter over the smallest cell's equivalent size (the unresolved step's)
    diameter_per_cell: np.ndarray
    #: the resolved ones' cells per diameter are what a following mesh is asked for, not
    #: measured (it lands within a factor sqrt(2), gmsh's tetrahedra at about 1 / 1.3)
    asked: bool = False

    def lines(self, diameter: np.ndarray) -> list[str]:
        """What ``check`` prints: per particle size, how many of each and why."""
        out = []
        for d in np.unique(diameter):
            mine = diameter == d
            res = self.resolved[mine]
            parts = []
            if res.any():
                least = self.cells_per_diameter[mine][res].min()
                parts.append(f"{int(res.sum())} resolved ("
                             + (f"d / {least:.3g} asked of the following mesh" if self.asked
                                else f"{least:.3g} cells per diameter or more")
                             + f", >= {MIN_CELLS_PER_DIAMETER:g})")
            if not res.all():
                parts.append(f"{int((~res).sum())} unresolved "
                             f"({self.diameter_per_cell[mine][~res].max():.3g} smallest "
                             f"cells per diameter, <= {MAX_DIAMETER_PER_CELL:g})")
            out.append(f"d = {d:.4g}: " + ", ".join(parts))
        return out


def classify(diameter: np.ndarray, local_cell: np.ndarray, smallest_cell: float,
             *, min_cells_per_diameter: float = MIN_CELLS_PER_DIAMETER,
             max_diameter_per_cell: float = MAX_DIAMETER_PER_CELL,
             refined: float | None = None) -> Classification:
    """Classify particles of ``diameter`` by ``local_cell`` (each one's local cell size,
    :func:`~fdcoupling.coupling.resolved.locate.local_cell_size`) and the mesh's
    ``smallest_cell`` (:func:`~fdcoupling.coupling.unresolved.fields.equivalent_cell_size`);
    refuse any that is neither, with the mesh sizes that would take it. ``refined``: the
    cells per diameter a following mesh will give every particle it refines around
    (dynamic refinement, on a base mesh): then each particle that is not unresolved is
    resolved, at that."""
    d = np.asarray(diameter, dtype=float)
    cpd = d / np.asarray(local_cell, dtype=float)
    dpc = d / float(smallest_cell)
    if refined is not None:
        resolved = dpc > max_diameter_per_cell
        return Classification(resolved, np.where(resolved, float(refined), cpd), dpc,
                              asked=True)
    resolved = cpd >= min_cells_per_diameter
    between = ~resolved & (dpc > max_diameter_per_cell)
    if np.any(between):
        i = int(np.flatnonzero(between)[0])
        raise InputError(
            f"coupling: particle {i} (d = {d[i]:.4g}) is neither resolved nor unresolved: "
            f"{cpd[i]:.2f} cells per diameter where it is (the forcing needs "
            f"{min_cells_per_diameter:g}) and {dpc[i]:.2f} of the smallest cells "
            f"(h = {smallest_cell:.3g}; unresolved coupling takes at most "
            f"{max_diameter_per_cell:g}); {int(np.count_nonzero(between))} particle(s) are in "
            f"that band: refine the mesh to h <= {d[i] / min_cells_per_diameter:.3g} around "
            f"them to resolve them (meshing.Refinement; a scene's domain.refine), or keep every "
            f"cell at h >= {d[i] / max_diameter_per_cell:.3g} to treat them unresolved")
    return Classification(resolved, cpd, dpc)
