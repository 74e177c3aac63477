# SPDX-License-Identifier: MIT
"""The viscous-stress force V div tau of model A (Zhou et al. 2010, set I; Lethe's
"shear force"): the undisturbed flow's viscous stress tau = mu (grad u + grad u^T) over the
particle's volume. With a P1 velocity div tau is zero in every cell, so the closure asks
for the P2 pair."""

from fdcoupling._dolfinx import ufl
from fdcoupling.errors import InputError


def fields(solver) -> dict:
    """div tau at the particles (its cellwise value, projected by the coarse graining)."""
    if solver.u.function_space.ufl_element().embedded_superdegree < 2:
        raise InputError("coupling: the viscous-stress force needs a P2 velocity (with P1 "
                         "the stress's divergence is zero in every cell): set "
                         "numerics.elements = \"P2/P1\" or leave the force out")
    u = solver.u
    return {"viscous_stress": ufl.div(solver.viscosity * (ufl.grad(u) + ufl.grad(u).T))}


def force(state):
    """F = V div tau."""
    return state.volume[:, None] * state.fluid["viscous_stress"]
