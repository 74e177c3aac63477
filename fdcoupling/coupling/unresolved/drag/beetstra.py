# SPDX-License-Identifier: MIT
"""Beetstra, van der Hoef & Kuipers (2007), AIChE J. 53:489, eq. 14: the drag on a sphere
of a monodisperse random array from lattice-Boltzmann simulations, solid fraction
phi = 1 - eps, Re = rho d eps |w| / mu:

    F / (3 pi mu d eps |w|) = 10 phi / eps^2 + eps^2 (1 + 1.5 sqrt(phi))
        + 0.413 Re / (24 eps^2) (1 / eps + 3 eps phi + 8.4 Re^-0.343)
          / (1 + 10^(3 phi) Re^(-(1 + 4 phi) / 2))."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = 3 pi mu d eps F(phi, Re)."""
    phi = 1.0 - eps
    re = rho * d * eps * speed / mu
    with np.errstate(divide="ignore", invalid="ignore"):
        inertial = (0.413 * re / (24.0 * eps**2) * (1.0 / eps + 3.0 * eps * phi
                                                    + 8.4 * re**-0.343)
                    / (1.0 + 10.0 ** (3.0 * phi) * re ** (-(1.0 + 4.0 * phi) / 2.0)))
    inertial = np.where(re > 0.0, inertial, 0.0)
    viscous = 10.0 * phi / eps**2 + eps**2 * (1.0 + 1.5 * np.sqrt(phi))
    return 3.0 * np.pi * mu * d * eps * (viscous + inertial)
