# SPDX-License-Identifier: MIT
"""The stability map's hybrid rows: a resolved sphere in a uniformly fluidised bed of
unresolved spheres (the scene of ``hybrid-buoyancy``,
:func:`fdcoupling.verify.hybrid_buoyancy.run_sphere`), over the size ratio D / d, the
bed's density ratio rho_p / rho, its fluid fraction, the sphere's density against the
bed's bulk density, and (the trade-off rows) the mesh around the sphere against the bed's
cells, with each run's cost.

Held sphere: the force it feels, averaged over the second half of the run, must lie
between rho_bulk g V (rho_bulk = eps rho + (1 - eps) rho_p: beads that make way) and the
porous-medium value (beads that stay put;
:func:`~fdcoupling.verify.hybrid_buoyancy.porous_bound`); its departure from rho_bulk g V
is the error. Free sphere (``intruder`` = rho_s / rho_bulk): lighter than the bed it must
rise, heavier sink (its mean velocity over the second half). A cell is

- ``refused``: refused up front (a bed sphere neither resolved nor unresolved on the mesh);
- ``unstable``: stopped (NaN, blow-up), or the held force (the free sphere's velocity)
  jumps step to step by more than 20 % of its mean over the second half;
- ``inaccurate``: stable, but the held force is outside that bracket, the free sphere
  moves the wrong way, or the fluid fraction had to be bounded;
- ``stable``: stable and inside the bracket (held: no sharper reference), ``accurate``:
  stable and moving the right way (free).

The bed of 1 mm glass beads (2500 kg/m^3) in a 0.05 Pa s liquid at eps 0.6 around an 8 mm
sphere at 5 cells per diameter, 4 mm cells far from it, unless the cell changes one of
them; a column 3 D wide and a bed 2.5 D tall (the quick level of ``hybrid-buoyancy``),
0.04 s (about 30 coupling intervals of half the beads' relaxation time).
"""

from __future__ import annotations

import time

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.study.verdicts import attempt
from fdcoupling.verify import hybrid_buoyancy as hb

__all__ = ["map_cells", "run_cell"]

#: the map's runs: the quick level of hybrid-buoyancy, longer
LEVEL = hb.LEVELS["quick"]._replace(duration=0.04)
#: a fluid fraction this far above one counts as bounded (the diffusion solves leave up
#: to 1.4e-3 above one with 4 mm cells, 6.2e-3 with 6 mm: measured, 2026-12-17)
OVERSHOOT = 1e-2


def map_cells(quick: bool) -> list[dict]:
    """The hybrid cells of the map (each a dict of its knobs)."""
    base = {"mode": "hybrid", "size_ratio": hb.D_LARGE / hb.D_SMALL,
            "ratio": hb.RHO_SMALL / hb.RHO, "fluid_fraction": 0.6, "intruder": None,
            "d_over_h": LEVEL.d_over_h, "far_h": LEVEL.far_h}
    cells = []

    def add(sweep, **knobs):
        cells.append({"sweep": sweep, **base, **knobs})

    if quick:
        # beads of 0.4 D: 2.8 of the smallest cells, neither resolved nor unresolved
        # (refused before the run)
        add("hybrid: size ratio", size_ratio=2.5)
        return cells
    for ratio in (2.5, 4.0, 8.0):
        add("hybrid: size ratio", size_ratio=ratio)
    for ratio in (1.5, 2.5, 4.0):
        add("hybrid: bed density ratio", ratio=ratio)
    for eps in (0.5, 0.6, 0.8):  # 0.5: the densest simple cubic lattice is 0.48
        add("hybrid: bed fluid fraction", fluid_fraction=eps)
    for intruder in (0.7, 0.9, 1.1, 1.5, 3.0):
        add("hybrid: intruder density", intruder=intruder)
    for d_over_h in (4.0, 6.0, 8.0):
        add("hybrid: trade-off", d_over_h=d_over_h)
    for far_h in (3e-3, 6e-3):
        add("hybrid: trade-off", far_h=far_h)
    return cells


def run_cell(comm: MPI.Comm, cell: dict) -> dict:
    """One hybrid cell of the map: its verdict, error (the held force's relative departure
    from rho_bulk g V), the beads' Reynolds number at their fluidising slip and details,
    with the run's cost (dofs, wall seconds)."""
    eps = cell["fluid_fraction"]
    small = hb.D_LARGE / cell["size_ratio"]
    small_density = cell["ratio"] * hb.RHO
    bulk = hb.bulk_density(eps, small_density)
    density = None if cell["intruder"] is None else cell["intruder"] * bulk
    level = LEVEL._replace(d_over_h=cell["d_over_h"], far_h=cell["far_h"])
    superficial = hb.fluidisation_velocity(eps, small, small_density)
    result = {**cell, "reynolds": hb.RHO * superficial * small / (eps * hb.MU),
              "verdict": "", "error": float("nan"), "detail": "", "dofs": 0,
              "wall_s": float("nan")}
    start = time.perf_counter()
    run = attempt(result, lambda: hb.run_sphere(comm, eps, level, density=density, small=small,
                                                small_density=small_density))
    if run is None:
        return result
    wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
    hist = run["history"]
    low, high = run["fraction_extremes"]
    result.update(dofs=run["dofs"], wall_s=wall)
    detail = f"{len(hist)} steps, {run['particles']} beads, eps {low:.3f} ... {high:.4f}"
    if density is None:  # held: the force (fluid, contacts, the hydrostatic rho g V)
        series = hist[:, 1] + hist[:, 2] + hb.RHO * hb.GRAVITY * run["volume"]
    else:  # free: its velocity
        series = hist[:, 4]
    half = series[len(series) // 2:]
    scale = max(abs(float(np.mean(half))), 0.1 * float(np.abs(series).max()))
    if not np.all(np.isfinite(series)) or (
            np.max(np.abs(np.diff(half)), initial=0.0) > 0.2 * scale):
        result.update(verdict="unstable", detail=detail)
        return result
    if density is None:
        force = float(np.mean(half)) / (hb.GRAVITY * run["volume"])  # over g V: kg/m^3
        result["error"] = abs(force / bulk - 1.0)
        detail += f", F / (rho_bulk g V) {force / bulk:.4f}"
        right = bulk <= force <= hb.porous_bound(eps, small, small_density)
    else:
        velocity = float(np.mean(half))
        detail += f", velocity {1e3 * velocity:+.3g} mm/s"
        right = (velocity > 0) == (density < bulk)
    if low < run["min_fluid_fraction"] or high > 1.0 + OVERSHOOT:
        result.update(verdict="inaccurate", detail=f"{detail}: the fluid fraction was bounded")
    else:
        held = "stable" if density is None else "accurate"
        result.update(verdict=held if right else "inaccurate", detail=detail)
    return result
