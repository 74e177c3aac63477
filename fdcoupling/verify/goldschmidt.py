# SPDX-License-Identifier: MIT
"""``fdcoupling bench goldschmidt``: OpenFOAM's own unresolved tutorial
(``lagrangian/DPMFoam/Goldschmidt``, after Goldschmidt's pseudo-2D bubbling bed), its cost
per simulated second and its mean pressure drop against the bed's weight.

The tutorial's scene (OpenFOAM v1912, as Debian ships it): a column 15 x 150 x 450 mm
(thin in x: symmetry planes there, no-slip walls at y = +-75 mm), 24 750 glass beads of
2.5 mm and 2 526 kg/m^3 on a 3 mm lattice (5 x 50 x 99, from z = 1.5 mm: the tutorial's
positions file), air (rho = 1.2 kg/m^3, nu = 1e-5 m^2/s) entering at the superficial
velocity 1.875 m/s, the Ergun / Wen & Yu drag (Gidaspow's family) and gravity on the
particles, no other force, E = 1e8 Pa, Poisson 0.35 (walls 0.23), friction 0.10 (walls
0.09), the cells 7.5 x 5 x 5 mm (2 x 30 x 90), DPMFoam's step 2e-5 s with 12 collision
sub-steps.

Here: the same particles, column and inlet, model B (drag / eps, no pressure-gradient
force: DPMFoam's form, its Ergun-Wen-Yu drag carries the 1/eps), Gidaspow drag, diffusion
coarse graining of b = 3 d, P1/P1 on the same 2 x 30 x 90 boxes (each six tetrahedra),
Hertz-Mindlin contacts with the restitution 0.97 of the tutorial's wall rebound (its
dashpot alpha = 0.02 is close to elastic), the DEM step 0.2 Rayleigh times, the fluid step
0.5 ms (CFL about 0.4 at 4 m/s; the drag is semi-implicit, DPMFoam takes 2e-5 s). Two
differences: the fluid column starts 25 mm below the bed's floor (the DEM wall z = 0), so
that the inlet sees clear air (eps = 1) and prescribes the superficial velocity itself,
where DPMFoam divides it by the inlet cells' fraction; and the tutorial's patch rebound
(e = 0.97, mu = 0.09) is a Hertz wall of the same restitution and friction.

Measured: core-seconds per simulated second (the coupled run, set-up excluded), the share
of each part of the coupled step, the DEM's particle-steps per second, and the mean
pressure drop (the inlet's mean pressure; the dynamic pressure, so its reference is the
bed's buoyant weight per cross-section) over the second half of the run. The quick level
is a 1 000-bead slice (5 x 10 x 20) of the same lattice in a 30 mm wide column for 0.1 s,
reported, not judged.

The fluid starts on the tutorial's lattice (``start = "lattice"``, as DPMFoam's tutorial
does), where the beads do not touch for the first 0.01 s, or on that lattice packed by the
DEM alone (``"packed"``: each bead nudged sideways by up to :data:`NUDGE` diameters, so
that the lattice's columns do not just stack, settled for the fall plus :data:`SETTLE`,
then at rest), where the beads are in contact from the first step: the cost of the DEM in
a dense bed. The packed positions are written (``goldschmidt_start.csv``) so that a peer
can start from the same bed.
"""

from __future__ import annotations

import math
import time
import typing
from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.walls import box_walls
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.verify.report import CaseResult, Metric, cores, write_csv

__all__ = ["STARTS", "bench_goldschmidt", "tutorial_positions"]

DIAMETER, PARTICLE_DENSITY = 2.5e-3, 2526.0
FLUID_DENSITY, KINEMATIC_VISCOSITY = 1.2, 1e-5
GRAVITY = 9.81
INLET = 1.875
PARTICLE = Material(young=1e8, poisson=0.35, restitution=0.97, friction=0.10)
WALL = Material(young=1e8, poisson=0.23, restitution=0.97, friction=0.09)
DRAG = "gidaspow"
BANDWIDTH = 3 * DIAMETER
#: the fluid column below the bed's floor (>= 3 bandwidths: clear air at the inlet)
BELOW = 0.025
#: the tutorial's lattice: spacing and the first centre's height
SPACING, FIRST = 3e-3, 1.5e-3
HEIGHT = 0.45
#: the beds the fluid can start on; the packed one's sideways nudges (diameters) and how
#: long it settles after its fall (s)
STARTS = ("lattice", "packed")
NUDGE, SETTLE = 0.05, 0.2
# DPMFoam's cost in this scene is measured beside this one by
# docs/benchmarks/goldschmidt_vs_dpmfoam.py (never a dependency)


class Level(typing.NamedTuple):
    lattice: tuple[int, int, int]  # beads along x, y, z
    width: float  # m, the column's extent in y (x is 15 mm)
    cells: tuple[int, int, int]  # boxes along x, y, z of the bed's column (above z = 0)
    duration: float  # s
    dt: float  # s, fluid step
    judged: bool


_LEVELS = {
    "quick": Level((5, 10, 20), 0.03, (2, 6, 90), 0.1, 5e-4, False),
    "full": Level((5, 50, 99), 0.15, (2, 30, 90), 1.0, 5e-4, True),
}


def tutorial_positions(lattice: tuple[int, int, int] = (5, 50, 99)) -> np.ndarray:
    """The tutorial's initial positions (its ``kinematicCloudPositions``: a 3 mm lattice
    centred in x and y, from z = 1.5 mm), or a slice of ``lattice`` beads of it."""
    nx, ny, nz = lattice
    axes = [(np.arange(nx) - (nx - 1) / 2) * SPACING,
            (np.arange(ny) - (ny - 1) / 2) * SPACING,
            FIRST + np.arange(nz) * SPACING]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def bench_goldschmidt(comm: MPI.Comm, level: str = "quick", out: Path | None = None,
                      duration: float | None = None, start: str = "lattice") -> CaseResult:
    """Core-seconds per simulated second and the mean pressure drop of the DPMFoam
    tutorial's bed; ``duration``: simulated seconds, if not the level's (a shorter run
    measures the cost; its pressure drop is then not judged); ``start``: the bed the fluid
    starts on (:data:`STARTS`)."""
    if start not in STARTS:
        raise InputError(f"goldschmidt: the start must be one of {STARTS}, got {start!r}")
    spec = _LEVELS[level]
    if duration is not None:
        spec = spec._replace(duration=float(duration),
                             judged=spec.judged and duration >= spec.duration)
    half = np.array([0.0075, spec.width / 2, 0.0])
    lower, upper = -half, half + [0.0, 0.0, HEIGHT]
    x = tutorial_positions(spec.lattice)
    if start == "packed":
        x[:, :2] += np.random.default_rng(3).uniform(-NUDGE, NUDGE, (len(x), 2)) * DIAMETER
    particles = Particles.create(x, DIAMETER / 2, PARTICLE_DENSITY)
    dem = DEM(particles, [PARTICLE, WALL], walls=box_walls(lower, upper, material=1),
              gravity=(0.0, 0.0, -GRAVITY), fluid_density=FLUID_DENSITY)
    if start == "packed":
        fall = math.sqrt(2 * float(x[:, 2].max()) / GRAVITY)
        dem.run(round((fall + SETTLE) / dem.dt))
        particles.v[...] = particles.omega[...] = 0.0  # at rest, as a peer injects them
        write_csv(comm, out, "goldschmidt_start.csv", particles.x, "x,y,z")
    nx, ny, nz = spec.cells
    below = round(BELOW / (HEIGHT / nz))
    domain = meshing.box(comm, lower - [0.0, 0.0, below * HEIGHT / nz], upper,
                         n=(nx, ny, nz + below))
    fields = PhaseFields(domain.mesh, DIAMETER, bandwidth=BANDWIDTH, model="B")
    inlet = Velocity("bottom", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                       np.full(x.shape[1], INLET)]),
                     time_dependent=False)
    bcs = [inlet, Outflow("top"), Slip("left"), Slip("right"), NoSlip("front"),
           NoSlip("back")]
    solver = ProjectionSolver(domain, bcs, density=FLUID_DENSITY,
                              viscosity=FLUID_DENSITY * KINEMATIC_VISCOSITY, dt=spec.dt,
                              elements="P1/P1", volume_averaging=fields.volume_averaging,
                              petsc_options_prefix="fdc_gold_")
    step = UnresolvedStep(solver, dem, fields, drag=DRAG)
    ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags)
    area = (upper[0] - lower[0]) * (upper[1] - lower[1])
    p_in = dolfinx.fem.form(solver.p * ds(domain.facet_tag("bottom")))
    volume = math.pi * DIAMETER**3 / 6
    weight = len(x) * (PARTICLE_DENSITY - FLUID_DENSITY) * volume * GRAVITY / area
    steps = round(spec.duration / spec.dt)
    history = []
    dem_steps = dem.step_count
    comm.barrier()
    began = time.perf_counter()
    for _ in range(steps):
        step.step()
        dp = comm.allreduce(dolfinx.fem.assemble_scalar(p_in), op=MPI.SUM) / area
        z = particles.x[:, 2]
        history.append((solver.t, dp, float(np.mean(z)), float(np.quantile(z, 0.99))))
    comm.barrier()
    wall = time.perf_counter() - began
    dem_steps = dem.step_count - dem_steps
    history = np.array(history)
    late = history[history[:, 0] > spec.duration / 2]
    judged = {"tolerance": 0.05} if spec.judged else {"mode": "info"}
    core_s = wall * cores(comm, dem) / spec.duration
    metrics = {
        "core_s_per_simulated_s": Metric(core_s, mode="info", unit="s/s"),
        "pressure_drop": Metric(float(late[:, 1].mean()), weight, unit="Pa", **judged),
        "pressure_drop_std": Metric(float(late[:, 1].std()), mode="info", unit="Pa"),
        "mean_height": Metric(float(late[:, 2].mean()), mode="info", unit="m"),
        "particle_steps_per_s": Metric(len(x) * dem_steps / step.times.dem, mode="info"),
    }
    for part, share in step.times.shares().items():
        metrics[f"share_{part}"] = Metric(share, mode="info")
    write_csv(comm, out, "goldschmidt.csv", history, "t,dp,mean_z,z99")
    notes = {"particles": len(x), "start": start, "duration": spec.duration, "fluid_steps": steps,
             "dem_steps": dem_steps, "dem_dt": dem.dt, "ranks": comm.size,
             "cells": domain.mesh.topology.index_map(3).size_global,
             "weight_Pa": weight, "extremes": fields.extremes._asdict()}
    return CaseResult(metrics, solver.num_dofs, notes)
