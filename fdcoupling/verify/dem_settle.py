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

from fdcoupling.dem.materials import Material
from fdcoupling.dem.packing import random_in_box
from fdcoupling.dem.particles import Particles
from fdcoupling.dem.system import DEM
from fdcoupling.dem.walls import box_walls
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["bench_dem_settle", "settle_scene"]

LOWER, UPPER = (-0.05, -0.05, 0.0), (0.05, 0.05, 0.2)
RADIUS, DENSITY = 2.5e-3, 2500.0
MATERIAL = Material(young=5e6, poisson=0.45, restitution=0.5, friction=0.5)


def settle_scene(n: int = 5000, seed: int = 1) -> DEM:
    """The benchmark scene with ``n`` particles."""
    x = random_in_box(n, RADIUS, LOWER, UPPER, seed=seed)
    particles = Particles.create(x, RADIUS, DENSITY)
    return DEM(particles, [MATERIAL], walls=box_walls(LOWER, UPPER), dt=1e-5, skin=1e-3)


def bench_dem_settle(comm=None, level: str = "full", out: Path | None = None, *,
                     n: int | None = None, steps: int | None = None):
    """Particle-steps per second on one core, contacts and mean height at the end."""
    n = n or (5000 if level == "full" else 1000)
    steps = steps or (20000 if level == "full" else 2000)
    dem = settle_scene(n)
    dem.run(10)  # compile the kernels outside the timing
    start = time.perf_counter()
    dem.run(steps - 10)
    wall = time.perf_counter() - start
    rate = n * (steps - 10) / wall
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        np.savetxt(Path(out) / "dem_settle_final.csv", dem.particles.x, delimiter=",",
                   header="x,y,z", comments="")
    metrics = {
        "particle_steps_per_s": Metric(rate, mode="info"),
        "wall_s": Metric(wall, mode="info", unit="s"),
        "contacts": Metric(dem.contacts, mode="info"),
        "mean_height": Metric(float(dem.particles.x[:, 2].mean()), mode="info", unit="m"),
        "list_builds": Metric(dem.stats.builds, mode="info"),
        "list_lifetime_steps": Metric(dem.stats.mean_lifetime, mode="info"),
    }
    return CaseResult(metrics, 0, {"particles": n, "steps": steps})
