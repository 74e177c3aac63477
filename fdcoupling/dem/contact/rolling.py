# SPDX-License-Identifier: MIT
"""Rolling resistance: a constant torque mu_r R* F_n against the relative angular velocity
(the constant directional torque model of Ai et al. 2011, model A), or none."""

import math

import numba

__all__ = ["constant_torque", "no_rolling"]


@numba.njit(cache=True, inline="always")
def constant_torque(wr_x, wr_y, wr_z, mu_r, r_star, fn):
    """The rolling-resistance torque on i; (wr*) = w_i - w_j, F_n the normal force."""
    wr = math.sqrt(wr_x * wr_x + wr_y * wr_y + wr_z * wr_z)
    if wr > 0.0:
        s = -mu_r * r_star * max(fn, 0.0) / wr
        return s * wr_x, s * wr_y, s * wr_z
    return 0.0, 0.0, 0.0


@numba.njit(cache=True, inline="always")
def no_rolling(wr_x, wr_y, wr_z, mu_r, r_star, fn):
    """No rolling resistance."""
    return 0.0, 0.0, 0.0
