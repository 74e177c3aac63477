# SPDX-License-Identifier: MIT
"""``richardson-zaki``: a liquid–solid fluidised bed at several superficial velocities, its
fluid fraction against Richardson & Zaki (1954), U = U_t eps^n.

The particles and liquid of Lethe's fluidised bed (after Ferreira et al. 2023, Powder
Technol. 426:118652): alumina spheres d = 3.09 mm, rho_p = 3585.9 kg/m^3 (E = 1e7 Pa,
Poisson 0.3, e = 0.9, friction 0.1) in water (rho = 997 kg/m^3, nu = 8.379e-7 m^2/s),
here about a thousand of them in a 31 x 31 mm column with slip side walls (no wall
friction on the liquid: the wide bed's behaviour), Di Felice drag, model A, diffusion
coarse graining of b = 3 d. The bed is settled by the DEM alone on a distributor plate
12 mm above the inlet (a DEM wall: the liquid passes it), then
fluidised at a constant inlet velocity until it has expanded; its fluid fraction is
measured twice, averaged over the last third of the run:

- from the particles: the mean fluid fraction the particles in the middle of the bed see;
- from the pressure slope: eps = 1 - (dp/dz) / ((rho_p - rho) g) between two heights in
  the bed (a quarter and three quarters of its height);

and compared with Richardson–Zaki at the superficial velocity that crosses the outlet:
eps = (U / U_t)^(1/n), U_t of the Di Felice force balance at eps = 1, n = 2.39 for
Re_t > 500 (no wall term: the walls slip).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.unresolved.drag import coefficient
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.walls import box_walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.fluid.probes import Probe
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["richardson_zaki", "terminal_velocity"]

DIAMETER, PARTICLE_DENSITY = 3.09e-3, 3585.9
FLUID_DENSITY, KINEMATIC_VISCOSITY = 997.0, 8.379e-7
GRAVITY = 9.81
MATERIAL = Material(young=1e7, poisson=0.3, restitution=0.9, friction=0.1)
DRAG = "di-felice"
#: the column (10 diameters wide), its cells, the coarse graining's bandwidth
BOX = (0.0309, 0.0309, 0.15)
CELLS = (5, 5, 25)
BANDWIDTH = 3 * DIAMETER
#: the distributor plate the bed rests on (a DEM wall only: clear liquid below it, so that
#: the inlet's velocity is the superficial one)
PLATE = 0.012
#: the Richardson-Zaki exponent for Re_t > 500
EXPONENT = 2.39
#: per level: particles, superficial velocities, fluid step, duration
_LEVELS = {"quick": (1000, (0.157,), 0.005, 1.0),
           "full": (1000, (0.10, 0.157, 0.22), 0.005, 2.0)}


def terminal_velocity() -> float:
    """U_t of the Di Felice force balance at eps = 1."""
    mu = FLUID_DENSITY * KINEMATIC_VISCOSITY
    weight = (PARTICLE_DENSITY - FLUID_DENSITY) * GRAVITY * math.pi * DIAMETER**3 / 6.0
    return brentq(lambda w: float(coefficient(DRAG, DIAMETER, 1.0, w, FLUID_DENSITY, mu)) * w
                  - weight, 1e-6, 10.0, xtol=1e-12)


def _settled_bed(n: int) -> DEM:
    """``n`` spheres on a lattice across the column, settled on its floor (DEM only)."""
    spacing = 1.1 * DIAMETER
    per_row = int(BOX[0] // spacing)
    axis = (np.arange(per_row) + 0.5) * BOX[0] / per_row
    layers = math.ceil(n / per_row**2)
    z = PLATE + 0.7 * DIAMETER + np.arange(layers) * spacing
    x = np.stack(np.meshgrid(axis, axis, z, indexing="ij"), axis=-1).reshape(-1, 3)
    x = x[np.argsort(x[:, 2], kind="stable")][:n]
    x[:, :2] += np.random.default_rng(11).uniform(-0.02, 0.02, (len(x), 2)) * DIAMETER
    dem = DEM(Particles.create(x, DIAMETER / 2, PARTICLE_DENSITY), [MATERIAL],
              walls=box_walls((0.0, 0.0, PLATE), BOX), gravity=(0.0, 0.0, -GRAVITY),
              fluid_density=FLUID_DENSITY)
    dem.run(int(0.3 / dem.dt))
    return dem


def _run(comm, n: int, superficial: float, dt: float, duration: float) -> dict:
    dem = _settled_bed(n)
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
    ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags)
    outlet = ds(domain.facet_tag("top"))
    area = BOX[0] * BOX[1]
    flux = dolfinx.fem.form(fields.fraction * solver.u[2] * outlet)
    p = dem.particles
    samples = []
    steps = round(duration / dt)
    for k in range(steps):
        step.step()
        if k < 2 * steps // 3:
            continue
        z = p.x[:, 2] - PLATE
        top = float(np.quantile(z, 0.99)) + DIAMETER / 2
        middle = (z > 0.25 * top) & (z < 0.75 * top)
        heights = np.array([[BOX[0] / 2, BOX[1] / 2, PLATE + 0.25 * top],
                            [BOX[0] / 2, BOX[1] / 2, PLATE + 0.75 * top]])
        pressure = Probe(domain.mesh, heights)(solver.p)[:, 0]
        slope = (pressure[0] - pressure[1]) / (0.5 * top)
        q = comm.allreduce(dolfinx.fem.assemble_scalar(flux), op=MPI.SUM) / area
        samples.append((q, float(np.mean(step.fluid_fraction[middle])),
                        1.0 - slope / ((PARTICLE_DENSITY - FLUID_DENSITY) * GRAVITY), top))
    q, eps_particles, eps_pressure, top = np.mean(samples, axis=0)
    return {"superficial": float(q), "eps_particles": float(eps_particles),
            "eps_pressure": float(eps_pressure), "height": float(top),
            "dofs": solver.num_dofs}


def richardson_zaki(comm: MPI.Comm, level: str = "quick", out: Path | None = None
                    ) -> CaseResult:
    """Bed fluid fraction of a liquid-fluidised bed against Richardson–Zaki."""
    n, speeds, dt, duration = _LEVELS[level]
    u_t = terminal_velocity()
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
        metrics[f"superficial_velocity_{key}"] = Metric(r["superficial"], mode="info",
                                                        unit="m/s")
        metrics[f"bed_height_{key}"] = Metric(r["height"], mode="info", unit="m")
        rows.append((u, r["superficial"], r["eps_particles"], r["eps_pressure"], reference,
                     r["height"]))
        dofs = r["dofs"]
    if out is not None and comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        np.savetxt(out / "richardson_zaki.csv", np.array(rows), delimiter=",",
                   header="U_set,U,eps_particles,eps_pressure,eps_richardson_zaki,height",
                   comments="")
    return CaseResult(metrics, dofs, notes)
