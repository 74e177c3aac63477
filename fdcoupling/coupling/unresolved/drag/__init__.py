# SPDX-License-Identifier: MIT
"""Drag closures of unresolved coupling: the force of the fluid on one particle in a
suspension of fluid fraction eps, from the slip velocity w = u - v.

Each closure is a file with one function, ``coefficient(d, eps, speed, rho, mu)``: the
drag per slip velocity K (N s/m for spheres), so that F = K w. It is the form the coupled
step needs, F explicit on the particle and K (u - v) semi-implicit in the fluid. Closures
are chosen by name (:data:`CLOSURES`, :func:`drag_force`) and imported only when used.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
from scipy.optimize import brentq

from fdcoupling.errors import InputError

__all__ = ["CLOSURES", "bed_fluid_fraction", "coefficient", "drag_force", "fluidisation_velocity",
           "particle_reynolds", "terminal_velocity"]

#: name -> (module, what it is)
CLOSURES = {
    "schiller-naumann": ("schiller_naumann", "single sphere (Schiller & Naumann 1933), no "
                         "crowding"),
    "di-felice": ("di_felice", "Di Felice (1994): the single-sphere drag times eps^(2-chi)"),
    "gidaspow": ("gidaspow", "Gidaspow (1994): Ergun (eps < 0.8), Wen & Yu (eps >= 0.8)"),
    "beetstra": ("beetstra", "Beetstra, van der Hoef & Kuipers (2007), lattice-Boltzmann "
                 "fit for monodisperse arrays"),
    "rong": ("rong", "Rong, Dong & Yu (2013): Di Felice's form refitted to packed beds"),
    "tang": ("tang", "Tang et al. (2015), immersed-boundary fit for static arrays"),
    "koch-hill": ("koch_hill", "Koch & Hill (2001), lattice-Boltzmann arrays (Hill, Koch "
                  "& Ladd)"),
}


def particle_reynolds(d, eps, speed, rho: float, mu: float) -> np.ndarray:
    """Re_p = rho eps d ``|w|`` / mu (the superficial slip velocity's Reynolds number)."""
    return rho * np.asarray(eps) * np.asarray(d) * np.asarray(speed) / mu


def coefficient(name: str, d, eps, speed, rho: float, mu: float) -> np.ndarray:
    """The drag per slip velocity K of the closure ``name`` for particles of diameter ``d``
    at fluid fraction ``eps`` and slip speed ``speed`` (arrays broadcast together)."""
    if name not in CLOSURES:
        raise InputError(f"coupling: unknown drag closure {name!r}; known: "
                         f"{', '.join(sorted(CLOSURES))}")
    eps = np.asarray(eps, dtype=float)
    if np.any((eps <= 0.0) | (eps > 1.0)):
        raise InputError("coupling: the fluid fraction must be in (0, 1]")
    module = importlib.import_module(f"{__name__}.{CLOSURES[name][0]}")
    return module.coefficient(np.asarray(d, dtype=float), eps,
                              np.asarray(speed, dtype=float), float(rho), float(mu))


def drag_force(name: str, d, eps, slip: np.ndarray, rho: float, mu: float) -> np.ndarray:
    """The drag on each particle, F = K w, for slip velocities ``slip`` (n x 3)."""
    slip = np.asarray(slip, dtype=float)
    k = coefficient(name, d, eps, np.linalg.norm(slip, axis=-1), rho, mu)
    return k[..., None] * slip


def terminal_velocity(name: str, d: float, density: float, rho: float, mu: float,
                      gravity: float, eps: float = 1.0) -> float:
    """The slip speed at which the closure ``name`` carries the buoyant weight of a sphere
    of diameter ``d`` and ``density`` at fluid fraction ``eps``: the reference every
    settling and bed case is measured against."""
    weight = (density - rho) * gravity * math.pi * d**3 / 6.0
    if not weight > 0.0:
        raise InputError("coupling: a terminal velocity needs a particle heavier than the "
                         "fluid and gravity > 0")

    def excess(w: float) -> float:
        return float(coefficient(name, d, eps, w, rho, mu)) * w - weight

    high = weight / (3.0 * math.pi * mu * d)  # Stokes; raised below until it brackets
    while excess(high) < 0.0:
        high *= 4.0
    return brentq(excess, 0.0, high, xtol=1e-15 * high)


def fluidisation_velocity(name: str, eps: float, d: float, density: float, rho: float,
                          mu: float, gravity: float) -> float:
    """The superficial velocity U that the closure ``name`` balances in a homogeneous bed of
    fluid fraction ``eps``: K(eps, s) s = eps (rho_p - rho) g V_p at the interstitial slip
    s = U / eps (model A; the bed's pressure gradient carries the rest of the weight)."""
    slip = terminal_velocity(name, d, rho + eps * (density - rho), rho, mu, gravity, eps)
    return eps * slip


def bed_fluid_fraction(name: str, superficial: float, d: float, density: float, rho: float,
                       mu: float, gravity: float) -> float:
    """The fluid fraction of a homogeneous bed fluidised at ``superficial`` velocity by the
    closure ``name``: the inverse of :func:`fluidisation_velocity`, the bed a code solving
    the closure exactly must reach (what an empirical law such as Richardson-Zaki's is then
    compared with)."""
    def excess(eps: float) -> float:
        return fluidisation_velocity(name, eps, d, density, rho, mu, gravity) - superficial

    if not 0.0 < superficial < fluidisation_velocity(name, 1.0, d, density, rho, mu, gravity):
        raise InputError(f"coupling: a superficial velocity of {superficial:g} m/s does not "
                         "fluidise a bed of this closure (0 < U < U_t)")
    return brentq(excess, 1e-3, 1.0, xtol=1e-14)
