# SPDX-License-Identifier: MIT
"""The pressure-gradient force -V grad p of model A (Zhou et al. 2010, J. Fluid Mech.
661:482, set I): the fluid carries -eps grad p, the particles the rest of the pressure's
push, so that a fluidised bed's weight is carried by the pressure drop across it. With the
dynamic pressure (gravity on the particles only, buoyancy in the DEM) it has no
hydrostatic part."""

from fdcoupling._dolfinx import ufl


def fields(solver) -> dict:
    """grad p at the particles."""
    return {"pressure_gradient": ufl.grad(solver.p)}


def force(state):
    """F = -V grad p."""
    return -state.volume[:, None] * state.fluid["pressure_gradient"]
