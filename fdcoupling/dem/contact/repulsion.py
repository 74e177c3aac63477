# SPDX-License-Identifier: MIT
"""Short-range repulsion for resolved particles (Glowinski et al. 2001).

F_ij = (X_i - X_j) (R_i + R_j + rho - d_ij)^2 / eps when d_ij <= R_i + R_j + rho; against a
wall the same with the mirror image of the particle. Returned as the factor multiplying
(X_i - X_j).
"""

import numba


@numba.njit(cache=True, inline="always")
def glowinski(r_sum, distance, rho, eps):
    gap = r_sum + rho - distance
    if gap > 0.0:
        return gap * gap / eps
    return 0.0
