# SPDX-License-Identifier: MIT
"""Cohesion laws (docs/method.md, "DEM"); a positive value pushes the surfaces apart.

- electrostatic: F = q_i q_j / (4 pi eps0 eps_r l^2), l the centre distance;
- van der Waals: F = -A / (12 l^2) D_i D_j / (D_i + D_j), l the surface separation,
  never below the minimum separation l_min (the cut-off that keeps it finite);
- capillary bridge: F = -2 pi R* gamma cos(theta) while the separation is below the
  rupture distance, zero beyond (the bridge breaks).
"""

import math

import numba

EPSILON_0 = 8.8541878128e-12  # vacuum permittivity, F/m (CODATA 2018)


@numba.njit(cache=True, inline="always")
def electrostatic(q_i, q_j, eps_r, centre_distance):
    return q_i * q_j / (4.0 * math.pi * EPSILON_0 * eps_r * centre_distance**2)


@numba.njit(cache=True, inline="always")
def van_der_waals(hamaker, d_i, d_j, separation, min_separation):
    sep = max(separation, min_separation)
    return -hamaker / (12.0 * sep**2) * d_i * d_j / (d_i + d_j)


@numba.njit(cache=True, inline="always")
def capillary(r_star, surface_tension, cos_theta, separation, rupture_distance):
    if separation < rupture_distance:
        return -2.0 * math.pi * r_star * surface_tension * cos_theta
    return 0.0
