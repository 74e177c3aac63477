# SPDX-License-Identifier: MIT
"""Normal lubrication below the mesh resolution (Brenner 1961; Nguyen & Ladd 2002).

Two surfaces closing at the normal speed v_n across a film of thickness gap feel the
squeeze-film resistance F = -c(gap) v_n. Its leading term, from Reynolds' lubrication
equation with the gap h(x) = gap + x^2 / (2 R*) (R* = R_i R_j / (R_i + R_j); R_i against a
wall):

    sphere:  c = 6 pi mu R*^2 / gap                         (Brenner 1961)
    disk:    c = 3 sqrt(2) pi mu (R* / gap)^(3/2)            (per unit length)

A resolved simulation captures this film only down to a gap of about a cell: the
correction adds the part it misses, c(gap) - c(cutoff), zero from the cut-off on (Nguyen &
Ladd 2002). Below ``min_gap`` (surface roughness) the resistance stops growing; the
contact law takes over at touching. The force is taken as the backward-Euler value for an
isolated pair, -c v_n / (1 + c dt / m*), so that a resistance far above m* / dt (a thin
film) stops the approach within a step instead of reversing it.
"""

import math

import numba

_DISK = 3.0 * math.sqrt(2.0) * math.pi


@numba.njit(cache=True, inline="always")
def resistance(r_star, gap, mu, cutoff, min_gap, planar):
    """c(gap) - c(cutoff) (N s/m; per unit length for disks), zero beyond the cut-off."""
    if gap >= cutoff:
        return 0.0
    g = max(gap, min_gap)
    if planar:
        return _DISK * mu * ((r_star / g) ** 1.5 - (r_star / cutoff) ** 1.5)
    return 6.0 * math.pi * mu * r_star * r_star * (1.0 / g - 1.0 / cutoff)


@numba.njit(cache=True, inline="always")
def lubrication(r_star, m_star, gap, v_n, mu, cutoff, min_gap, planar, dt):
    """Normal force (positive: pushing the surfaces apart) for the closing speed -v_n."""
    c = resistance(r_star, gap, mu, cutoff, min_gap, planar)
    if c == 0.0:
        return 0.0
    return -c * v_n / (1.0 + c * dt / m_star)
