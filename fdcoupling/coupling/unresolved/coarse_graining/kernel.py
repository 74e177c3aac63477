# SPDX-License-Identifier: MIT
"""Statistical kernel: each particle spread over the cells by a Gaussian of bandwidth b,
W_ic ~ exp(-|x_c - X_i|^2 / b^2) |c| (the heat kernel of pseudo-time b^2 / 4, so that it
matches the diffusion method of the same b), cut at 3 b and renormalised to sum to one:
cells a wall cuts off give their share to the others (volume stays conserved)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from fdcoupling._dolfinx import MPI, dolfinx
from fdcoupling.coupling.base import scatter_add
from fdcoupling.coupling.resolved.locate import ball_members
from fdcoupling.coupling.unresolved.coarse_graining.cellwise import Cellwise
from fdcoupling.errors import InputError

__all__ = ["METHOD", "GaussianKernel"]

#: the kernel is cut at this many bandwidths
CUTOFF = 3.0


class GaussianKernel(Cellwise):
    """A Gaussian kernel of ``bandwidth`` b on the cells of ``mesh``."""

    def __init__(self, mesh, bandwidth: float, distributed: bool = False) -> None:
        if not bandwidth > 0:
            raise InputError(f"coupling: the kernel bandwidth must be positive, got {bandwidth}")
        super().__init__(mesh, distributed)
        self.bandwidth = float(bandwidth)
        tdim, gdim = mesh.topology.dim, mesh.geometry.dim
        cells = np.arange(self.num_owned, dtype=np.int32)
        self.midpoints = dolfinx.mesh.compute_midpoints(mesh, tdim, cells)[:, :gdim]
        self.tree = cKDTree(self.midpoints) if len(cells) else None

    def weights(self, centres, radii=None):
        centres = np.asarray(centres, dtype=float)[:, : self.midpoints.shape[1]]
        n = len(centres)
        if self.tree is None or not n:
            cell = particle = np.empty(0, np.int64)
        else:
            cell, particle = ball_members(self.tree, centres,
                                          np.full(n, CUTOFF * self.bandwidth))
        r2 = np.sum((self.midpoints[cell] - centres[particle]) ** 2, axis=1)
        w = np.exp(-r2 / self.bandwidth**2) * self.cell_volume[cell]
        total = np.zeros(n)
        scatter_add(total, particle, w)
        self.mesh.comm.Allreduce(MPI.IN_PLACE, total, op=MPI.SUM)
        if np.any(total <= 0):
            i = int(np.argmax(total <= 0))
            raise InputError(f"coupling: particle {i} at {centres[i].tolist()} has no cell "
                             f"within {CUTOFF:g} bandwidths")
        return particle, cell, w / total[particle]


METHOD = GaussianKernel
