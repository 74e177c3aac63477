# SPDX-License-Identifier: MIT
"""The stability map's unresolved rows: one sphere smaller than the cells sinking through an
upflow, over particle size per cell, coarse-graining method and bandwidth, coupling
interval, d eps/dt on or off, and liquid-like and gas-like density ratios.

The liquid enters at half the closure's terminal velocity U_t (its force balance at
eps = 1), so a correct coupling lets the particle sink at U_t / 2 through the cells (the
fluid fraction around it moving with it): its velocity's departure from -U_t / 2, over
U_t, is the error. A cell is

- ``refused``: refused up front (the reason kept);
- ``unstable``: stopped (NaN, blow-up), or the particle's velocity jumps step to step by
  more than 20 % of U_t over the last half of the run;
- ``inaccurate``: stable, but the particle drifts by more than 5 % of U_t, or the fluid
  fraction had to be bounded (below the fluid's floor, or above one by more than 1e-3): the
  fluid then sees less solid than there is;
- ``accurate``: stable and within 5 %.

Liquid-like: Lethe's sedimentation particle (d = 2 mm, rho = 1115.6 kg/m^3, nu =
1.77e-6 m^2/s) at density ratios 1.08 ... 4; gas-like: d = 0.1 mm in air (1.2 kg/m^3,
1.8e-5 Pa s) at 2000. A column 4 d wide (at least two cells) and 20 d tall, P1/P1, Di
Felice drag, released at its expected velocity 5 d below the top into the uniform upflow
(the column is as tall as its way down needs); the run lasts 4
relaxation times tau = rho_p d^2 / (18 mu), at least 40 and at most 200 fluid steps; the
fluid step is tau / 4 and at most a CFL of 0.5 at U_t, unless the cell sets dt / tau.
"""

from __future__ import annotations

import math

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling.base import SMOOTH_COARSE_GRAININGS
from fdcoupling.coupling.unresolved.drag import terminal_velocity
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.walls import box_walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.study.verdicts import attempt

__all__ = ["map_cells", "run_cell"]

DRAG = "di-felice"
GRAVITY = 9.81
#: the two fluids: diameter (m), fluid density (kg/m^3), dynamic viscosity (Pa s)
FLUIDS = {"liquid": (2e-3, 1115.6, 1115.6 * 1.77e-6), "gas": (1e-4, 1.2, 1.8e-5)}
#: a fluid fraction this far above one counts as bounded (smaller: round-off of the
#: diffusion solves, up to 1.4e-4 with a bandwidth below the cell size)
OVERSHOOT = 1e-3
#: the upflow, x U_t: the particle sinks at the rest of its terminal velocity
INFLOW = 0.5
#: the most fluid steps of a cell (a gas-like particle's tau is many CFL-limited steps)
MAX_STEPS = 200
#: the smooth methods' bandwidth, in particle diameters, unless a cell sets it
BANDWIDTH = 3.0


def map_cells(quick: bool) -> list[dict]:
    """The unresolved cells of the map (each a dict of its knobs)."""
    base = {"mode": "unresolved", "fluid": "liquid", "ratio": 1200.0 / 1115.6,
            "d_over_h": 0.5, "method": "diffusion", "dt_over_tau": None,
            "fraction_rate": True, "bandwidth": BANDWIDTH}
    cells = []

    def add(sweep, **knobs):
        cells.append({"sweep": sweep, **base, **knobs})

    if quick:
        add("unresolved: d/h", d_over_h=2.5)
        add("unresolved: coupling interval", dt_over_tau=4.0)
        add("unresolved: gas-like", fluid="gas", ratio=2000.0)
        return cells
    for per_cell in (0.05, 0.2, 0.5, 1.0, 1.5, 1.9, 2.5):
        add("unresolved: d/h", d_over_h=per_cell)
    for method in ("centroid", "divided-volume", "kernel", "diffusion"):
        for rate in (True, False):
            add("unresolved: method, d eps/dt", method=method, d_over_h=1.0,
                fraction_rate=rate)
    for method in ("kernel", "diffusion"):
        for bandwidth in (1.0, 2.0, 6.0):
            add("unresolved: bandwidth", method=method, d_over_h=1.0, bandwidth=bandwidth)
    for f in (0.25, 1.0, 4.0, 16.0):
        add("unresolved: coupling interval", dt_over_tau=f)
    for ratio in (1.5, 4.0):
        add("unresolved: liquid-like", ratio=ratio)
    for per_cell in (0.2, 1.0):
        add("unresolved: gas-like", fluid="gas", ratio=2000.0, d_over_h=per_cell)
    return cells


def run_cell(comm: MPI.Comm, cell: dict) -> dict:
    """One cell of the map: its verdict, error (drift over U_t) and details."""
    d, rho, mu = FLUIDS[cell["fluid"]]
    rho_p = cell["ratio"] * rho
    u_t = terminal_velocity(DRAG, d, rho_p, rho, mu, GRAVITY)
    tau = rho_p * d**2 / (18.0 * mu)
    h = d / cell["d_over_h"]
    dt = (cell["dt_over_tau"] * tau if cell["dt_over_tau"] is not None
          else min(tau / 4, 0.5 * h / u_t))
    steps = min(max(40, math.ceil(4 * tau / dt)), MAX_STEPS)
    # the liquid enters at INFLOW U_t: the particle sinks at (1 - INFLOW) U_t through the
    # cells, from 5 d below the top, and the column is tall enough for its way down
    inflow, sinking = INFLOW * u_t, (1.0 - INFLOW) * u_t
    width = max(4 * d, 2 * h)
    height = max(20 * d, 2 * sinking * steps * dt + 10 * d)
    n = [max(2, round(width / h)), max(2, round(width / h)), max(3, round(height / h))]
    reynolds = rho * u_t * d / mu
    result = {**cell, "reynolds": reynolds, "dt_over_tau": dt / tau,
              "cfl": u_t * dt * n[2] / height, "verdict": "", "error": float("nan"),
              "detail": ""}

    def simulate():
        domain = meshing.box(comm, (0.0, 0.0, 0.0), (width, width, height), n=n)
        options = ({"bandwidth": cell["bandwidth"] * d}
                   if cell["method"] in SMOOTH_COARSE_GRAININGS else {})
        fields = PhaseFields(domain.mesh, d, coarse_graining=cell["method"],
                             fraction_rate=cell["fraction_rate"], **options)
        inlet = Velocity("bottom", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                           np.full(x.shape[1], inflow)]),
                         time_dependent=False)
        bcs = [inlet, Outflow("top")] + [Slip(b) for b in ("left", "right", "front", "back")]
        solver = ProjectionSolver(domain, bcs, density=rho, viscosity=mu, dt=dt,
                                  elements="P1/P1", volume_averaging=fields.volume_averaging,
                                  max_velocity=100.0 * u_t,
                                  petsc_options_prefix="fdc_stab_u_")
        particles = Particles.create([[width / 2, width / 2, height - 5 * d]], d / 2, rho_p)
        dem = DEM(particles, [Material(1e6)], walls=box_walls((0, 0, 0), (width, width, height)),
                  gravity=(0.0, 0.0, -GRAVITY), fluid_density=rho)
        solver.set_initial(lambda x: np.vstack([np.zeros((2, x.shape[1])),
                                                np.full(x.shape[1], inflow)]))
        particles.v[0, 2] = -sinking
        step = UnresolvedStep(solver, dem, fields, drag=DRAG)
        velocity, low, high = [], 1.0, 1.0
        for _ in range(steps):
            step.step()
            velocity.append(float(particles.v[0, 2]))
            low, high = min(low, fields.extremes.minimum), max(high, fields.extremes.maximum)
            if not np.isfinite(velocity[-1]):
                break
        return velocity, low, high, fields.min_fluid_fraction

    run = attempt(result, simulate)
    if run is None:
        return result
    velocity, low, high, floor = run
    v = np.asarray(velocity)
    half = v[len(v) // 2:]
    detail = f"{len(v)} steps, U_t {u_t:.3g} m/s, eps {low:.3f} ... {high:.3f}"
    if not np.all(np.isfinite(v)) or np.max(np.abs(np.diff(half)), initial=0.0) > 0.2 * u_t:
        result.update(verdict="unstable", detail=detail)
        return result
    error = abs(float(np.mean(v[-max(1, len(v) // 5):])) + sinking) / u_t
    result.update(error=error, detail=detail)
    if low < floor or high > 1.0 + OVERSHOOT:
        result.update(verdict="inaccurate", detail=f"{detail}: the fluid fraction was bounded "
                      f"(to [{floor:g}, 1]): cells too small for the method")
    else:
        result["verdict"] = "accurate" if error <= 0.05 else "inaccurate"
    return result
