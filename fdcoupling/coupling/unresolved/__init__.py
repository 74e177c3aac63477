# SPDX-License-Identifier: MIT
"""Unresolved coupling (particles smaller than the cells), beside the resolved one.

- :mod:`.drag`: the drag closures, each a file, chosen by name;
- :mod:`.forces`: the other fluid forces on a particle (pressure gradient, viscous stress,
  lift, virtual mass), each a file, chosen by name;
- :mod:`.coarse_graining`: particle quantities to fields and back (centroid, divided
  volume, Gaussian kernel, diffusion), conservative and adjoint;
- :mod:`.fields`: the fluid fraction and exchange fields the volume-averaged fluid takes,
  and the fluid read back at the particles;
- :mod:`.step`: the unresolved coupled step (:class:`~.step.UnresolvedStep`), in model
  A or B.

Scenes reach it with ``[coupling] mode = "unresolved"`` (docs/method.md, "Unresolved
coupling").
"""

from __future__ import annotations

from fdcoupling._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    "PhaseFields": "fdcoupling.coupling.unresolved.fields",
    "UnresolvedStep": "fdcoupling.coupling.unresolved.step",
    "relaxation_time": "fdcoupling.coupling.base",
})
