# SPDX-License-Identifier: MIT
"""Shear lift on a sphere: Saffman (1965), J. Fluid Mech. 22:385, for creeping flow, with
Mei's (1992), Int. J. Multiphase Flow 18:145, correction for finite Reynolds numbers, in
the form of Crowe et al. (2011), Multiphase Flows with Droplets and Particles, eq. 4.148:

    F = 1.61 C_s d^2 rho sqrt(nu / |omega|) (w x omega),     w = u - v, omega = curl u,
    C_s = (1 - 0.3314 sqrt(alpha)) exp(-Re / 10) + 0.3314 sqrt(alpha)      (Re <= 40),
    C_s = 0.0524 sqrt(alpha Re)                                           (Re > 40),

alpha = d ``|omega|`` / (2 ``|w|``), Re = d ``|w|`` / nu. C_s = 1 is Saffman's 6.46 mu a^2
``|w|`` sqrt(G / nu): a sphere that lags the flow drifts toward the faster fluid."""

import numpy as np

from fdcoupling._dolfinx import ufl


def fields(solver) -> dict:
    """The fluid's vorticity at the particles."""
    return {"vorticity": ufl.curl(solver.u)}


def force(state):
    """The lift on each particle (zero where the slip or the vorticity is)."""
    w, omega = state.slip, state.fluid["vorticity"]
    nu = state.viscosity / state.density
    d = state.diameter
    speed, spin = np.linalg.norm(w, axis=1), np.linalg.norm(omega, axis=1)
    live = (speed > 0.0) & (spin > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.where(live, 0.5 * d * spin / speed, 0.0)
        re = d * speed / nu
        root = 0.3314 * np.sqrt(alpha)
        c_s = np.where(re <= 40.0, (1.0 - root) * np.exp(-0.1 * re) + root,
                       0.0524 * np.sqrt(alpha * re))
        scale = np.where(live, 1.61 * c_s * d**2 * state.density * np.sqrt(nu / spin), 0.0)
    return scale[:, None] * np.cross(w, omega)
