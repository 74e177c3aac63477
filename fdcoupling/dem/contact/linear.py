# SPDX-License-Identifier: MIT
"""Linear spring–dashpot: F_n = k_n delta - gamma_n v_n, gamma_n = -2 beta sqrt(k_n m*).

The tangential stiffness is k_t = (2/7) k_n (same period of normal and tangential
oscillation for a sphere); its damping follows from the same beta.
"""

import math

import numba


@numba.njit(cache=True, inline="always")
def linear(k_n, beta, m_star, delta):
    """Elastic normal force, normal damping, tangential stiffness and damping."""
    k_t = 2.0 / 7.0 * k_n
    return (k_n * delta, -2.0 * beta * math.sqrt(k_n * m_star), k_t,
            -2.0 * beta * math.sqrt(k_t * m_star))
