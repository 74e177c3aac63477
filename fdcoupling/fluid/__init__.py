# SPDX-License-Identifier: MIT
"""The fluid: incompressible Navier–Stokes on DOLFINx. Knows nothing about particles."""

from fdcoupling.fluid.boundary import BoundaryCondition, MovingWall, NoSlip, Outflow, Velocity
from fdcoupling.fluid.probes import Probe
from fdcoupling.fluid.projection import ELEMENT_PAIRS, ProjectionSolver, SolverOptions

__all__ = [
    "ELEMENT_PAIRS",
    "BoundaryCondition",
    "MovingWall",
    "NoSlip",
    "Outflow",
    "Probe",
    "ProjectionSolver",
    "SolverOptions",
    "Velocity",
]
