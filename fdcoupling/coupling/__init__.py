# SPDX-License-Identifier: MIT
"""Resolved coupling: the only part of fdcoupling that knows both the fluid and the DEM.

- :mod:`.locate`: which velocity degrees of freedom lie near each particle (k-d tree);
- :mod:`.indicator`: solid fraction at those points, sharp or smoothed;
- :mod:`.penalty`: implicit penalty (Brinkman) forcing with the indicator at quadrature
  points (the default), and the force and torque it exchanges with each particle;
- :mod:`.forcing`: explicit direct forcing of the tentative velocity (for nu dt / h^2 < 1);
- :mod:`.scheme`: the coupled time step of DESIGN.md §4.
"""

from fdcoupling.coupling.forcing import DirectForcing, RigidBodies
from fdcoupling.coupling.indicator import INDICATORS, solid_fraction
from fdcoupling.coupling.locate import DofLocator
from fdcoupling.coupling.penalty import PenaltyForcing
from fdcoupling.coupling.scheme import CoupledSimulation, StepTimes, auto_virtual_mass

__all__ = [
    "INDICATORS",
    "CoupledSimulation",
    "DirectForcing",
    "DofLocator",
    "PenaltyForcing",
    "RigidBodies",
    "StepTimes",
    "auto_virtual_mass",
    "solid_fraction",
]
