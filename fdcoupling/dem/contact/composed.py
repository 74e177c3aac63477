# SPDX-License-Identifier: MIT
"""The DEM kernels for one combination of contact laws (:func:`.kernels.make_kernels`).

:func:`~fdcoupling.dem.contact.kernels.make_kernels` writes a copy of this module with the
configuration block set to the laws a scene switches on and imports it: the switches are
module constants, so numba removes the branches of the laws that are off (an unused law
costs nothing), and every kernel is cached on disk (a new process loads it instead of
compiling it). The pair, wall and mesh loops use fast-math contraction but assume nothing
about finiteness: a NaN still shows up and stops a run.
"""

import math

import numba
import numpy as np

from fdcoupling.dem.contact.cohesion import capillary, electrostatic, van_der_waals
from fdcoupling.dem.contact.hertz import hertz
from fdcoupling.dem.contact.kernels import PARAM
from fdcoupling.dem.contact.linear import linear
from fdcoupling.dem.contact.lubrication import lubrication
from fdcoupling.dem.contact.repulsion import glowinski
from fdcoupling.dem.contact.rolling import constant_torque, no_rolling
from fdcoupling.dem.contact.tangential import mindlin, no_tangential
from fdcoupling.dem.integrator import (
    final_integrate,
    final_integrate_threaded,
    initial_integrate,
    initial_integrate_threaded,
    kick_drift_particle,
    kick_particle,
)
from fdcoupling.dem.trimesh import closest_points, select_contacts

# --- configuration ---
use_hertz = True
tangential = True
rolling = False
vdw = False
elec = False
cap = False
rep = False
limit = False
lub = False
parallel = False
# --- end of configuration ---

#: fast-math flags for the contact loops: contraction into FMAs and reciprocals, but no
#: assumption that values are finite
_FAST = {"contract", "arcp", "nsz", "reassoc"}

P = PARAM
i_dt, i_kn = P["dt"], P["k_n"]
i_ham, i_lmin, i_vcut = P["hamaker"], P["vdw_min_separation"], P["vdw_cutoff"]
i_epsr, i_ecut = P["eps_r"], P["elec_cutoff"]
i_gam, i_cos, i_rup = P["surface_tension"], P["cos_theta"], P["rupture_distance"]
i_rho, i_epp, i_epw = P["repulsion_range"], P["eps_particles"], P["eps_walls"]
i_mu, i_lcut, i_lmin2, i_planar = (P["viscosity"], P["lubrication_range"],
                                   P["lubrication_min_gap"], P["planar"])

tangential_law = mindlin if tangential else no_tangential
rolling_law = constant_torque if rolling else no_rolling
if parallel:
    initial_integrate, final_integrate = initial_integrate_threaded, final_integrate_threaded


@numba.njit(inline="always")
def normal_law(y_star, g_star, beta, k_n, r_star, m_star, delta):
    if use_hertz:
        return hertz(y_star, g_star, beta, r_star, m_star, delta)
    return linear(k_n, beta, m_star, delta)


@numba.njit(inline="always")
def contact(nx, ny, nz, delta, vrx, vry, vrz, wcx, wcy, wcz, wr_x, wr_y, wr_z,
            y_star, g_star, beta, mu, mu_r, r_star, m_star, k_n, dt, hx, hy, hz):
    """Force on i (vector), the tangential force (for torques), the rolling torque and the
    new tangential spring (from the old one, h*) of one contact. (wcx, wcy, wcz) = r_i w_i
    + r_j w_j; (wr_*) = w_i - w_j."""
    f_el, g_n, k_t, g_t = normal_law(y_star, g_star, beta, k_n, r_star, m_star, delta)
    vn = vrx * nx + vry * ny + vrz * nz
    fn = f_el - g_n * vn
    if limit and fn < 0.0:
        fn = 0.0
    fx, fy, fz = fn * nx, fn * ny, fn * nz
    ftx, fty, ftz, hx, hy, hz = tangential_law(nx, ny, nz, vrx, vry, vrz, wcx, wcy, wcz,
                                               k_t, g_t, mu, fn, dt, hx, hy, hz)
    if tangential:
        fx += ftx
        fy += fty
        fz += ftz
    trx, try_, trz = rolling_law(wr_x, wr_y, wr_z, mu_r, r_star, fn)
    return fx, fy, fz, ftx, fty, ftz, trx, try_, trz, hx, hy, hz


@numba.njit(inline="always")
def wall_torque(T, i, r_i, nx, ny, nz, ftx, fty, ftz, trx, try_, trz):
    """Torque on particle i of a wall contact: -r (n x F_t), plus rolling resistance."""
    if tangential:
        T[i, 0] -= r_i * (ny * ftz - nz * fty)
        T[i, 1] -= r_i * (nz * ftx - nx * ftz)
        T[i, 2] -= r_i * (nx * fty - ny * ftx)
    if rolling:
        T[i, 0] += trx
        T[i, 1] += try_
        T[i, 2] += trz


@numba.njit(inline="always")
def far_field(sep, dist, r_star, d_i, d_j, q_i, q_j, params):
    """Normal force magnitude (positive = repulsive) of the cohesion laws."""
    f = 0.0
    if vdw:
        if sep < params[i_vcut]:
            f += van_der_waals(params[i_ham], d_i, d_j, sep, params[i_lmin])
    if cap:
        if sep >= 0.0:
            f += capillary(r_star, params[i_gam], params[i_cos], sep, params[i_rup])
    if elec:
        if dist < params[i_ecut]:
            f += electrostatic(q_i, q_j, params[i_epsr], dist)
    return f


@numba.njit(cache=True, fastmath=_FAST, error_model="numpy")
def scatter_pairs(bodies, pi, pj, listed, first, last, hist, table, params, F, T):
    """The pair loop: each pair adds its force and torques to both particles at once, in
    pair order; the pairs ``listed[first:last]``, or with ``listed`` None the pairs
    ``first … last - 1`` (numba compiles that case without the lookup). Returns the number
    in contact."""
    x, v, w, r, m, mat, q, lw = (bodies.x, bodies.v, bodies.w, bodies.r, bodies.m,
                                 bodies.mat, bodies.q, bodies.lub)
    y_tab, g_tab, b_tab, mu_tab, mur_tab = (table.y_star, table.g_star, table.beta,
                                            table.friction, table.rolling)
    ncontact = 0
    k_n, dt = params[i_kn], params[i_dt]
    for e in range(first, last):
        k = e if listed is None else listed[e]
        i, j = pi[k], pj[k]
        dx = x[i, 0] - x[j, 0]
        dy = x[i, 1] - x[j, 1]
        dz = x[i, 2] - x[j, 2]
        d2 = dx * dx + dy * dy + dz * dz
        rsum = r[i] + r[j]
        if not (vdw or cap or elec or rep or lub):
            if d2 >= rsum * rsum:  # apart, and nothing acts at a distance
                if tangential:
                    hist[k, 0] = hist[k, 1] = hist[k, 2] = 0.0
                continue
        dist = math.sqrt(d2)
        fx = fy = fz = 0.0
        ti0 = ti1 = ti2 = tj0 = tj1 = tj2 = 0.0
        touching = dist < rsum
        if touching or vdw or cap or elec or rep or lub:
            inv = 1.0 / dist
            nx, ny, nz = dx * inv, dy * inv, dz * inv
            r_star = r[i] * r[j] / rsum
            if touching:
                ncontact += 1
                a, b = mat[i], mat[j]
                m_star = m[i] * m[j] / (m[i] + m[j])
                fx, fy, fz, ftx, fty, ftz, trx, try_, trz, hx, hy, hz = contact(
                    nx, ny, nz, rsum - dist,
                    v[i, 0] - v[j, 0], v[i, 1] - v[j, 1], v[i, 2] - v[j, 2],
                    r[i] * w[i, 0] + r[j] * w[j, 0], r[i] * w[i, 1] + r[j] * w[j, 1],
                    r[i] * w[i, 2] + r[j] * w[j, 2],
                    w[i, 0] - w[j, 0], w[i, 1] - w[j, 1], w[i, 2] - w[j, 2],
                    y_tab[a, b], g_tab[a, b], b_tab[a, b], mu_tab[a, b], mur_tab[a, b],
                    r_star, m_star, k_n, dt, hist[k, 0], hist[k, 1], hist[k, 2])
                if tangential:
                    hist[k, 0], hist[k, 1], hist[k, 2] = hx, hy, hz
                    # torque of F_t at the contact points: -r (n x F_t) on both
                    cx = ny * ftz - nz * fty
                    cy = nz * ftx - nx * ftz
                    cz = nx * fty - ny * ftx
                    ti0 -= r[i] * cx
                    ti1 -= r[i] * cy
                    ti2 -= r[i] * cz
                    tj0 -= r[j] * cx
                    tj1 -= r[j] * cy
                    tj2 -= r[j] * cz
                if rolling:
                    ti0 += trx
                    ti1 += try_
                    ti2 += trz
                    tj0 -= trx
                    tj1 -= try_
                    tj2 -= trz
            elif tangential:
                hist[k, 0] = hist[k, 1] = hist[k, 2] = 0.0
            if vdw or cap or elec:
                f = far_field(dist - rsum, dist, r_star, 2 * r[i], 2 * r[j], q[i], q[j],
                              params)
                fx += f * nx
                fy += f * ny
                fz += f * nz
            if rep:
                s = glowinski(rsum, dist, params[i_rho], params[i_epp])
                fx += s * dx
                fy += s * dy
                fz += s * dz
            if lub and lw[i] * lw[j] > 0.0:
                vn = ((v[i, 0] - v[j, 0]) * nx + (v[i, 1] - v[j, 1]) * ny
                      + (v[i, 2] - v[j, 2]) * nz)
                f = lubrication(r_star, m[i] * m[j] / (m[i] + m[j]), dist - rsum, vn,
                                params[i_mu], params[i_lcut], params[i_lmin2],
                                params[i_planar] > 0.0, params[i_dt])
                fx += f * nx
                fy += f * ny
                fz += f * nz
        elif tangential:
            hist[k, 0] = hist[k, 1] = hist[k, 2] = 0.0
        F[i, 0] += fx
        F[i, 1] += fy
        F[i, 2] += fz
        F[j, 0] -= fx
        F[j, 1] -= fy
        F[j, 2] -= fz
        T[i, 0] += ti0
        T[i, 1] += ti1
        T[i, 2] += ti2
        T[j, 0] += tj0
        T[j, 1] += tj1
        T[j, 2] += tj2
    return ncontact


@numba.njit(cache=True, error_model="numpy", parallel=parallel)
def coloured_pairs(bodies, pairs, hist, table, params, F, T):
    """The threaded pair loop: the serial loop over each block of pairs (those whose first
    particle is in one block of rows, :func:`fdcoupling.dem.neighbours.pair_blocks`), the
    blocks that can write the same particles never at once. A block's pairs reach at most
    ``pairs.reach`` blocks of rows ahead, so blocks b and b + reach + 1 touch no particle
    in common: the blocks of one colour (b mod (reach + 1)) run in parallel, the colours
    one after the other, then the few pairs that reach farther, serially. Each particle's
    sum runs in an order fixed by the pairs alone, so the result is the same, bit for bit,
    for any thread count; returns the number in contact."""
    start, listed = pairs.block_start, pairs.block_pairs
    blocks = start.shape[0] - 1
    stride = pairs.reach[0] + 1
    ncontact = 0
    for colour in range(min(stride, blocks)):
        count = (blocks - colour + stride - 1) // stride
        found = np.zeros(count, dtype=np.int64)
        for t in numba.prange(count):
            b = colour + t * stride
            found[t] = scatter_pairs(bodies, pairs.i, pairs.j, listed, start[b], start[b + 1],
                                     hist, table, params, F, T)
        ncontact += found.sum()
    return ncontact + scatter_pairs(bodies, pairs.i, pairs.j, pairs.far, 0, len(pairs.far),
                                    hist, table, params, F, T)


@numba.njit(cache=True, error_model="numpy", parallel=parallel)
def start_loads(loads):
    """Each particle's force and torque from its body force and the external load (the
    pairs and walls add to them)."""
    F, T, m_eff, g, F_ext, T_ext = loads.F, loads.T, loads.m_eff, loads.g, loads.F_ext, loads.T_ext
    for i in numba.prange(F.shape[0]):
        for c in range(3):
            F[i, c] = m_eff[i] * g[c] + F_ext[i, c]
            T[i, c] = T_ext[i, c]


#: particles per block of the threaded per-particle loop: each block sums its own wall
#: forces, the blocks' sums are added in block order, so the totals do not depend on the
#: thread count
BLOCK = 512


@numba.njit(cache=True, fastmath=_FAST, error_model="numpy", parallel=parallel)
def particle_blocks(bodies, pairs, planes, cylinders, wall_hist, table, params, loads,
                    planar, dt, kick, drift, x_build):
    """The threaded kernels' pass over the particles, in blocks of :data:`BLOCK`: each
    particle's wall contacts (added to the forces :func:`start_loads` and
    :func:`coloured_pairs` left), then with ``kick`` the second half kick of this step and
    with ``drift`` the first half kick and drift of the next and the next step's loads
    started (as :func:`start_loads`: the forces are then not this step's any more), in one
    pass over the particles' arrays.

    Returns (wall contacts, largest squared displacement since ``x_build``).
    """
    x, v, w, r, m, mat = bodies.x, bodies.v, bodies.w, bodies.r, bodies.m, bodies.mat
    inertia = bodies.inertia
    y_tab, g_tab, b_tab, mu_tab, mur_tab = (table.y_star, table.g_star, table.beta,
                                            table.friction, table.rolling)
    F, T, wall_force = loads.F, loads.T, loads.wall_force
    m_eff, g, F_ext, T_ext = loads.m_eff, loads.g, loads.F_ext, loads.T_ext
    nwalls = planes.shape[0] + cylinders.shape[0]
    n = x.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    block_force = np.zeros((nblocks, nwalls, 3))
    block_d2 = np.zeros(nblocks)
    block_contacts = np.zeros(nblocks, dtype=np.int64)
    for blk in numba.prange(nblocks):
        lo, hi = blk * BLOCK, min(n, (blk + 1) * BLOCK)
        block_contacts[blk], block_d2[blk] = particle_block(
            lo, hi, x, v, w, r, m, mat, bodies.lub, bodies.near_wall, inertia, y_tab, g_tab,
            b_tab, mu_tab, mur_tab, planes, cylinders, wall_hist, params, F, T, block_force[blk],
            m_eff, g, F_ext, T_ext, planar, dt, kick, drift, x_build)
    wall_force[:] = 0.0
    for blk in range(nblocks):
        for k in range(nwalls):
            for c in range(3):
                wall_force[k, c] += block_force[blk, k, c]
    return block_contacts.sum(), block_d2.max() if nblocks else 0.0


@numba.njit(fastmath=_FAST, error_model="numpy")
def particle_block(lo, hi, x, v, w, r, m, mat, lw, near, inertia, y_tab, g_tab, b_tab,
                   mu_tab, mur_tab, planes, cylinders, wall_hist, params, F, T, wall_force,
                   m_eff, g, F_ext, T_ext, planar, dt, kick, drift, x_build):
    """Particles lo … hi - 1 of :func:`particle_blocks`; returns (wall contacts, largest
    squared displacement)."""
    ncontact = 0
    if planes.shape[0] + cylinders.shape[0] > 0:
        ncontact = block_walls(lo, hi, x, v, w, r, m, mat, lw, near, y_tab, g_tab, b_tab,
                               mu_tab, mur_tab, planes, cylinders, wall_hist, params, F, T,
                               wall_force)
    d2 = 0.0
    for i in range(lo, hi):
        if planar:  # 2D disks: in-plane forces, torque about z
            F[i, 2] = 0.0
            T[i, 0] = 0.0
            T[i, 1] = 0.0
        if kick:
            kick_particle(i, v, w, F, T, m, inertia, dt)
        if drift:
            d2 = max(d2, kick_drift_particle(i, x, v, w, F, T, m, inertia, dt, x_build))
            for c in range(3):
                F[i, c] = m_eff[i] * g[c] + F_ext[i, c]
                T[i, c] = T_ext[i, c]
    return ncontact, d2


@numba.njit(fastmath=_FAST, error_model="numpy")
def block_walls(first, last, x, v, w, r, m, mat, lw, near, y_tab, g_tab, b_tab, mu_tab,
                mur_tab, planes, cylinders, hist, params, F, T, wall_force):
    """The wall contacts of particles first … last - 1; returns how many. Particles whose
    ``near`` is False were farther than the list's reach from every plane and cylinder
    when the list was built: they cannot touch one before the next build and are skipped
    (their histories were zeroed at the build)."""
    nplanes = planes.shape[0]
    nwalls = nplanes + cylinders.shape[0]
    ncontact = 0
    k_n, dt = params[i_kn], params[i_dt]
    for i in range(first, last):
        if not near[i]:
            continue
        for k in range(nwalls):
            if k < nplanes:
                nx, ny, nz = planes[k, 3], planes[k, 4], planes[k, 5]
                dist = ((x[i, 0] - planes[k, 0]) * nx + (x[i, 1] - planes[k, 1]) * ny
                        + (x[i, 2] - planes[k, 2]) * nz)
                vwx, vwy, vwz = planes[k, 6], planes[k, 7], planes[k, 8]
                b = int(planes[k, 9])
            else:
                c = k - nplanes
                ex, ey, ez = cylinders[c, 3], cylinders[c, 4], cylinders[c, 5]
                rx = x[i, 0] - cylinders[c, 0]
                ry = x[i, 1] - cylinders[c, 1]
                rz = x[i, 2] - cylinders[c, 2]
                a_ = rx * ex + ry * ey + rz * ez
                rx, ry, rz = rx - a_ * ex, ry - a_ * ey, rz - a_ * ez
                rho = math.sqrt(rx * rx + ry * ry + rz * rz)
                dist = cylinders[c, 6] - rho
                if rho > 0.0:
                    nx, ny, nz = -rx / rho, -ry / rho, -rz / rho
                else:
                    nx, ny, nz = 0.0, 0.0, 0.0
                vwx = vwy = vwz = 0.0
                b = int(cylinders[c, 7])
            sep = dist - r[i]
            reach = sep < 0.0
            if vdw:
                reach = reach or sep < params[i_vcut]
            if cap:
                reach = reach or sep < params[i_rup]
            if rep:
                reach = reach or 2.0 * dist <= 2.0 * r[i] + params[i_rho]
            if lub and lw[i] > 0.0:
                reach = reach or sep < params[i_lcut]
            if not reach:
                if tangential:
                    hist[i, k, 0] = hist[i, k, 1] = hist[i, k, 2] = 0.0
                continue
            fx = fy = fz = 0.0
            if sep < 0.0:
                ncontact += 1
                a = mat[i]
                fx, fy, fz, ftx, fty, ftz, trx, try_, trz, hx, hy, hz = contact(
                    nx, ny, nz, -sep, v[i, 0] - vwx, v[i, 1] - vwy, v[i, 2] - vwz,
                    r[i] * w[i, 0], r[i] * w[i, 1], r[i] * w[i, 2],
                    w[i, 0], w[i, 1], w[i, 2],
                    y_tab[a, b], g_tab[a, b], b_tab[a, b], mu_tab[a, b], mur_tab[a, b],
                    r[i], m[i], k_n, dt, hist[i, k, 0], hist[i, k, 1], hist[i, k, 2])
                if tangential:
                    hist[i, k, 0], hist[i, k, 1], hist[i, k, 2] = hx, hy, hz
                wall_torque(T, i, r[i], nx, ny, nz, ftx, fty, ftz, trx, try_, trz)
            elif tangential:
                hist[i, k, 0] = hist[i, k, 1] = hist[i, k, 2] = 0.0
            if vdw or cap:  # a wall is a sphere of infinite radius: D_i D_j/(D_i+D_j) -> D_i
                f = 0.0
                if vdw and sep < params[i_vcut]:
                    f += -params[i_ham] / (12.0 * max(sep, params[i_lmin]) ** 2) * 2.0 * r[i]
                if cap and sep >= 0.0:
                    f += capillary(r[i], params[i_gam], params[i_cos], sep, params[i_rup])
                fx += f * nx
                fy += f * ny
                fz += f * nz
            if rep:  # the mirror image of the particle behind the wall
                s = glowinski(2.0 * r[i], 2.0 * dist, params[i_rho], params[i_epw])
                fx += s * 2.0 * dist * nx
                fy += s * 2.0 * dist * ny
                fz += s * 2.0 * dist * nz
            if lub and lw[i] > 0.0:  # a wall: R* = R_i, m* = m_i
                vn = (v[i, 0] - vwx) * nx + (v[i, 1] - vwy) * ny + (v[i, 2] - vwz) * nz
                f = lubrication(r[i], m[i], sep, vn, params[i_mu], params[i_lcut],
                                params[i_lmin2], params[i_planar] > 0.0, params[i_dt])
                fx += f * nx
                fy += f * ny
                fz += f * nz
            F[i, 0] += fx
            F[i, 1] += fy
            F[i, 2] += fz
            wall_force[k, 0] -= fx
            wall_force[k, 1] -= fy
            wall_force[k, 2] -= fz
    return ncontact


@numba.njit(cache=True, error_model="numpy")
def force_kernel(bodies, pairs, hist, planes, cylinders, wall_hist, table, params, loads,
                 planar):
    """All forces and torques: body and external forces, pairs, walls (planes: rows (px,
    py, pz, nx, ny, nz, vx, vy, vz, material), n into the domain; cylinders: rows (ax, ay,
    az, ex, ey, ez, radius, material), particles inside; ``loads.wall_force``: the force
    of the particles on each wall). Returns the number of contacts."""
    if parallel:
        start_loads(loads)
        n = coloured_pairs(bodies, pairs, hist, table, params, loads.F, loads.T)
        return n + particle_blocks(bodies, pairs, planes, cylinders, wall_hist, table, params,
                                   loads, planar, 0.0, False, False, bodies.x)[0]
    F, T, wall_force = loads.F, loads.T, loads.wall_force
    m_eff, g, F_ext, T_ext = loads.m_eff, loads.g, loads.F_ext, loads.T_ext
    for i in range(F.shape[0]):
        for c in range(3):
            F[i, c] = m_eff[i] * g[c] + F_ext[i, c]
            T[i, c] = T_ext[i, c]
    n = scatter_pairs(bodies, pairs.i, pairs.j, None, 0, len(pairs.i), hist, table, params,
                      F, T)
    wall_force[:] = 0.0
    if planes.shape[0] + cylinders.shape[0] > 0:
        n += block_walls(0, F.shape[0], bodies.x, bodies.v, bodies.w, bodies.r, bodies.m,
                         bodies.mat, bodies.lub, bodies.near_wall, table.y_star,
                         table.g_star, table.beta, table.friction, table.rolling, planes,
                         cylinders, wall_hist, params, F, T, wall_force)
    if planar:  # 2D disks: in-plane forces, torque about z
        for i in range(F.shape[0]):
            F[i, 2] = 0.0
            T[i, 0] = 0.0
            T[i, 1] = 0.0
    return n


@numba.njit(cache=True, fastmath=_FAST, error_model="numpy")
def mesh_kernel(bodies, cand_p, cand_t, verts, tris, tri_info, hist, table, params, F, T,
                wall_force, row0):
    """Contacts with triangulated walls. tri_info rows: (mesh, material, vx, vy, vz).

    Which candidates are contacts: :func:`fdcoupling.dem.trimesh.select_contacts`.
    """
    x, v, w, r, m, mat = bodies.x, bodies.v, bodies.w, bodies.r, bodies.m, bodies.mat
    y_tab, g_tab, b_tab, mu_tab, mur_tab = (table.y_star, table.g_star, table.beta,
                                            table.friction, table.rolling)
    ncontact = 0
    cp, dist = closest_points(x, cand_p, cand_t, verts, tris)
    keep = select_contacts(x, r, cand_p, cp, dist)
    for k in range(len(cand_p)):
        i = cand_p[k]
        if not keep[k]:  # apart, or the same contact as a nearer candidate
            if tangential:
                hist[k, 0] = hist[k, 1] = hist[k, 2] = 0.0
            continue
        sep = dist[k] - r[i]
        t = cand_t[k]
        if dist[k] > 0.0:
            nx = (x[i, 0] - cp[k, 0]) / dist[k]
            ny = (x[i, 1] - cp[k, 1]) / dist[k]
            nz = (x[i, 2] - cp[k, 2]) / dist[k]
        else:  # centre on the surface: the triangle's normal
            a0, a1, a2 = tris[t, 0], tris[t, 1], tris[t, 2]
            ux = verts[a1, 0] - verts[a0, 0]
            uy = verts[a1, 1] - verts[a0, 1]
            uz = verts[a1, 2] - verts[a0, 2]
            qx = verts[a2, 0] - verts[a0, 0]
            qy = verts[a2, 1] - verts[a0, 1]
            qz = verts[a2, 2] - verts[a0, 2]
            nx, ny, nz = uy * qz - uz * qy, uz * qx - ux * qz, ux * qy - uy * qx
            nn = math.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx / nn, ny / nn, nz / nn
        ncontact += 1
        a, b = mat[i], int(tri_info[t, 1])
        fx, fy, fz, ftx, fty, ftz, trx, try_, trz, hx, hy, hz = contact(
            nx, ny, nz, -sep, v[i, 0] - tri_info[t, 2], v[i, 1] - tri_info[t, 3],
            v[i, 2] - tri_info[t, 4], r[i] * w[i, 0], r[i] * w[i, 1], r[i] * w[i, 2],
            w[i, 0], w[i, 1], w[i, 2], y_tab[a, b], g_tab[a, b], b_tab[a, b],
            mu_tab[a, b], mur_tab[a, b], r[i], m[i], params[i_kn], params[i_dt],
            hist[k, 0], hist[k, 1], hist[k, 2])
        if tangential:
            hist[k, 0], hist[k, 1], hist[k, 2] = hx, hy, hz
        wall_torque(T, i, r[i], nx, ny, nz, ftx, fty, ftz, trx, try_, trz)
        F[i, 0] += fx
        F[i, 1] += fy
        F[i, 2] += fz
        row = row0 + int(tri_info[t, 0])
        wall_force[row, 0] -= fx
        wall_force[row, 1] -= fy
        wall_force[row, 2] -= fz
    if lub:  # one film per particle, to its nearest triangle (a plane's R* = R_i, m_i)
        start = 0
        while start < len(cand_p):
            i = cand_p[start]
            k, end = start, start
            while end < len(cand_p) and cand_p[end] == i:
                if dist[end] < dist[k]:
                    k = end
                end += 1
            start = end
            sep = dist[k] - r[i]
            if sep >= params[i_lcut] or dist[k] <= 0.0 or bodies.lub[i] == 0.0:
                continue
            t = cand_t[k]
            nx = (x[i, 0] - cp[k, 0]) / dist[k]
            ny = (x[i, 1] - cp[k, 1]) / dist[k]
            nz = (x[i, 2] - cp[k, 2]) / dist[k]
            vn = ((v[i, 0] - tri_info[t, 2]) * nx + (v[i, 1] - tri_info[t, 3]) * ny
                  + (v[i, 2] - tri_info[t, 4]) * nz)
            f = lubrication(r[i], m[i], sep, vn, params[i_mu], params[i_lcut],
                            params[i_lmin2], params[i_planar] > 0.0, params[i_dt])
            F[i, 0] += f * nx
            F[i, 1] += f * ny
            F[i, 2] += f * nz
            row = row0 + int(tri_info[t, 0])
            wall_force[row, 0] -= f * nx
            wall_force[row, 1] -= f * ny
            wall_force[row, 2] -= f * nz
    return ncontact


@numba.njit(cache=True, error_model="numpy")
def run_kernel(nsteps, dt, skin_half2, bodies, pairs, hist, planes, cylinders, wall_hist,
               table, params, loads, planar, x_build):
    """Up to ``nsteps`` velocity-Verlet steps with fixed walls; stops early, before the
    forces, when a particle has moved more than skin/2 since the list was built.

    Returns (steps completed, contacts, rebuild needed).
    """
    x, v, w, m, inertia = bodies.x, bodies.v, bodies.w, bodies.m, bodies.inertia
    F, T = loads.F, loads.T
    n = 0
    if parallel:  # a step's second half kick and the next one's drift in one pass
        dmax = initial_integrate(x, v, w, F, T, m, inertia, dt, x_build)
        start_loads(loads)  # then each step's drift starts the next one's
        for s in range(nsteps):
            if dmax > skin_half2:  # F holds started loads: the caller computes the forces
                return s, n, True
            n = coloured_pairs(bodies, pairs, hist, table, params, loads.F, loads.T)
            walls, dmax = particle_blocks(bodies, pairs, planes, cylinders, wall_hist, table,
                                          params, loads, planar, dt, True, s + 1 < nsteps,
                                          x_build)
            n += walls
        return nsteps, n, False
    for s in range(nsteps):
        dmax = initial_integrate(x, v, w, F, T, m, inertia, dt, x_build)
        if dmax > skin_half2:
            return s, n, True
        n = force_kernel(bodies, pairs, hist, planes, cylinders, wall_hist, table, params,
                         loads, planar)
        final_integrate(v, w, F, T, m, inertia, dt)
    return nsteps, n, False
