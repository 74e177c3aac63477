# SPDX-License-Identifier: MIT
"""Divided particle volume method (DPVM): each particle's quantity split over the cells its
volume overlaps, by sub-points that stand for equal parts of the sphere (CFDEM's "divided"
void fraction uses 29; here the 81 points of a 5 x 5 x 5 grid of spacing 0.4 r that lie
inside it). A particle no longer puts more than its own volume into one cell, so one
particle alone cannot make the solid fraction exceed one, and it moves across a face
gradually, not at once; the field stays cellwise and is as rough as the cells. Sub-points
outside the mesh (a particle at a wall) give their share to the others."""

from __future__ import annotations

import itertools

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.coupling.unresolved.coarse_graining.cellwise import Cellwise
from fdcoupling.errors import InputError

__all__ = ["METHOD", "DividedVolume", "SAMPLES"]


def _samples(per_axis: int = 5) -> np.ndarray:
    axis = (np.arange(per_axis) - (per_axis - 1) / 2) * (2.0 / per_axis)
    grid = np.array(list(itertools.product(axis, repeat=3)))
    inside = grid[np.sum(grid**2, axis=1) <= 1.0 + 1e-12]
    # drawn in so that their spread is the sphere's: mean |p|^2 = 3/5
    return inside * np.sqrt(0.6 / np.mean(np.sum(inside**2, axis=1)))


#: the sub-points of the unit sphere, each standing for an equal share of its volume (their
#: centroid is the centre, their second moment the sphere's)
SAMPLES = _samples()


class DividedVolume(Cellwise):
    """DPVM on the cells of ``mesh``."""

    def weights(self, centres, radii=None):
        if radii is None:
            raise InputError("coupling: the divided-volume coarse graining needs the "
                             "particles' radii")
        centres = np.asarray(centres, dtype=float)
        n, k = len(centres), len(SAMPLES)
        gdim = self.mesh.geometry.dim
        points = (centres[:, None, :gdim] + np.asarray(radii, float)[:, None, None]
                  * SAMPLES[None, :, :gdim]).reshape(-1, gdim)
        if gdim < 3:
            points = np.column_stack([points, np.zeros(len(points))])
        cells = self.locate(points, outside_ok=True)
        mine = np.flatnonzero(cells >= 0)
        particle = mine // k
        found = np.bincount(particle, minlength=n).astype(float)
        self.mesh.comm.Allreduce(MPI.IN_PLACE, found, op=MPI.SUM)
        if np.any(found == 0):
            i = int(np.argmax(found == 0))
            raise InputError(f"coupling: particle {i} at {centres[i].tolist()} lies outside "
                             "the fluid mesh")
        return particle, cells[mine].astype(np.int64), 1.0 / found[particle]

    def evaluate(self, centres, values, radii=None):
        """The field averaged over each particle's sub-points (its own volume's share)."""
        return self.interpolate(centres, values, radii)


METHOD = DividedVolume
