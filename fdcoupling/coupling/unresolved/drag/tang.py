# SPDX-License-Identifier: MIT
"""Tang, Peters, Kuipers, Kriebitzsch & van der Hoef (2015), AIChE J. 61:688, eq. 11: a
fit to immersed-boundary simulations of static random arrays (0.1 <= phi <= 0.6,
Re <= 1000). Normalised like Beetstra's (the drag over 3 pi mu d eps ``|w|``), phi = 1 - eps,
Re = rho eps d ``|w|`` / mu:

    F = 10 phi / eps^2 + eps^2 (1 + 1.5 sqrt(phi))
        + Re (0.11 phi (1 + phi) - 0.00456 / eps^4 + (0.169 eps + 0.0644 / eps^4) Re^-0.343).

The Stokes part is Beetstra's; the inertial part grows faster with phi."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = 3 pi mu d eps F(phi, Re)."""
    phi = 1.0 - eps
    re = rho * d * eps * speed / mu
    with np.errstate(divide="ignore", invalid="ignore"):
        power = np.where(re > 0.0, re**-0.343, 0.0)
    inertial = re * (0.11 * phi * (1.0 + phi) - 0.00456 / eps**4
                     + (0.169 * eps + 0.0644 / eps**4) * power)
    viscous = 10.0 * phi / eps**2 + eps**2 * (1.0 + 1.5 * np.sqrt(phi))
    return 3.0 * np.pi * mu * d * eps * (viscous + inertial)
