# SPDX-License-Identifier: MIT
"""Gidaspow (1994), Multiphase Flow and Fluidization: the Ergun (1952) equation in dense
beds (eps < 0.8) and Wen & Yu (1966) in dilute ones. Per unit volume of the mixture,

    eps < 0.8:  beta = 150 (1 - eps)^2 mu / (eps d^2) + 1.75 (1 - eps) rho |w| / d,
    eps >= 0.8: beta = 3/4 C_D eps (1 - eps) rho |w| / d eps^-2.65,
                C_D = 24 / (eps Re) (1 + 0.15 (eps Re)^0.687)  (0.44 above eps Re = 1000),

with Re = rho d |w| / mu; one particle of volume V_p feels F = beta V_p / (1 - eps) w."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = beta V_p / (1 - eps)."""
    volume = np.pi * d**3 / 6.0
    ergun = volume * (150.0 * (1.0 - eps) * mu / (eps * d**2) + 1.75 * rho * speed / d)
    re = eps * rho * d * speed / mu  # the Reynolds number of the superficial slip
    # 3/4 C_D eps rho |w| / d eps^-2.65, with C_D |w| written without dividing by |w|
    cd_speed = np.where(re < 1000.0, 24.0 * mu / (eps * rho * d) * (1.0 + 0.15 * re**0.687),
                        0.44 * speed)
    wen_yu = volume * 0.75 * cd_speed * eps * rho / d * eps**-2.65
    return np.where(eps < 0.8, ergun, wen_yu)
