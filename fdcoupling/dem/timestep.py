# SPDX-License-Identifier: MIT
"""DEM time-step limits: the Rayleigh-wave time of the smallest particle (Li, Xu & Thornton
2005; LIGGGHTS documentation) and the Hertz contact duration (Johnson 1985)."""

from __future__ import annotations

import numpy as np

__all__ = ["DEM_STEP_FRACTION", "hertz_time", "rayleigh_time"]

#: the default DEM step, as a fraction of the smallest Rayleigh time (0.1-0.3 is usual)
DEM_STEP_FRACTION = 0.2


def rayleigh_time(radius, density, shear_modulus, poisson) -> float:
    """Smallest Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766)."""
    t = np.pi * np.asarray(radius) * np.sqrt(np.asarray(density) / np.asarray(shear_modulus))
    return float(np.min(t / (0.1631 * np.asarray(poisson) + 0.8766)))


def hertz_time(m_star, r_star, y_star, v_max) -> float:
    """Hertz contact duration 2.87 (m*^2 / (R* Y*^2 v_max))^(1/5) of an elastic impact."""
    return float(2.87 * (m_star**2 / (r_star * y_star**2 * v_max)) ** 0.2)
