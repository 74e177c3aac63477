# SPDX-License-Identifier: MIT
"""The virtual (added) mass of a sphere accelerating relative to the fluid, C rho V
(Du/Dt - dv/dt) with C = 1/2 (Auton, Hunt & Prud'homme 1988, J. Fluid Mech. 197:241):
the fluid's part explicit, Du/Dt = du/dt + (grad u) u from the last two fluid steps, and
-C rho V dv/dt as extra inertia of the particle in the coupled step's semi-implicit update
(stable for light particles, where the explicit form is not). It matters where rho_p / rho
is of order one (liquid beds), not in gas-solid flows."""

from fdcoupling._dolfinx import ufl

#: the added-mass coefficient of a sphere
COEFFICIENT = 0.5


def fields(solver) -> dict:
    """u^{n+1} - u^n and the convective acceleration (grad u) u at the particles."""
    return {"velocity_change": solver.u - solver.u_n,
            "convective_acceleration": ufl.grad(solver.u) * solver.u}


def force(state):
    """The fluid's part, C rho V Du/Dt."""
    material = (state.fluid["velocity_change"] / state.dt
                + state.fluid["convective_acceleration"])
    return COEFFICIENT * state.density * state.volume[:, None] * material


def added_mass(state):
    """C rho V: the inertia -C rho V dv/dt adds to each particle."""
    return COEFFICIENT * state.density * state.volume
