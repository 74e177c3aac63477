# SPDX-License-Identifier: MIT
"""Tangential contact force: a Mindlin spring with history and a Coulomb cap, as
LIGGGHTS' ``tangential history`` (Di Renzo & Di Maio 2004), or none.

The spring xi (a pair's history, passed in and returned as three numbers) is carried in the
current tangent plane at its length, grown by the tangential velocity of the contact point
v_t dt; F_t = -k_t xi - gamma_t v_t, capped at mu F_n (Coulomb sliding, the spring then set
consistent with the capped force).
"""

import math

import numba

__all__ = ["mindlin", "no_tangential"]


@numba.njit(cache=True, inline="always")
def mindlin(nx, ny, nz, vrx, vry, vrz, wcx, wcy, wcz, k_t, g_t, mu, fn, dt, hx, hy, hz):
    """The tangential force on i and the new spring from the old one (h*); (v_r*) the
    velocity of i relative to j, (wc*) = r_i w_i + r_j w_j, F_n the normal force (no
    friction while damping makes it attractive). Numbers in and out, no array: an array
    handed to a function in a parallel loop costs a shared reference count per call."""
    # velocity of the contact point of i relative to j: v_r - (r_i w_i + r_j w_j) x n
    vcx = vrx - (wcy * nz - wcz * ny)
    vcy = vry - (wcz * nx - wcx * nz)
    vcz = vrz - (wcx * ny - wcy * nx)
    vcn = vcx * nx + vcy * ny + vcz * nz
    vtx, vty, vtz = vcx - vcn * nx, vcy - vcn * ny, vcz - vcn * nz
    # keep the spring in the current tangent plane, with its length
    old = math.sqrt(hx * hx + hy * hy + hz * hz)
    hn = hx * nx + hy * ny + hz * nz
    hx, hy, hz = hx - hn * nx, hy - hn * ny, hz - hn * nz
    new = math.sqrt(hx * hx + hy * hy + hz * hz)
    if new > 0.0:
        s = old / new
        hx, hy, hz = hx * s, hy * s, hz * s
    hx += vtx * dt
    hy += vty * dt
    hz += vtz * dt
    ftx = -k_t * hx - g_t * vtx
    fty = -k_t * hy - g_t * vty
    ftz = -k_t * hz - g_t * vtz
    ft = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
    cap_ = mu * max(fn, 0.0)
    if ft > cap_:  # Coulomb sliding: cap the force, keep the spring consistent
        s = cap_ / ft
        ftx, fty, ftz = ftx * s, fty * s, ftz * s
        hx, hy, hz = -ftx / k_t, -fty / k_t, -ftz / k_t
    return ftx, fty, ftz, hx, hy, hz


@numba.njit(cache=True, inline="always")
def no_tangential(nx, ny, nz, vrx, vry, vrz, wcx, wcy, wcz, k_t, g_t, mu, fn, dt, hx, hy, hz):
    """Frictionless contacts: no tangential force, no history."""
    return 0.0, 0.0, 0.0, hx, hy, hz
