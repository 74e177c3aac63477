# SPDX-License-Identifier: MIT
"""Rong, Dong & Yu (2013), Chem. Eng. Sci. 99:44: Di Felice's form refitted to
lattice-Boltzmann flows through packed beds of 0.4 < eps < 0.9 (Re up to 1000). The
single-sphere drag at the superficial slip, F = 1/2 C_D rho (pi d^2 / 4) eps^2 |w| w
eps^(-chi), C_D = (0.63 + 4.8 / sqrt(Re))^2 (Dallavalle), with the exponent

    chi = 2.65 (eps + 1) - (5.3 - 3.5 eps) eps^2 exp(-(1.5 - log10 Re)^2 / 2),

Re = rho eps d ``|w|`` / mu. Lethe's liquid-solid fluidised bed uses it."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = 1/2 C_D rho (pi d^2 / 4) eps^(2 - chi) |w| (C_D |w| finite as |w| -> 0)."""
    re = rho * eps * d * speed / mu
    with np.errstate(divide="ignore", invalid="ignore"):
        peak = np.exp(-0.5 * (1.5 - np.log10(re)) ** 2)
    peak = np.where(re > 0.0, peak, 0.0)
    chi = 2.65 * (eps + 1.0) - (5.3 - 3.5 * eps) * eps**2 * peak
    cd_speed = (0.63 * np.sqrt(speed) + 4.8 * np.sqrt(mu / (rho * eps * d))) ** 2
    return 0.5 * cd_speed * rho * np.pi * d**2 / 4.0 * eps ** (2.0 - chi)
