# SPDX-License-Identifier: MIT
"""``single-particle-unresolved``: one sphere settling through cells from ten times to two
thirds of its diameter, unresolved (Lethe's unresolved single-particle sedimentation:
d = 2 mm, rho_p = 1200, water-glycerol rho = 1115.6, nu = 1.77e-6 m^2/s, Di Felice drag).

Reference: the terminal velocity of the closure's own force balance in a quiescent fluid,
(rho_p - rho) g V = K(U_t) U_t at eps = 1 (U_t = 30.8 mm/s, Re = 35). With cells smaller
than the particle the coupling must not let the particle feel its own wake: the
diffusion method spreads its drag over b = 6 d whatever the cell, the centroid method
(PCM) puts it into the one cell holding the centre, where the solid fraction exceeds one
once the cells are near the particle's size. The terminal velocity is the mean over the
last fifth of the run; the reference is met when it is within 1 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling.unresolved import drag
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.walls import box_walls
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.verify.report import CaseResult, Metric, write_csv

__all__ = ["settle", "single_particle_unresolved", "terminal_velocity"]

DIAMETER, PARTICLE_DENSITY = 2e-3, 1200.0
FLUID_DENSITY, KINEMATIC_VISCOSITY = 1115.6, 1.77e-6
GRAVITY = 9.81
DRAG = "di-felice"
#: the column's width (at least two cells), height, the start height, time step, duration
WIDTH, HEIGHT, START, DT, DURATION = 0.02, 0.06, 0.05, 0.01, 0.8
#: per level, the diameters per cell and the methods
_LEVELS = {"quick": ((0.2, 0.5), ("diffusion", "centroid")),
           "full": ((0.1, 0.25, 0.5, 1.0, 1.5), ("diffusion", "centroid"))}


def terminal_velocity() -> float:
    """U_t of the closure's force balance at eps = 1."""
    return drag.terminal_velocity(DRAG, DIAMETER, PARTICLE_DENSITY, FLUID_DENSITY,
                                  FLUID_DENSITY * KINEMATIC_VISCOSITY, GRAVITY)


def settle(comm, per_cell: float, method: str, duration: float) -> dict:
    """The sphere released at rest on a mesh of ``per_cell`` diameters per cell with the
    coarse graining ``method``: its settling velocity (the mean of the last fifth of
    ``duration``), the fluid fraction it ends in, the lowest one of the run, cells, dofs
    and the velocity's history."""
    h = DIAMETER / per_cell
    width = max(WIDTH, 2 * h)
    n = [max(2, round(width / h)), max(2, round(width / h)), max(3, round(HEIGHT / h))]
    domain = meshing.box(comm, (0.0, 0.0, 0.0), (width, width, HEIGHT), n=n)
    fields = PhaseFields(domain.mesh, DIAMETER, coarse_graining=method)
    solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                              density=FLUID_DENSITY,
                              viscosity=FLUID_DENSITY * KINEMATIC_VISCOSITY, dt=DT,
                              elements="P1/P1", volume_averaging=fields.volume_averaging,
                              petsc_options_prefix=f"fdc_spu_{method}_")
    particles = Particles.create([[width / 2, width / 2, START]], DIAMETER / 2,
                                 PARTICLE_DENSITY)
    dem = DEM(particles, [Material(1e6)], walls=box_walls((0, 0, 0), (width, width, HEIGHT)),
              gravity=(0.0, 0.0, -GRAVITY), fluid_density=FLUID_DENSITY)
    step = UnresolvedStep(solver, dem, fields, drag=DRAG)
    steps = round(duration / DT)
    velocity, fraction, lowest = [], [], 1.0
    for _ in range(steps):
        step.step()
        velocity.append(-particles.v[0, 2])
        fraction.append(float(step.fluid_fraction[0]))
        lowest = min(lowest, fields.extremes.minimum)
    tail = slice(int(0.8 * steps), None)
    return {"velocity": float(np.mean(velocity[tail])), "fluid_fraction": fraction[-1],
            "min_fluid_fraction": lowest, "cells": domain.mesh.topology.index_map(3).size_global,
            "dofs": solver.num_dofs, "history": velocity}


def single_particle_unresolved(comm: MPI.Comm, level: str = "quick",
                               out: Path | None = None) -> CaseResult:
    """Terminal velocity of one unresolved sphere against its closure's force balance."""
    ratios, methods = _LEVELS[level]
    duration = DURATION if level == "full" else 0.5
    reference = terminal_velocity()
    metrics, notes, dofs = {}, {"terminal_velocity": reference, "diameters_per_cell": ratios}, 0
    for method in methods:
        for ratio in ratios:
            r = settle(comm, ratio, method, duration)
            key = f"{method}_dh{ratio:g}"
            mode = {"mode": "rel", "tolerance": 0.01} if method == "diffusion" else \
                {"mode": "info"}
            metrics[f"terminal_velocity_{key}"] = Metric(r["velocity"], reference, unit="m/s",
                                                         **mode)
            metrics[f"min_fluid_fraction_{key}"] = Metric(r["min_fluid_fraction"], mode="info")
            notes[key] = {"cells": r["cells"], "fluid_fraction_at_particle": r["fluid_fraction"]}
            dofs = max(dofs, r["dofs"])
            write_csv(comm, out, f"single_particle_unresolved_{key}.csv",
                      np.column_stack([DT * np.arange(1, len(r["history"]) + 1),
                                       r["history"]]), "t,settling_velocity")
    return CaseResult(metrics, dofs, notes)
