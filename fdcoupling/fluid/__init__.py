# SPDX-License-Identifier: MIT
"""The fluid: incompressible Navier–Stokes on DOLFINx. Knows nothing about particles.

Names are imported on first use, so ``fdcoupling.fluid.options`` loads without DOLFINx.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "BoundaryCondition": "fdcoupling.fluid.boundary",
    "MovingWall": "fdcoupling.fluid.boundary",
    "NoSlip": "fdcoupling.fluid.boundary",
    "Outflow": "fdcoupling.fluid.boundary",
    "Velocity": "fdcoupling.fluid.boundary",
    "Probe": "fdcoupling.fluid.probes",
    "ProjectionSolver": "fdcoupling.fluid.projection",
    "ELEMENT_PAIRS": "fdcoupling.fluid.options",
    "SolverOptions": "fdcoupling.fluid.options",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
