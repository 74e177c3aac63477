# SPDX-License-Identifier: MIT
"""Di Felice (1994), Int. J. Multiphase Flow 20:153: the drag of a sphere in a suspension is
the single-sphere drag at the superficial slip, F = 1/2 C_D rho (pi d^2 / 4) eps^2 |w| w
eps^(-chi), with C_D = (0.63 + 4.8 / sqrt(Re))^2 (Dallavalle) and
chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2), Re = rho eps d |w| / mu."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = 1/2 C_D rho (pi d^2 / 4) eps^(2 - chi) |w|; at |w| -> 0 the Stokes-like limit
    1/2 (4.8^2 mu / (rho eps d)) rho (pi d^2 / 4) eps^(2 - chi) (chi -> 3.7 - 0.65 e^-inf)."""
    re = rho * eps * d * speed / mu
    with np.errstate(divide="ignore", invalid="ignore"):
        chi = 3.7 - 0.65 * np.exp(-0.5 * (1.5 - np.log10(re)) ** 2)
        cd_speed = (0.63 * np.sqrt(speed) + 4.8 * np.sqrt(mu / (rho * eps * d))) ** 2
    chi = np.where(re > 0.0, chi, 3.7)
    return 0.5 * cd_speed * rho * np.pi * d**2 / 4.0 * eps ** (2.0 - chi)
