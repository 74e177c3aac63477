# SPDX-License-Identifier: MIT
"""The fluid: incompressible Navier–Stokes on DOLFINx. Knows nothing about particles.

Names are imported on first use, so ``fdcoupling.fluid.options`` loads without DOLFINx.
"""

from __future__ import annotations

from fdcoupling._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    "BoundaryCondition": "fdcoupling.fluid.boundary",
    "MovingWall": "fdcoupling.fluid.boundary",
    "NoSlip": "fdcoupling.fluid.boundary",
    "Slip": "fdcoupling.fluid.boundary",
    "Outflow": "fdcoupling.fluid.boundary",
    "Velocity": "fdcoupling.fluid.boundary",
    "Probe": "fdcoupling.fluid.probes",
    "ProjectionSolver": "fdcoupling.fluid.projection",
    "componentwise": "fdcoupling.fluid.components",
    "VolumeAveraging": "fdcoupling.fluid.projection",
    "ELEMENT_PAIRS": "fdcoupling.fluid.options",
    "SolverOptions": "fdcoupling.fluid.options",
})
