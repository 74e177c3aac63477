# SPDX-License-Identifier: MIT
"""Hybrid coupling: resolved and unresolved particles in one fluid (docs/method.md,
"Hybrid coupling").

- :mod:`.classification`: which particles the mesh resolves, which are small enough for the
  volume-averaged equations, and the band between them that neither mode can take;
- :mod:`.step`: the hybrid coupled step (:class:`~.step.HybridStep`): one DEM for both
  populations, the unresolved deposit and read around the resolved forcing's solve.
"""

from __future__ import annotations

from fdcoupling._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    "Classification": "fdcoupling.coupling.hybrid.classification",
    "classify": "fdcoupling.coupling.hybrid.classification",
    "HybridStep": "fdcoupling.coupling.hybrid.step",
})
