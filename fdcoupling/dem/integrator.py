# SPDX-License-Identifier: MIT
"""Velocity Verlet in two halves, so that external (hydrodynamic) forces and torques can be
applied between them (as LIGGGHTS' ``fix nve/sphere``).

Each particle is updated on its own (:func:`kick_drift_particle`, :func:`kick_particle`),
so the threaded loops give the same numbers as the serial ones. The loops are written twice (serial,
threaded) around the same per-particle update: numba's disk cache does not tell one
function compiled with and without ``parallel`` apart.
"""

import numba

__all__ = ["final_integrate", "final_integrate_threaded", "initial_integrate",
           "initial_integrate_threaded", "kick_drift_particle", "kick_particle"]


@numba.njit(cache=True)
def kick_drift_particle(i, x, v, w, F, T, m, inertia, dt, x_build):
    """Particle i: v += dt/2 F/m, w += dt/2 T/I, x += dt v; its squared displacement since
    the last neighbour-list build."""
    a = 0.5 * dt / m[i]
    b = 0.5 * dt / inertia[i]
    d2 = 0.0
    for c in range(3):
        v[i, c] += a * F[i, c]
        w[i, c] += b * T[i, c]
        x[i, c] += dt * v[i, c]
        d = x[i, c] - x_build[i, c]
        d2 += d * d
    return d2


@numba.njit(cache=True)
def kick_particle(i, v, w, F, T, m, inertia, dt):
    """Particle i: v += dt/2 F/m, w += dt/2 T/I."""
    a = 0.5 * dt / m[i]
    b = 0.5 * dt / inertia[i]
    for c in range(3):
        v[i, c] += a * F[i, c]
        w[i, c] += b * T[i, c]


@numba.njit(cache=True)
def initial_integrate(x, v, w, F, T, m, inertia, dt, x_build):
    """The first half kick and the drift; returns the largest squared displacement since
    the last neighbour-list build (positions ``x_build``)."""
    dmax = 0.0
    for i in range(x.shape[0]):
        dmax = max(dmax, kick_drift_particle(i, x, v, w, F, T, m, inertia, dt, x_build))
    return dmax


@numba.njit(cache=True)
def final_integrate(v, w, F, T, m, inertia, dt):
    """The second half kick."""
    for i in range(v.shape[0]):
        kick_particle(i, v, w, F, T, m, inertia, dt)


@numba.njit(cache=True, parallel=True)
def initial_integrate_threaded(x, v, w, F, T, m, inertia, dt, x_build):
    """:func:`initial_integrate` on numba's threads."""
    dmax = 0.0
    for i in numba.prange(x.shape[0]):
        dmax = max(dmax, kick_drift_particle(i, x, v, w, F, T, m, inertia, dt, x_build))
    return dmax


@numba.njit(cache=True, parallel=True)
def final_integrate_threaded(v, w, F, T, m, inertia, dt):
    """:func:`final_integrate` on numba's threads."""
    for i in numba.prange(v.shape[0]):
        kick_particle(i, v, w, F, T, m, inertia, dt)
