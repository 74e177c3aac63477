# SPDX-License-Identifier: MIT
"""Koch & Hill (2001), Annu. Rev. Fluid Mech. 33:619, from the lattice-Boltzmann arrays of
Hill, Koch & Ladd (2001), J. Fluid Mech. 448:243. Their F is the whole fluid force on a
particle over the Stokes drag at the superficial velocity, 3 pi mu d eps ``|w|``; the drag
without the mean pressure gradient's share is eps times it, so K = 3 pi mu d eps^2 F with

    F = F0(phi) + F3(phi) Re / 2,        Re = rho eps d |w| / mu (Re / 2: their radius),
    F0 = (1 + 3 sqrt(phi / 2) + 135/64 phi ln(phi) + 16.14 phi)
         / (1 + 0.681 phi - 8.48 phi^2 + 8.16 phi^3)          (phi < 0.4),
    F0 = 10 phi / eps^3                                        (phi >= 0.4, Carman-Kozeny),
    F3 = 0.0673 + 0.212 phi + 0.0232 / eps^5.

The Re-linear form is the moderate-Reynolds fit (Re / 2 above about 20) that CFDEM and
Lethe use; the authors' Re^2 correction at lower Re is left out, as there."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = 3 pi mu d eps^2 (F0 + F3 Re / 2)."""
    phi = 1.0 - eps
    re = rho * d * eps * speed / mu
    dilute = phi < 0.4
    with np.errstate(divide="ignore", invalid="ignore"):
        log_term = np.where(phi > 0.0, 135.0 / 64.0 * phi * np.log(phi), 0.0)
    f0_dilute = ((1.0 + 3.0 * np.sqrt(phi / 2.0) + log_term + 16.14 * phi)
                 / (1.0 + 0.681 * phi - 8.48 * phi**2 + 8.16 * phi**3))
    f0 = np.where(dilute, f0_dilute, 10.0 * phi / eps**3)
    f3 = 0.0673 + 0.212 * phi + 0.0232 / eps**5
    return 3.0 * np.pi * mu * d * eps**2 * (f0 + 0.5 * f3 * re)
