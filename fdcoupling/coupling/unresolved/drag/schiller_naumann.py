# SPDX-License-Identifier: MIT
"""Schiller & Naumann (1933) drag of a single sphere: C_D = 24/Re (1 + 0.15 Re^0.687) below
Re = 1000, 0.44 above (Clift, Grace & Weber 1978, Table 5.2); the fluid fraction is not
used (a sphere alone in the fluid)."""

import numpy as np


def coefficient(d, eps, speed, rho, mu):
    """K = 3 pi mu d (1 + 0.15 Re^0.687) (Re < 1000), 0.055 pi rho d^2 |w| above."""
    re = rho * d * speed / mu
    low = 3.0 * np.pi * mu * d * (1.0 + 0.15 * re**0.687)
    high = 0.5 * 0.44 * rho * np.pi * d**2 / 4.0 * speed
    return np.where(re < 1000.0, low, high) * np.ones_like(eps)
