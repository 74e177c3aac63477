# SPDX-License-Identifier: MIT
"""Particle centroid method (PCM): each particle's quantity goes to the cell holding its
centre. The cheapest, and the one the smoother methods start from; with cells near the
particle size its solid fraction can exceed one and jumps as particles cross faces."""

from __future__ import annotations

import numpy as np

from fdcoupling.coupling.unresolved.coarse_graining.cellwise import Cellwise

__all__ = ["METHOD", "Centroid"]


class Centroid(Cellwise):
    """PCM on the cells of ``mesh``."""

    def weights(self, centres, radii=None):
        cells = self.locate(centres)
        mine = np.flatnonzero(cells >= 0)
        return mine, cells[mine].astype(np.int64), np.ones(len(mine))


METHOD = Centroid
