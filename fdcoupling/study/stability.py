# SPDX-License-Identifier: MIT
"""Where the coupled method stops being stable: a map over density ratio, Reynolds number,
time step, resolution, contact with a wall or another particle, and DEM stiffness (the
resolved rows, here), over the unresolved knobs
(:mod:`fdcoupling.study.stability_unresolved`) and the hybrid ones
(:mod:`fdcoupling.study.stability_hybrid`).

Every cell is a disk settling (or rising) in the closed channel of ``density-ratio``
(W = 4 d) run through the scene runner, and is classified:

- ``refused``: the runner refused the scene up front (the reason is kept);
- ``unstable``: the run stopped (NaN, blow-up) or the velocity oscillates step to step by
  more than 20 % of its mean over the last half of the run (of a tenth of the run's
  fastest speed, for a particle that came to rest);
- ``inaccurate``: stable, but the terminal velocity is off Faxén's confined Stokes value
  by more than 5 % (only where that reference holds, Re < 1);
- ``accurate``: stable and within 5 %; ``stable`` where there is no reference (Re > 1,
  contact cases).

The Reynolds number of a row is measured (mean speed over the second half of the run)
when the run finished, else Faxén's Stokes estimate.
"""

from __future__ import annotations

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.errors import InputError
from fdcoupling.study.verdicts import attempt

__all__ = ["COLUMNS", "classify", "map_cells", "run_map"]

COLUMNS = ("mode", "sweep", "ratio", "galileo", "reynolds", "dt_over_tau", "cfl", "d_over_h",
           "gap_over_d", "young", "fluid", "method", "bandwidth", "fraction_rate", "size_ratio",
           "fluid_fraction", "intruder", "far_h", "verdict", "error", "dofs", "wall_s",
           "detail")


def map_cells(quick: bool) -> list[dict]:
    """The cells of the map (each a dict of its knobs)."""
    base = {"mode": "resolved", "ratio": 2.0, "galileo": 1.0, "dt_over_tau": None,
            "cfl": 0.5, "d_over_h": 6.0, "gap_over_d": None, "young": 1e5}
    cells = []

    def add(sweep, **knobs):
        cells.append({"sweep": sweep, **base, **knobs})

    if quick:
        # at the resolution floor: the same verdict as at d/h = 6 (error 0.09 % and 0.15 %
        # on 2026-12-16) in half the time
        add("density ratio", ratio=0.5, d_over_h=4.0)
        add("time step", dt_over_tau=1.0)
        add("resolution", d_over_h=2.0)
        # stable at d/h = 4 as at 6 (37 s against 86 s on 2026-12-16); two disks side by
        # side need more than 4 cells across each (refused there)
        add("wall contact", gap_over_d=0.02, ratio=1.5, d_over_h=4.0)
        add("particle contact", gap_over_d=0.02, ratio=1.5, galileo=50.0)
        return cells
    for r in (0.1, 0.5, 1.0, 1.1, 1.5, 2.0, 10.0, 100.0, 1000.0):
        add("density ratio", ratio=r)
    for ga in (0.1, 10.0, 50.0, 150.0, 300.0):
        add("Reynolds number", galileo=ga, ratio=1.5)
    for f in (0.25, 1.0, 2.0):
        add("time step", dt_over_tau=f)
    for cfl in (0.1, 1.0, 2.0):
        add("CFL", cfl=cfl, galileo=50.0, ratio=1.5)
    for n in (1.0, 2.0, 4.0, 8.0, 16.0):
        add("resolution", d_over_h=n)
    add("wall contact", gap_over_d=0.02, ratio=1.5)
    add("wall contact", gap_over_d=0.02, ratio=1.5, galileo=50.0)
    add("particle contact", gap_over_d=0.02, ratio=1.5)
    add("particle contact", gap_over_d=0.02, ratio=1.5, galileo=50.0)
    for young in (1e3, 1e5, 1e7):
        add("DEM stiffness", young=young, ratio=1.5, galileo=50.0, gap_over_d=0.5)
    return cells


def classify(track: np.ndarray, reference: float | None, reynolds: float) -> tuple[str, float]:
    """Verdict and error of a finished run from its vertical velocity history."""
    vy = track[:, 4]
    half = vy[len(vy) // 2:]
    if not np.all(np.isfinite(vy)):
        return "unstable", float("nan")
    # the velocity scale: the mean of the second half, or a tenth of the fastest speed of
    # the run for a particle that has come to rest (on the floor)
    scale = max(abs(float(np.mean(half))), 0.1 * float(np.abs(vy).max()))
    if scale > 0 and np.max(np.abs(np.diff(half)), initial=0.0) > 0.2 * scale:
        return "unstable", float("nan")
    if reference is None or reynolds > 1.0:
        return "stable", float("nan")
    if reference == 0.0:
        err = float(np.abs(vy).max())
        return ("accurate" if err < 1e-8 else "inaccurate"), err
    err = abs(float(vy[-1]) / reference - 1.0)
    return ("accurate" if err <= 0.05 else "inaccurate"), err


def _run(comm: MPI.Comm, cell: dict) -> dict:
    from fdcoupling.verify.settling_disk import WIDTH, D, G, faxen_velocity, settling_disk_run

    r, ga = cell["ratio"], cell["galileo"]
    delta = abs(r - 1.0) if r != 1.0 else 1.0
    nu = np.sqrt(delta * G * D**3) / ga
    per_unit = abs(faxen_velocity(2.0, nu))
    reference = faxen_velocity(r, nu) if r != 1.0 else 0.0
    reynolds = abs(reference) * D / nu if r != 1.0 else 0.0
    tau = r * D**2 / (18 * nu)
    if ga <= 1.0:  # viscous: the relaxation of the disk and of the confined flow
        t_end = max(6.0 * max(r, 1.0) * per_unit / G, WIDTH**2 / nu)
    else:  # inertial: a fall of about 10 d at the speed sqrt(|r - 1| g d)
        t_end = 10.0 * D / np.sqrt(delta * G * D)
    numerics = {"cfl": cell["cfl"]}
    dt = None
    if cell["dt_over_tau"] is not None:
        dt = cell["dt_over_tau"] * tau
    height = 20.0
    partner = None
    if cell["sweep"] == "wall contact":  # released next to the left wall
        x0, y0 = D / 2 + cell["gap_over_d"] * D, 0.5 * height
    elif cell["sweep"] == "particle contact":  # two disks side by side across the axis
        x0, y0 = WIDTH / 2 - (1 + cell["gap_over_d"]) * D / 2, 0.5 * height
        partner = (WIDTH / 2 + (1 + cell["gap_over_d"]) * D / 2, y0)
    elif cell["sweep"] == "DEM stiffness":  # released just above the floor: it bounces
        x0, y0 = WIDTH / 2, D / 2 + cell["gap_over_d"] * D
    else:
        x0, y0 = WIDTH / 2, (0.8 if r >= 1.0 else 0.2) * height
    result = {**cell, "reynolds": reynolds, "verdict": "", "error": float("nan"), "detail": ""}
    run = attempt(result, lambda: settling_disk_run(
        comm, ratio=r, nu=nu, height=height, d_over_h=cell["d_over_h"], t_end=t_end,
        x0=x0, y0=y0, dt=dt, partner=partner,
        far_h=None if cell["sweep"] in ("wall contact", "particle contact") else max(
            4.0 / cell["d_over_h"], 1.0 / cell["d_over_h"]),
        numerics=numerics, young=cell["young"]))
    if run is None:
        return result
    track, summary = run
    contact = cell["sweep"] in ("wall contact", "particle contact", "DEM stiffness")
    verdict, error = classify(track, None if contact else reference, reynolds)
    vy = track[len(track) // 2:, 4]
    if np.all(np.isfinite(vy)):  # measured over the second half of the run
        result["reynolds"] = float(abs(np.mean(vy)) * D / nu)
    result.update(verdict=verdict, error=error,
                  detail=f"{summary['steps']} steps, dt {summary['dt']:.3g} s")
    return result


def run_map(comm: MPI.Comm, quick: bool, progress=None,
            sweeps: list[str] | None = None) -> list[dict]:
    """Every cell of the map (of the named ``sweeps`` only, if given), resolved, unresolved
    (:mod:`fdcoupling.study.stability_unresolved`) then hybrid
    (:mod:`fdcoupling.study.stability_hybrid`), run one after the other.

    Raises:
        InputError: a sweep name the map does not have.
    """
    from fdcoupling.study import stability_hybrid, stability_unresolved

    runs = [(_run, cell) for cell in map_cells(quick)]
    runs += [(module.run_cell, cell) for module in (stability_unresolved, stability_hybrid)
             for cell in module.map_cells(quick)]
    if sweeps is not None:
        known = list(dict.fromkeys(cell["sweep"] for _, cell in runs))
        unknown = [name for name in sweeps if name not in known]
        if unknown:
            raise InputError(f"study stability: no sweep {unknown[0]!r}; the "
                             f"{'quick ' if quick else ''}map has: {', '.join(known)}")
        runs = [(run, cell) for run, cell in runs if cell["sweep"] in sweeps]
    rows = []
    for i, (run, cell) in enumerate(runs):
        rows.append(run(comm, cell))
        if progress is not None:
            progress(i, rows[-1])
    return rows
