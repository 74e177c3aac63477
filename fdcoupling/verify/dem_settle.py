# SPDX-License-Identifier: MIT
"""``fdcoupling bench dem-settle``: 5000 spheres settling in a box, the DEM's speed.

The scene is the one LIGGGHTS runs in docs/performance.md (``benchmarks/liggghts``):
box [-0.05, 0.05]^2 x [0, 0.2] m, six walls, 5000 spheres r = 2.5 mm, rho = 2500 kg/m^3,
random without overlap (seed 1), at rest, g = 9.81 m/s^2, Y = 5e6 Pa, nu = 0.45, e = 0.5,
mu = 0.5, Hertz with tangential history, dt = 1e-5 s, 20 000 steps, skin 1 mm.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from fdcoupling.dem.engine import DEFAULT_ENGINE, make_dem
from fdcoupling.dem.materials import Material
from fdcoupling.dem.packing import random_in_box
from fdcoupling.dem.particles import Particles
from fdcoupling.dem.walls import box_walls
from fdcoupling.errors import InputError
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["bench_dem_settle", "box", "settle_scene"]

LOWER, UPPER = (-0.05, -0.05, 0.0), (0.05, 0.05, 0.2)
RADIUS, DENSITY = 2.5e-3, 2500.0
MATERIAL = Material(young=5e6, poisson=0.45, restitution=0.5, friction=0.5)


def settle_scene(n: int = 5000, seed: int = 1, threads: int | None = None, *,
                 engine: str = DEFAULT_ENGINE, comm=None):
    """The benchmark scene with ``n`` particles on ``engine`` (LAMMPS on ``comm``); more
    than 5000 fill a box that much wider (:func:`box`), so that the bed settles as the
    5000 do."""
    lower, upper = box(n)
    x = random_in_box(n, RADIUS, lower, upper, seed=seed)
    particles = Particles.create(x, RADIUS, DENSITY)
    return make_dem(comm, engine, particles, [MATERIAL], walls=box_walls(lower, upper),
                    dt=1e-5, skin=1e-3, threads=threads)


def box(n: int = 5000) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The box of ``n`` particles: the 5000-particle box widened in x and y by
    sqrt(n / 5000) (the same height and packing fraction)."""
    scale = max(1.0, n / 5000) ** 0.5
    return ((LOWER[0] * scale, LOWER[1] * scale, LOWER[2]),
            (UPPER[0] * scale, UPPER[1] * scale, UPPER[2]))


def bench_dem_settle(comm=None, level: str = "full", out: Path | None = None, *,
                     particles: int | None = None, steps: int | None = None,
                     threads: int | None = None, engine: str = DEFAULT_ENGINE):
    """Particle-steps per second on the DEM's threads (built-in engine) or ranks (LAMMPS),
    contacts and mean height at the end."""
    n = particles or (5000 if level == "full" else 1000)
    steps = steps or (20000 if level == "full" else 2000)
    if engine != "lammps" and comm is not None and comm.size > 1:
        raise InputError("dem-settle: the built-in engine runs every particle on every "
                         "rank; run it on one rank (threads: --threads), or --engine lammps")
    dem = settle_scene(n, threads=threads, engine=engine, comm=comm)
    dem.run(10)  # compile the kernels outside the timing
    start = time.perf_counter()
    dem.run(steps - 10)
    wall = time.perf_counter() - start
    rate = n * (steps - 10) / wall
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        np.savetxt(Path(out) / "dem_settle_final.csv", dem.particles.x, delimiter=",",
                   header="x,y,z", comments="")
    ranks = comm.size if engine == "lammps" and comm is not None else 1
    metrics = {
        "ranks": Metric(ranks, mode="info"),
        "threads": Metric(dem.threads, mode="info"),
        "particle_steps_per_s": Metric(rate, mode="info"),
        "wall_s": Metric(wall, mode="info", unit="s"),
        "contacts": Metric(dem.contacts, mode="info"),
        "mean_height": Metric(float(dem.particles.x[:, 2].mean()), mode="info", unit="m"),
    }
    if engine == "builtin":
        metrics["list_builds"] = Metric(dem.stats.builds, mode="info")
        metrics["list_lifetime_steps"] = Metric(dem.stats.mean_lifetime, mode="info")
    return CaseResult(metrics, 0, {"particles": n, "steps": steps, "threads": dem.threads,
                                   "engine": engine, "ranks": ranks})
