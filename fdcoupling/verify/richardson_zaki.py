# SPDX-License-Identifier: MIT
"""``richardson-zaki``: a liquid–solid fluidised bed at several superficial velocities, its
fluid fraction against Richardson & Zaki (1954), U = U_t eps^n.

The particles and liquid of Lethe's fluidised bed (:mod:`fdcoupling.verify.beds`), here
12 000 of them in a 61.8 x 61.8 mm column (20 diameters; the quick level: 1 000 in a
10 d column) with slip side walls (no wall friction on the liquid: the wide bed's
behaviour), Di Felice drag, model A, diffusion coarse graining of b = 3 d. The bed is
settled by the DEM alone on a distributor plate 12 mm above the inlet (a DEM wall: the
liquid passes it), then fluidised at a constant inlet velocity until it has expanded; its
fluid fraction is measured three ways, averaged over the last third of the run, in the
middle half of the bed's height:

- from the pressure slope: eps = 1 + (dp/dz) / ((rho_p - rho) g), dp/dz averaged over
  the column's cross-section (Lethe's check);
- from the band: one minus the spheres' volume there over the band's;
- from the particles: the mean fluid fraction they see there, which weighs each place by
  its particles and leans to the denser places of a bed that is not uniform.

The full level judges all three (the issue names the pressure slope and the particles; the
band is the volume average Richardson and Zaki's eps is).

and compared with Richardson–Zaki at the superficial velocity that crosses the outlet:
eps = (U / U_t)^(1/n), U_t of the Di Felice force balance at eps = 1, n = 2.39 for
Re_t > 500 (no wall term: the walls slip). Beside it, the fraction at which Di Felice's
closure itself balances a homogeneous bed (reported): what the closure contributes to the
difference.

A bed must be tall against the bandwidth, and wide against a diameter. The smoothing
reaches about b into the clear liquid above the bed, where its top layers then see a
looser bed and less drag and rest on the ones below: in a 10 d bed of 1 000 spheres at
0.095 m/s that made the pressure slope 35 % and the particles' fraction 8 % denser than
Richardson-Zaki, in the 33 d bed of 3 000 +5.8 % and -0.5 %. And no centre comes closer
to a side wall than a radius, so the layer along the walls is looser and carries more of
the liquid: in the 10 d column the 33 d bed came out 5 % looser than in the 20 d column of
the same height (Richardson and Zaki's own wall term, log U_i = log U_t - d / D, says the
same way). The quick level's 14 d bed in the 10 d column judges the particles alone: over
its last third of a second the pressure slope of so short a bed is one draw of a
fluctuating bed, +0.3 ... +6.7 % from Richardson-Zaki over nine start beds (the lattice's
seed) and 1.3 points apart between the serial and the threaded DEM kernels on one bed,
while the particles' fraction stayed within -2.8 ... -0.1 % (docs/verification.md); the
slope and the band (set by a diffuse top) are reported.
"""

from __future__ import annotations

import typing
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
    closure_fluid_fraction,
    lattice_bed,
    settle,
    terminal_velocity,
)
from fdcoupling.verify.report import CaseResult, Metric, write_csv

__all__ = ["richardson_zaki"]

DRAG = "di-felice"
#: the cells' height (across: the column's width over ``Level.across``), the bandwidth
CELL_HEIGHT = 0.006
BANDWIDTH = 3 * DIAMETER
#: the distributor plate the bed rests on
PLATE = 0.012


class Level(typing.NamedTuple):
    particles: int
    width: float  # m, the square column's
    across: int  # cells across it
    speeds: tuple[float, ...]  # m/s, the inlet's
    dt: float  # s, fluid step
    duration: float  # s
    height: float  # m, the column's
    judged: tuple[str, ...]  # the fractions judged against Richardson-Zaki (5 %)


_LEVELS = {"quick": Level(1000, 0.0309, 5, (0.157,), 0.005, 1.0, 0.15, ("particles",)),
           "full": Level(12000, 0.0618, 10, (0.10, 0.157, 0.22), 0.005, 4.0, 0.3,
                         ("particles", "pressure", "band"))}


def _run(comm, level: Level, superficial: float) -> dict:
    box = (level.width, level.width, level.height)
    dem = settle(lattice_bed(level.particles, level.width, PLATE),
                 box_walls((0.0, 0.0, PLATE), box), 0.3)
    domain = meshing.box(comm, (0.0, 0.0, 0.0), box,
                         n=(level.across, level.across, round(level.height / CELL_HEIGHT)))
    fields = PhaseFields(domain.mesh, DIAMETER, bandwidth=BANDWIDTH)
    # the interstitial velocity of VANS, the superficial one in the clear liquid below the
    # plate (the outlet's flux says what crossed the bed)
    inlet = Velocity("bottom", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                       np.full(x.shape[1], superficial)]),
                     time_dependent=False)
    bcs = [inlet, Outflow("top")] + [Slip(b) for b in ("left", "right", "front", "back")]
    solver = ProjectionSolver(domain, bcs, density=FLUID_DENSITY,
                              viscosity=FLUID_DENSITY * KINEMATIC_VISCOSITY, dt=level.dt,
                              elements="P1/P1", volume_averaging=fields.volume_averaging,
                              petsc_options_prefix="fdc_rz_")
    step = UnresolvedStep(solver, dem, fields, drag=DRAG)
    monitor = BedMonitor(domain, solver, fields, PLATE)
    samples = []
    steps = round(level.duration / level.dt)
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
    spec = _LEVELS[level]
    u_t = terminal_velocity(DRAG)
    reynolds = u_t * DIAMETER / KINEMATIC_VISCOSITY
    metrics, rows = {}, []
    notes = {"U_t": u_t, "Re_t": reynolds, "n": EXPONENT, "particles": spec.particles,
             "column_width": spec.width, "judged": list(spec.judged)}
    dofs = 0
    for u in spec.speeds:
        r = _run(comm, spec, u)
        reference = (r["superficial"] / u_t) ** (1.0 / EXPONENT)
        key = f"U{u:g}"
        for way in ("particles", "pressure", "band"):
            judged = {"tolerance": 0.05} if way in spec.judged else {"mode": "info"}
            metrics[f"fluid_fraction_{way}_{key}"] = Metric(r[f"eps_{way}"], reference,
                                                            **judged)
        metrics[f"fluid_fraction_closure_{key}"] = Metric(
            closure_fluid_fraction(DRAG, r["superficial"]), reference, mode="info")
        metrics[f"superficial_velocity_{key}"] = Metric(r["superficial"], mode="info",
                                                        unit="m/s")
        metrics[f"bed_height_{key}"] = Metric(r["height"], mode="info", unit="m")
        rows.append((u, r["superficial"], r["eps_particles"], r["eps_pressure"], reference,
                     r["height"], r["eps_band"]))
        dofs = r["dofs"]
    write_csv(comm, out, "richardson_zaki.csv", rows,
              "U_set,U,eps_particles,eps_pressure,eps_richardson_zaki,height,eps_band")
    return CaseResult(metrics, dofs, notes)
