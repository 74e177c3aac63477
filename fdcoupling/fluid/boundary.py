# SPDX-License-Identifier: MIT
"""Boundary conditions of the fluid, set by boundary name.

- :class:`NoSlip`: u = 0.
- :class:`Velocity`: u = g(x, t), a prescribed (possibly time-dependent) profile.
- :class:`MovingWall`: u = U, a constant wall velocity (a lid, a moving belt).
- :class:`Outflow`: do-nothing, (mu grad u - p I) n = 0, so p = 0 for the pressure, with
  a backflow stabilisation: where the flow enters through the outlet (u . n < 0), the
  kinetic energy it carries in is taken out again (directional do-nothing, Braack &
  Mucha 2014; Bazilevs, Gohean, Hughes, Moser & Zhang 2009), so a vortex leaving the
  domain cannot feed energy back into it.
- :class:`Slip`: u . n = 0 and no shear stress; the walls of a column or a box whose
  friction the scene should not carry. On a plane normal to an axis the normal component
  is held at zero (exact, no penalty); on any other wall (a cylinder, an oblique plane)
  u . n = 0 is imposed weakly, by Nitsche's method. There the tangential condition is the
  Laplacian form's d u_t / dn = 0, which differs from zero shear stress by the wall's
  curvature times u_t.
"""

from __future__ import annotations

import typing
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["BACKFLOW", "SLIP_PENALTY", "BoundaryCondition", "MovingWall", "NoSlip", "Outflow",
           "Slip", "Velocity"]

#: The backflow stabilisation of an outflow: -beta rho (u . n)_- u on the outlet. 1/2
#: takes out exactly the kinetic-energy flux ``rho/2 (u . n) |u|^2`` the inflowing part
#: brings in (with the skew-symmetric convection: the least that keeps the outlet
#: energy-stable); 0 is the plain do-nothing condition.
BACKFLOW = 0.5

#: Nitsche's penalty on a slip wall not normal to an axis, in units of a wall cell's
#: viscous (mu k^2 / h, P_k velocities) plus mass (rho h / dt) weight: large enough for the
#: symmetric method to be stable, and to hold u . n where the pressure's lag pushes on it
SLIP_PENALTY = 100.0

#: A velocity profile: ``g(x, t)`` with ``x`` of shape (3, n) returns shape (gdim, n).
Profile = Callable[[np.ndarray, float], np.ndarray]


class NoSlip(typing.NamedTuple):
    """u = 0 on the boundary called ``boundary``."""

    boundary: str


class Velocity(typing.NamedTuple):
    """u = profile(x, t) on ``boundary``; ``time_dependent=False`` interpolates it once."""

    boundary: str
    profile: Profile
    time_dependent: bool = True


class MovingWall(typing.NamedTuple):
    """u = velocity (a constant vector) on ``boundary``."""

    boundary: str
    velocity: Sequence[float]


class Outflow(typing.NamedTuple):
    """Do-nothing outflow on ``boundary``: natural for velocity, p = 0 for pressure;
    ``backflow`` (>= 0) weighs the stabilisation where the flow comes in
    (:data:`BACKFLOW`)."""

    boundary: str
    backflow: float = BACKFLOW


class Slip(typing.NamedTuple):
    """u . n = 0, free tangential velocity, on ``boundary`` (any shape: strongly on a plane
    normal to x, y or z, by Nitsche's method elsewhere)."""

    boundary: str


BoundaryCondition = NoSlip | Velocity | MovingWall | Outflow | Slip
