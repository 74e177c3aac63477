# SPDX-License-Identifier: MIT
"""DEM time-step limits (DESIGN.md §3, reference README §6)."""

from __future__ import annotations

import numpy as np

__all__ = ["hertz_time", "rayleigh_time"]


def rayleigh_time(radius, density, shear_modulus, poisson) -> float:
    """Smallest Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766)."""
    t = np.pi * np.asarray(radius) * np.sqrt(np.asarray(density) / np.asarray(shear_modulus))
    return float(np.min(t / (0.1631 * np.asarray(poisson) + 0.8766)))


def hertz_time(m_star, r_star, y_star, v_max) -> float:
    """Hertz contact duration 2.87 (m*^2 / (R* Y*^2 v_max))^(1/5) of an elastic impact."""
    return float(2.87 * (m_star**2 / (r_star * y_star**2 * v_max)) ** 0.2)
