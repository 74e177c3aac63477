# SPDX-License-Identifier: MIT
"""DEM time-step limits: the Rayleigh-wave time of the smallest particle (Li, Xu & Thornton
2005; LIGGGHTS documentation) and the Hertz contact duration (Johnson 1985)."""

from __future__ import annotations

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["DEM_STEP_FRACTION", "check_inserted", "choose_step", "hertz_time",
           "particle_rayleigh_time", "rayleigh_time"]

#: the default DEM step, as a fraction of the smallest Rayleigh time (0.1-0.3 is usual)
DEM_STEP_FRACTION = 0.2


def rayleigh_time(radius, density, shear_modulus, poisson) -> float:
    """Smallest Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766)."""
    t = np.pi * np.asarray(radius) * np.sqrt(np.asarray(density) / np.asarray(shear_modulus))
    return float(np.min(t / (0.1631 * np.asarray(poisson) + 0.8766)))


def hertz_time(m_star, r_star, y_star, v_max) -> float:
    """Hertz contact duration 2.87 (m*^2 / (R* Y*^2 v_max))^(1/5) of an elastic impact."""
    return float(2.87 * (m_star**2 / (r_star * y_star**2 * v_max)) ** 0.2)


def particle_rayleigh_time(particles, materials) -> float:
    """The smallest Rayleigh time of ``particles`` (radius, density, material index into
    ``materials``)."""
    shear = np.array([m.shear_modulus for m in materials])[particles.material]
    nu = np.array([m.poisson for m in materials])[particles.material]
    return rayleigh_time(particles.radius, particles.density, shear, nu)


def choose_step(dt: float | None, rayleigh: float, allow_large_dt: bool = False) -> float:
    """The DEM step: ``dt``, or ``DEM_STEP_FRACTION`` of the Rayleigh time when None.

    Raises:
        InputError: ``dt`` not positive, or above the Rayleigh time without
            ``allow_large_dt``.
    """
    if dt is None:
        return DEM_STEP_FRACTION * rayleigh
    if not (np.isfinite(dt) and dt > 0):
        raise InputError(f"dem: dt must be positive, got {dt}")
    if dt > rayleigh and not allow_large_dt:
        raise InputError(
            f"dem: dt = {dt:.3g} s exceeds the Rayleigh time {rayleigh:.3g} s of the smallest "
            f"particle; use dt <= {DEM_STEP_FRACTION * rayleigh:.3g} s "
            f"({DEM_STEP_FRACTION:g} T_R) or set allow_large_dt")
    return float(dt)


def check_inserted(dt: float, particles, materials, allow_large_dt: bool = False) -> None:
    """Refuse inserted ``particles`` whose Rayleigh time is below the running step ``dt``."""
    t_r = particle_rayleigh_time(particles, materials)
    if dt > t_r and not allow_large_dt:
        raise InputError(f"dem: the inserted particles' Rayleigh time {t_r:.3g} s is below "
                         f"the DEM step {dt:.3g} s")
