# SPDX-License-Identifier: MIT
"""``fdcoupling bench fluidized-bed``: Lethe's liquid-solid fluidised bed, its cost per
simulated second and its bed fluid fraction against Richardson & Zaki (1954).

Lethe's scene (after Ferreira et al. 2023, Powder Technol. 426:118652): 72 400 alumina
spheres (:mod:`fdcoupling.verify.beds`; rolling friction 0.2, restitution 0.2 on the
walls) in water entering at 0.157033 m/s, slip walls, model A, Rong drag, Saffman lift, no
d eps/dt; Lethe documents about 392 core-hours for 20 s. The column is Lethe's: a
cylinder of D = 0.1 m and 1.0 m above the inlet, its wall a slip wall for the liquid
(Nitsche's method, :mod:`fdcoupling.fluid.boundary`) and a cylinder wall for the DEM;
tetrahedra of 8.9 mm (2.9 diameters), P1/P1, diffusion coarse graining of b = 3 d, fluid
step 5 ms, DEM step 0.2 Rayleigh times. The bed is settled by the DEM alone on a
distributor plate 28 mm above the inlet (from a loose lattice, 0.3 s); the coupled run
starts from it and is timed on its own.

Measured: core-seconds per simulated second, the share of each part of the coupled step,
particle-steps per second of the DEM, and the bed's fluid fraction (from the pressure
slope, from the spheres' volume in the band and from the particles' mean, all judged:
:class:`~fdcoupling.verify.beds.BedMonitor`) averaged over the last 30 % of the
run, against Richardson-Zaki at the superficial velocity that crosses
the outlet, n = 2.39 (Re_t > 500), U_t of the Rong balance at eps = 1. The quick level is a
narrower column (11.3 d) of 2 000 spheres for 0.6 s (not yet steady: its fraction is
reported, not judged).
"""

from __future__ import annotations

import time
import typing
from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import Material, Models, Particles
from fdcoupling.dem.engine import DEFAULT_ENGINE, make_dem
from fdcoupling.dem.walls import Cylinder, Plane, Walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.verify.beds import (
    DIAMETER,
    EXPONENT,
    FLUID_DENSITY,
    KINEMATIC_VISCOSITY,
    MATERIAL,
    PARTICLE_DENSITY,
    BedMonitor,
    closure_fluid_fraction,
    lattice_bed,
    settle,
    terminal_velocity,
)
from fdcoupling.verify.report import CaseResult, Metric, cores, write_csv

__all__ = ["bench_fluidized_bed"]

DRAG = "rong"
FORCES = ("pressure-gradient", "saffman-mei")
INLET = 0.157033
#: Lethe's particles roll against a resistance of 0.2; the walls restitute 0.2
PARTICLE = MATERIAL._replace(rolling_friction=0.2)
WALL = Material(young=1e7, poisson=0.3, restitution=0.2, friction=0.1, rolling_friction=0.2)
BANDWIDTH = 3 * DIAMETER
#: the distributor plate, three bandwidths above the inlet: the coarse-grained solid does
#: not reach the inlet, whose velocity is then the superficial one (with the bed's smoothed
#: fraction eps < 1 there, the inlet would let in eps U)
PLATE = 3 * BANDWIDTH
#: the DEM's Verlet skin: a radius (the DEM's default, a tenth of it, rebuilt the list every
#: 8 steps in this bed, 35 % of the DEM's time)
SKIN = DIAMETER / 2
#: Lethe: about 392 core-hours for 20 s of this bed
LETHE_CORE_S_PER_S = 392 * 3600 / 20
#: the first part of the run that is not averaged (the bed expands)
TRANSIENT = 0.7


class Level(typing.NamedTuple):
    particles: int
    diameter: float  # m, the column's
    height: float  # m
    h: float  # m, the cells' size
    duration: float  # s of coupled run
    dt: float  # s, fluid step
    judged: bool  # the fraction against Richardson-Zaki (steady enough)


_LEVELS = {
    # the quick column has the cross-section of a square of 10 d
    "quick": Level(2000, 0.0349, 0.2, 7.7e-3, 0.6, 0.005, False),
    "full": Level(72400, 0.1, 1.0, 8.86e-3, 5.0, 0.005, True),
}


def _walls(level: Level) -> Walls:
    """The DEM's column: the cylinder, the distributor plate and a lid."""
    return Walls(planes=[Plane((0.0, 0.0, PLATE), (0.0, 0.0, 1.0), material=1, name="plate"),
                         Plane((0.0, 0.0, level.height), (0.0, 0.0, -1.0), material=1,
                               name="lid")],
                 cylinders=[Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), level.diameter / 2,
                                     material=1, name="column")])


def _bed(level: Level, duration: float = 0.3):
    """The settled bed: a loose lattice over the column (solid fraction 0.39), nudged at
    random, settled by the DEM alone on the plate."""
    x = lattice_bed(level.particles, level.diameter, PLATE, circular=True)
    return settle(x, _walls(level), duration, materials=(PARTICLE, WALL), skin=SKIN,
                  models=Models(rolling=True))


def bench_fluidized_bed(comm: MPI.Comm, level: str = "quick", out: Path | None = None,
                        duration: float | None = None,
                        engine: str = DEFAULT_ENGINE) -> CaseResult:
    """Core-seconds per simulated second and the bed fluid fraction of Lethe's bed;
    ``duration``: simulated seconds of the coupled run, if not the level's (a shorter run
    measures the cost; its fluid fraction is then not judged); ``engine``: the DEM engine
    of the coupled run (the bed is settled by the built-in one)."""
    spec = _LEVELS[level]
    if duration is not None:
        spec = spec._replace(duration=float(duration),
                             judged=spec.judged and duration >= spec.duration)
    start = time.perf_counter()
    dem = _bed(spec)
    settle_wall = time.perf_counter() - start
    if engine != "builtin":
        bed = dem.particles
        dem = make_dem(comm, engine, Particles.create(
            bed.x, bed.radius, bed.density, velocities=bed.v, omega=bed.omega,
            material=bed.material), dem.materials, walls=dem.walls, gravity=dem.gravity,
            models=dem.models, dt=dem.dt, skin=dem.skin, fluid_density=dem.fluid_density)
    settled = float(np.quantile(dem.particles.x[:, 2], 0.99)) + DIAMETER / 2 - PLATE
    domain = meshing.tube(comm, spec.diameter / 2, spec.height, spec.h)
    fields = PhaseFields(domain.mesh, DIAMETER, bandwidth=BANDWIDTH, fraction_rate=False)
    inlet = Velocity("inlet", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                      np.full(x.shape[1], INLET)]),
                     time_dependent=False)
    bcs = [inlet, Outflow("outlet"), Slip("wall")]
    solver = ProjectionSolver(domain, bcs, density=FLUID_DENSITY,
                              viscosity=FLUID_DENSITY * KINEMATIC_VISCOSITY, dt=spec.dt,
                              elements="P1/P1", volume_averaging=fields.volume_averaging,
                              petsc_options_prefix="fdc_fb_")
    step = UnresolvedStep(solver, dem, fields, drag=DRAG, forces=FORCES)
    monitor = BedMonitor(domain, solver, fields, PLATE, outlet="outlet")
    steps = round(spec.duration / spec.dt)
    samples, history = [], []
    dem_steps = dem.step_count
    comm.barrier()
    start = time.perf_counter()
    for k in range(steps):
        step.step()
        sample = monitor.sample(dem.particles.x, step.fluid_fraction)
        history.append((solver.t, *sample))
        if k >= TRANSIENT * steps:
            samples.append(sample)
    comm.barrier()
    wall = time.perf_counter() - start
    dem_steps = dem.step_count - dem_steps
    q, eps_particles, eps_pressure, height, eps_band = np.mean(samples, axis=0)
    u_t = terminal_velocity(DRAG)
    reference = (q / u_t) ** (1.0 / EXPONENT)
    judged = {"tolerance": 0.05} if spec.judged else {"mode": "info"}
    core_s = wall * cores(comm, dem) / spec.duration
    metrics = {
        "core_s_per_simulated_s": Metric(core_s, mode="info", unit="s/s"),
        "lethe_ratio": Metric(core_s / LETHE_CORE_S_PER_S, mode="info"),
        "fluid_fraction": Metric(eps_pressure, reference, **judged),
        "fluid_fraction_band": Metric(eps_band, reference, **judged),
        # (the particles' mean leans to the denser places of a bed that is not uniform)
        "fluid_fraction_particles": Metric(eps_particles, reference, **judged),
        # the closure's own homogeneous bed, against Richardson-Zaki
        "fluid_fraction_closure": Metric(closure_fluid_fraction(DRAG, q), reference,
                                         mode="info"),
        "superficial_velocity": Metric(q, INLET, mode="info", unit="m/s"),
        "bed_height": Metric(height, mode="info", unit="m"),
        "settled_height": Metric(settled, mode="info", unit="m"),
        "particle_steps_per_s": Metric(len(dem.particles) * dem_steps / step.times.dem,
                                       mode="info"),
        "settle_wall_s": Metric(settle_wall, mode="info", unit="s"),
    }
    for part, share in step.times.shares().items():
        metrics[f"share_{part}"] = Metric(share, mode="info")
    write_csv(comm, out, "fluidized_bed.csv", history,
              "t,U,eps_particles,eps_pressure,height,eps_band")
    notes = {"particles": len(dem.particles), "duration": spec.duration, "U_t": u_t,
             "n": EXPONENT, "ranks": comm.size, "dem_threads": dem.threads,
             "cells": domain.mesh.topology.index_map(3).size_global,
             "dem_dt": dem.dt, "fluid_steps": steps, "dem_steps": dem_steps,
             "density_ratio": PARTICLE_DENSITY / FLUID_DENSITY, "engine": engine}
    return CaseResult(metrics, solver.num_dofs, notes)
