# SPDX-License-Identifier: MIT
"""Coupling: the only part of fdcoupling that knows both the fluid and the DEM.

- :mod:`.base`: what every mode shares: the :class:`~.base.Forcing` protocol, the
  particle state handed to the fluid, rigid-body kinematics, the particles' neighbourhood,
  the coupling's defaults;
- :mod:`.resolved`: particles larger than the cells: the implicit penalty (Brinkman)
  forcing at quadrature points (the default), the explicit direct forcing, the indicator,
  the locating of points near particles and the mesh that follows them (dynamic
  refinement);
- :mod:`.step`: the coupled time step (:class:`CoupledStep`);
- :mod:`.unresolved`: particles smaller than the cells: drag closures, coarse graining,
  the phase fields and the unresolved coupled step.

Names are imported on first use, so ``fdcoupling.coupling.base`` loads without DOLFINx.
"""

from __future__ import annotations

from fdcoupling._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    "CoupledStep": "fdcoupling.coupling.step",
    "PhaseFields": "fdcoupling.coupling.unresolved.fields",
    "UnresolvedStep": "fdcoupling.coupling.unresolved.step",
    "StepTimes": "fdcoupling.coupling.step",
    "DirectForcing": "fdcoupling.coupling.resolved.direct",
    "FollowingMesh": "fdcoupling.coupling.resolved.adapt",
    "PenaltyForcing": "fdcoupling.coupling.resolved.penalty",
    "DofLocator": "fdcoupling.coupling.resolved.locate",
    "local_cell_size": "fdcoupling.coupling.resolved.locate",
    "solid_fraction": "fdcoupling.coupling.resolved.indicator",
    "refuse_under_resolved": "fdcoupling.coupling.resolved.indicator",
    "Forcing": "fdcoupling.coupling.base",
    "INDICATORS": "fdcoupling.coupling.base",
    "Neighbours": "fdcoupling.coupling.base",
    "RigidBodies": "fdcoupling.coupling.base",
    "auto_virtual_mass": "fdcoupling.coupling.base",
})
