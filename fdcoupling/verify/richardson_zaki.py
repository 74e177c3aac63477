# SPDX-License-Identifier: MIT
"""``richardson-zaki``: a liquid–solid fluidised bed at several superficial velocities, its
fluid fraction against Richardson & Zaki (1954), U = U_t eps^n.

The particles and liquid of Lethe's fluidised bed (:mod:`fdcoupling.verify.beds`), here
about a thousand of them in a 31 x 31 mm column with slip side walls (no wall
friction on the liquid: the wide bed's behaviour), Di Felice drag, model A, diffusion
coarse graining of b = 3 d. The bed is settled by the DEM alone on a distributor plate
12 mm above the inlet (a DEM wall: the liquid passes it), then
fluidised at a constant inlet velocity until it has expanded; its fluid fraction is
measured twice, averaged over the last third of the run:

- from the particles: the mean fluid fraction the particles in the middle of the bed see;
- from the pressure slope: eps = 1 + (dp/dz) / ((rho_p - rho) g), dp/dz averaged over
  the column's cross-section between a quarter and three quarters of the bed's height;

and compared with Richardson–Zaki at the superficial velocity that crosses the outlet:
eps = (U / U_t)^(1/n), U_t of the Di Felice force balance at eps = 1, n = 2.39 for
Re_t > 500 (no wall term: the walls slip).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem.walls import box_walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.verify.beds import (
    DIAMETER,
    EXPONENT,
    FLUID_DENSITY,
    KINEMATIC_VISCOSITY,
    BedMonitor,
    lattice_bed,
    settle,
    terminal_velocity,
)
from fdcoupling.verify.report import CaseResult, Metric, write_csv

__all__ = ["richardson_zaki"]

DRAG = "di-felice"
#: the column (10 diameters wide), its cells, the coarse graining's bandwidth
BOX = (0.0309, 0.0309, 0.15)
CELLS = (5, 5, 25)
BANDWIDTH = 3 * DIAMETER
#: the distributor plate the bed rests on
PLATE = 0.012
#: per level: particles, superficial velocities, fluid step, duration
_LEVELS = {"quick": (1000, (0.157,), 0.005, 1.0),
           "full": (1000, (0.10, 0.157, 0.22), 0.005, 2.0)}


def _run(comm, n: int, superficial: float, dt: float, duration: float) -> dict:
    dem = settle(lattice_bed(n, BOX[0], PLATE), box_walls((0.0, 0.0, PLATE), BOX), 0.3)
    domain = meshing.box(comm, (0.0, 0.0, 0.0), BOX, n=CELLS)
    fields = PhaseFields(domain.mesh, DIAMETER, bandwidth=BANDWIDTH)
    # the interstitial velocity of VANS, the superficial one in the clear liquid below the
    # plate (the outlet's flux says what crossed the bed)
    inlet = Velocity("bottom", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                       np.full(x.shape[1], superficial)]),
                     time_dependent=False)
    bcs = [inlet, Outflow("top")] + [Slip(b) for b in ("left", "right", "front", "back")]
    solver = ProjectionSolver(domain, bcs, density=FLUID_DENSITY,
                              viscosity=FLUID_DENSITY * KINEMATIC_VISCOSITY, dt=dt,
                              elements="P1/P1", volume_averaging=fields.volume_averaging,
                              petsc_options_prefix="fdc_rz_")
    step = UnresolvedStep(solver, dem, fields, drag=DRAG)
    monitor = BedMonitor(domain, solver, fields, PLATE)
    samples = []
    steps = round(duration / dt)
    for k in range(steps):
        step.step()
        if k >= 2 * steps // 3:
            samples.append(monitor.sample(dem.particles.x, step.fluid_fraction))
    q, eps_particles, eps_pressure, top, eps_band = np.mean(samples, axis=0)
    return {"superficial": float(q), "eps_particles": float(eps_particles),
            "eps_pressure": float(eps_pressure), "height": float(top),
            "eps_band": float(eps_band),
            "dofs": solver.num_dofs}


def richardson_zaki(comm: MPI.Comm, level: str = "quick", out: Path | None = None
                    ) -> CaseResult:
    """Bed fluid fraction of a liquid-fluidised bed against Richardson–Zaki."""
    n, speeds, dt, duration = _LEVELS[level]
    u_t = terminal_velocity(DRAG)
    reynolds = u_t * DIAMETER / KINEMATIC_VISCOSITY
    metrics, rows = {}, []
    notes = {"U_t": u_t, "Re_t": reynolds, "n": EXPONENT, "particles": n}
    dofs = 0
    for u in speeds:
        r = _run(comm, n, u, dt, duration)
        reference = (r["superficial"] / u_t) ** (1.0 / EXPONENT)
        key = f"U{u:g}"
        metrics[f"fluid_fraction_particles_{key}"] = Metric(r["eps_particles"], reference, 0.05)
        metrics[f"fluid_fraction_pressure_{key}"] = Metric(r["eps_pressure"], reference, 0.05)
        metrics[f"fluid_fraction_band_{key}"] = Metric(r["eps_band"], reference, mode="info")
        metrics[f"superficial_velocity_{key}"] = Metric(r["superficial"], mode="info",
                                                        unit="m/s")
        metrics[f"bed_height_{key}"] = Metric(r["height"], mode="info", unit="m")
        rows.append((u, r["superficial"], r["eps_particles"], r["eps_pressure"], reference,
                     r["height"], r["eps_band"]))
        dofs = r["dofs"]
    write_csv(comm, out, "richardson_zaki.csv", rows,
              "U_set,U,eps_particles,eps_pressure,eps_richardson_zaki,height,eps_band")
    return CaseResult(metrics, dofs, notes)
