# SPDX-License-Identifier: MIT
"""Hertz normal contact with restitution-based damping, as LIGGGHTS' ``model hertz``.

S_n = 2 Y* sqrt(R* delta), S_t = 8 G* sqrt(R* delta), k_n = 4/3 Y* sqrt(R* delta), k_t = S_t,
gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*);
F_n = k_n delta - gamma_n v_n (v_n > 0 when separating).
"""

import math

import numba

_C = 2.0 * math.sqrt(5.0 / 6.0)


@numba.njit(cache=True, inline="always")
def hertz(y_star, g_star, beta, r_star, m_star, delta):
    """Elastic normal force, normal damping, tangential stiffness and damping."""
    root = math.sqrt(r_star * delta)
    s_n = 2.0 * y_star * root
    s_t = 8.0 * g_star * root
    f_elastic = 4.0 / 3.0 * y_star * root * delta
    gamma_n = -_C * beta * math.sqrt(s_n * m_star)
    gamma_t = -_C * beta * math.sqrt(s_t * m_star)
    return f_elastic, gamma_n, s_t, gamma_t
