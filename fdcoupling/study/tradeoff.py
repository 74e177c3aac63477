# SPDX-License-Identifier: MIT
"""The speed–accuracy trade: one run per combination of the knobs that change the cost,
on cases with an exact or measured answer.

Cases: ``stokes-drag-2d`` (translating cylinder in a cylinder, exact drag),
``stokes-drag-3d`` (sphere with the exact Stokes flow on the box, 6 pi mu R U),
``ten-cate`` E1 (u_max against the experiment), ``settling-disk-2d`` (terminal Re against
Wachs 2009) and, unresolved, ``single-particle-unresolved`` (one sphere smaller than the
cells, its settling velocity against its closure's terminal velocity; knobs: diameters per
cell and coarse-graining method). Knobs: cells per particle diameter on the refined
region, with or without the local refinement (uniform h everywhere), element pair,
indicator (sharp; smoothed with its width), forcing (penalty and its parameter; direct at
nu dt / h^2 = 0.5 with one and three iterations), the coupling step of the moving
particles, and the DEM step (in units of the Rayleigh time; 0: free flight) with the DEM
sub-steps per fluid step it gave. Each run is one CSV row with its cost (dofs, steps, wall
and core seconds, the process's peak memory so far) and its error.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from fdcoupling._dolfinx import MPI

__all__ = ["COLUMNS", "fit_power", "fit_time_step", "matrix", "pareto", "plot", "run_matrix"]

COLUMNS = ("case", "d_over_h", "refined", "elements", "indicator", "width", "forcing",
           "penalty", "iterations", "coarse_graining", "dt", "dem_dt", "dem_substeps",
           "dofs", "steps", "wall_s", "core_s", "peak_rss_mb", "value", "reference",
           "signed_error", "error", "note")

#: the settling disk of the study: Wachs (2009) in a 30 d channel (the full verify level's
#: height and time, coarser meshes); quick: a short fall
_DISK = {"full": (30.0, 14.0), "quick": (8.0, 1.0)}
#: the DEM step of the baseline runs (x the Rayleigh time): the DEM's default
DEM_DT = 0.2
#: the unresolved case: one sphere smaller than the cells settling to its closure's
#: terminal velocity (``verify single-particle-unresolved``: its step and, at the full
#: level, its duration), d_over_h its diameters per cell
UNRESOLVED = "single-particle-unresolved"
#: the quick level's simulated time of the unresolved case (s)
UNRESOLVED_QUICK_DURATION = 0.3


def matrix(quick: bool) -> list[dict]:
    """The runs of the study (the quick one keeps every case and knob type, tiny sizes)."""
    from fdcoupling.verify import single_particle_unresolved

    base = {"refined": True, "elements": "P2/P1", "indicator": "sharp", "width": 0.5,
            "forcing": "penalty", "penalty": 1e4, "iterations": None,
            "coarse_graining": None, "dt": 0.05, "dem_dt": None}
    runs = []

    def add(case, **knobs):
        moving = {"ten-cate": {"dem_dt": DEM_DT},
                  # the disk crosses the channel: its mesh is uniform (as its verify case)
                  "settling-disk-2d": {"dem_dt": DEM_DT, "refined": False},
                  # unresolved: the verify case's sphere, structured mesh, no forcing
                  UNRESOLVED: {"refined": False, "elements": "P1/P1", "indicator": None,
                               "width": None, "forcing": None, "penalty": None,
                               "dt": single_particle_unresolved.DT}}.get(case, {})
        runs.append({"case": case, **base, **moving, **knobs})

    if quick:
        for n in (6, 8):
            add("stokes-drag-2d", d_over_h=n)
        add("stokes-drag-2d", d_over_h=8, refined=False)
        add("stokes-drag-2d", d_over_h=8, elements="P1/P1")
        add("stokes-drag-2d", d_over_h=8, indicator="smoothed", width=1.0)
        add("stokes-drag-2d", d_over_h=8, penalty=1e3)
        # P1/P1: the verify case runs the P2/P1 sphere at d/h = 4 already
        add("stokes-drag-3d", d_over_h=4, dt=0.1, elements="P1/P1")
        for dem_dt in (DEM_DT, 0.0):
            add("settling-disk-2d", d_over_h=5, dt=None, dem_dt=dem_dt)
        add(UNRESOLVED, d_over_h=0.5, coarse_graining="diffusion")
        return runs
    for n in (6, 8, 12, 16, 24, 32):
        add("stokes-drag-2d", d_over_h=n)
    for n in (8, 16, 32):
        add("stokes-drag-2d", d_over_h=n, refined=False)
    for n in (8, 16, 32):
        add("stokes-drag-2d", d_over_h=n, elements="P1/P1")
        for width in (0.5, 1.0):
            add("stokes-drag-2d", d_over_h=n, indicator="smoothed", width=width)
        add("stokes-drag-2d", d_over_h=n, penalty=1e3)
        add("stokes-drag-2d", d_over_h=n, penalty=1e5)
    for n in (8, 16):
        h = 0.5 / n
        for iterations in (1, 3):
            add("stokes-drag-2d", d_over_h=n, forcing="direct", iterations=iterations,
                dt=0.5 * h * h)
    for n in (4, 6, 8, 12):
        add("stokes-drag-3d", d_over_h=n, dt=0.1)
    add("stokes-drag-3d", d_over_h=8, dt=0.1, elements="P1/P1")
    add("stokes-drag-3d", d_over_h=8, dt=0.1, indicator="smoothed", width=1.0)
    for n in (4, 6):
        add("stokes-drag-3d", d_over_h=n, dt=0.1, refined=False)
    for n in (5, 6, 8):
        add("ten-cate", d_over_h=n, dt=0.01, penalty=1e3)
    for dt in (0.005, 0.02):
        add("ten-cate", d_over_h=5, dt=dt, penalty=1e3)
    for dem_dt in (0.05, 0.0):
        add("ten-cate", d_over_h=5, dt=0.01, penalty=1e3, dem_dt=dem_dt)
    for n in (6, 8, 10):
        add("settling-disk-2d", d_over_h=n, dt=None)
    add("settling-disk-2d", d_over_h=8, dt=None, dem_dt=0.0)
    for method in ("diffusion", "kernel", "centroid"):
        for per_cell in (0.1, 0.25, 0.5, 1.0):
            add(UNRESOLVED, d_over_h=per_cell, coarse_graining=method)
    return runs


def _one(comm: MPI.Comm, run: dict, quick: bool) -> dict:
    from fdcoupling.errors import InputError

    try:
        return _measure(comm, run, quick)
    except InputError as err:  # refused: a row that says why, no numbers
        nan = float("nan")
        return {**run, "dem_substeps": nan, "dofs": 0, "steps": 0, "wall_s": nan,
                "core_s": nan, "peak_rss_mb": nan, "value": nan, "reference": nan,
                "signed_error": nan, "error": nan, "note": f"refused: {err}"}


def _settling_disk(comm: MPI.Comm, run: dict, quick: bool):
    """Terminal Re of the Wachs (2009) disk (scene defaults but the knobs)."""
    from fdcoupling.dem import Material
    from fdcoupling.dem.timestep import rayleigh_time
    from fdcoupling.verify import settling_disk as sd

    height, t_end = _DISK["quick" if quick else "full"]
    young = 1e5  # the verify case's disk material
    numerics = {"free_flight": run["dem_dt"] == 0}
    if run["dem_dt"]:
        disk = Material(young, 0.3)
        numerics["dem_dt"] = run["dem_dt"] * rayleigh_time(sd.D / 2, 1.5, disk.shear_modulus,
                                                           disk.poisson)
    if run["dt"] is not None:
        numerics["dt"] = run["dt"]
    for key, name in (("elements", "elements"), ("indicator", "indicator"),
                      ("width", "smoothing_width"), ("forcing", "forcing"),
                      ("penalty", "penalty")):
        numerics[name] = run[key]
    track, summary = sd.settling_disk_run(
        comm, ratio=1.5, nu=sd.NU_WACHS, height=height, d_over_h=run["d_over_h"],
        t_end=t_end, x0=1.0, y0=height - 2.0, numerics=numerics, young=young)
    return (sd.terminal_reynolds(track)[0], sd.RE_WACHS, summary["dofs"], summary["steps"],
            summary["dem"]["steps"], f"dt {summary['dt']:.3g} s (the runner's, CFL 0.5)")


def _measure(comm: MPI.Comm, run: dict, quick: bool = False) -> dict:
    from fdcoupling.verify import single_particle_unresolved, stokes_drag, ten_cate

    forcing = {"indicator": run["indicator"], "width": run["width"]}
    if run["forcing"] == "direct":
        forcing.update(kind="direct", iterations=run["iterations"])
    else:
        forcing["penalty"] = run["penalty"]
    n = run["d_over_h"]
    dem_steps, note = None, ""
    start = time.perf_counter()
    if run["case"] == "stokes-drag-2d":
        u = 1e-2
        value, _, dofs, steps = stokes_drag.stokes_drag_2d_run(
            comm, n, u=u, forcing_options=forcing, elements=run["elements"], dt=run["dt"],
            refined=run["refined"])
        reference = stokes_drag.exact_2d(u, 0.0)[0]
    elif run["case"] == "stokes-drag-3d":
        value, reference, dofs, steps = stokes_drag.stokes_drag_3d_run(
            comm, n, elements=run["elements"], forcing_options=forcing, dt=run["dt"],
            refined=run["refined"])
    elif run["case"] == "settling-disk-2d":
        value, reference, dofs, steps, dem_steps, note = _settling_disk(comm, run, quick)
    elif run["case"] == UNRESOLVED:
        duration = UNRESOLVED_QUICK_DURATION if quick else single_particle_unresolved.DURATION
        r = single_particle_unresolved.settle(comm, n, run["coarse_graining"], duration)
        value, reference = r["velocity"], single_particle_unresolved.terminal_velocity()
        dofs, steps = r["dofs"], len(r["history"])
        note = f"lowest fluid fraction {r['min_fluid_fraction']:.3f}"
    else:
        times, vel, sim = ten_cate.settling_sphere(
            comm, "E1", d_over_h=n, elements=run["elements"], dt=run["dt"], t_end=1.5,
            penalty=run["penalty"], indicator=run["indicator"], dem_dt=run["dem_dt"])
        value, reference = float(vel.max()), ten_cate.cases()["E1"]["u_max_exp_m_s"]
        dofs, steps = sim.solver.num_dofs, sim.solver.step_count
        dem_steps = sim.dem.step_count
    wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
    from fdcoupling.scene.sizes import peak_memory_mb

    peak = peak_memory_mb(comm)
    signed = value / reference - 1.0
    return {**run, "dem_substeps": dem_steps / steps if dem_steps else float("nan"),
            "dofs": dofs, "steps": steps, "wall_s": wall, "core_s": wall * comm.size,
            "peak_rss_mb": peak, "value": value, "reference": reference,
            "signed_error": signed, "error": abs(signed), "note": note}


def run_matrix(comm: MPI.Comm, quick: bool, out: Path, progress=None,
               cases: list[str] | None = None) -> list[dict]:
    """Run the study (only ``cases`` if given), writing ``tradeoff.csv`` row by row (a
    partial study stays readable)."""
    rows = []
    out = Path(out)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        handle = (out / "tradeoff.csv").open("w", newline="")
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
    for i, run in enumerate(r for r in matrix(quick) if cases is None or r["case"] in cases):
        row = _one(comm, run, quick)
        rows.append(row)
        if comm.rank == 0:
            writer.writerow({k: row[k] for k in COLUMNS})
            handle.flush()
        if progress is not None:
            progress(i, row)
    if comm.rank == 0:
        handle.close()
    return rows


def pareto(rows: list[dict]) -> list[dict]:
    """The runs no other run beats in both wall time and error."""
    done = [r for r in rows if np.isfinite(r["error"]) and np.isfinite(r["wall_s"])]
    ordered = sorted(done, key=lambda r: (r["wall_s"], r["error"]))
    front, best = [], np.inf
    for r in ordered:
        if r["error"] < best:
            front.append(r)
            best = r["error"]
    return front


def fit_power(x, y) -> tuple[float, float]:
    """(C, p) of y = C x^p, least squares in log-log."""
    p, logc = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return float(np.exp(logc)), float(p)


def baseline(rows: list[dict], case: str) -> list[dict]:
    """The runs of ``case`` with every knob at its default but the resolution."""
    keep = [r for r in rows if r["case"] == case and r["elements"] == "P2/P1"
            and r["indicator"] == "sharp" and r["forcing"] == "penalty"
            and r["dem_dt"] in (None, DEM_DT) and np.isfinite(r["error"])]
    if case == "ten-cate":
        keep = [r for r in keep if r["dt"] == 0.01]
    elif case == "settling-disk-2d":
        keep = [r for r in keep if r["dt"] is None]
    else:
        keep = [r for r in keep if r["penalty"] == 1e4 and r["refined"]]
    return sorted(keep, key=lambda r: r["d_over_h"])


def fit_time_step(rows: list[dict]) -> dict | None:
    """The time-step term: ten Cate E1's signed u_max error against dt / tau (tau =
    rho_p d^2 / (18 mu), the runner's relaxation time), error = offset + slope dt / tau,
    fitted at the resolution run with the most time steps (None without two)."""
    from fdcoupling.coupling.base import relaxation_time
    from fdcoupling.verify import ten_cate

    sub = [r for r in rows if r["case"] == "ten-cate" and r["elements"] == "P2/P1"
           and r["indicator"] == "sharp" and r["dem_dt"] == DEM_DT and r["refined"]
           and np.isfinite(r["error"])]
    by_n = {}
    for r in sub:
        by_n.setdefault(r["d_over_h"], []).append(r)
    if not by_n:
        return None
    n, group = max(by_n.items(), key=lambda item: len({r["dt"] for r in item[1]}))
    if len({r["dt"] for r in group}) < 2:
        return None
    mu = ten_cate.cases()["E1"]["mu_f_Pa_s"]
    tau = relaxation_time(np.array([ten_cate.D / 2]), np.array([ten_cate.RHO_P]), mu)
    x = np.array([r["dt"] / tau for r in group])
    slope, offset = np.polyfit(x, [r["signed_error"] for r in group], 1)
    return {"case": "ten-cate E1 u_max", "d_over_h": float(n), "tau": tau,
            "slope": float(slope), "offset": float(offset),
            "dt_over_tau": sorted(float(v) for v in x)}


def plot(rows: list[dict], out: Path) -> dict:
    """The three figures; returns the fitted orders and cost exponents per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fits = {}
    cases = sorted({r["case"] for r in rows})
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for case in cases:
        sub = [r for r in rows if r["case"] == case and np.isfinite(r["error"])]
        ax.loglog([r["wall_s"] for r in sub], [r["error"] for r in sub], "o", mfc="none",
                  label=case)
    front = pareto(rows)
    ax.loglog([r["wall_s"] for r in front], [r["error"] for r in front], "k-", lw=1,
              label="Pareto front")
    ax.set(xlabel="wall time (s)", ylabel="relative error", title="error against cost")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(Path(out) / "tradeoff_error_vs_wall.png", dpi=120)
    plt.close(fig)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for case in cases:
        sub = baseline(rows, case)
        if len(sub) < 2:
            continue
        n = [r["d_over_h"] for r in sub]
        c_err, p_err = fit_power(n, [max(r["error"], 1e-12) for r in sub])
        c_cost, p_cost = fit_power(n, [r["core_s"] for r in sub])
        fits[case] = {"error_C": c_err, "error_order": -p_err, "cost_C": c_cost,
                      "cost_exponent": p_cost, "d_over_h": n}
        ax1.loglog(n, [r["error"] for r in sub], "o-", label=f"{case}: order {-p_err:.2f}")
        ax2.loglog(n, [r["core_s"] for r in sub], "o-", label=f"{case}: (d/h)^{p_cost:.2f}")
    ax1.set(xlabel="cells per diameter d/h", ylabel="relative error",
            title="error against resolution")
    ax2.set(xlabel="cells per diameter d/h", ylabel="core-seconds",
            title="cost against resolution")
    for a in (ax1, ax2):
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(Path(out) / "tradeoff_resolution.png", dpi=120)
    plt.close(fig)
    return fits


def write_fit(path: Path, fits: dict, quick: bool, time_step: dict | None = None) -> None:
    """The fitted model in the layout of ``data/tradeoff_fit.toml``."""
    import datetime
    import platform

    lines = ["# Fitted by `fdcoupling study tradeoff" + (" --quick" if quick else "") + "` on "
             f"{datetime.date.today().isoformat()} ({platform.node() or 'this machine'}):",
             "# drag error = error_C (d/h)^-error_order, cost = cost_C (d/h)^cost_exponent",
             "# (core-seconds), over the baseline runs (P2/P1, sharp, penalty 1e4) at d_over_h.",
             ""]
    for case, f in fits.items():
        lines.append(f"[{case}]")
        lines.append(f'date = "{datetime.date.today().isoformat()}"')
        for key in ("error_C", "error_order", "cost_C", "cost_exponent"):
            lines.append(f"{key} = {f[key]:.6g}")
        lines.append(f"d_over_h = {[float(n) for n in f['d_over_h']]}")
        lines.append("")
    if time_step is not None:
        lines += ["# the time-step term: signed u_max error = offset + slope dt / tau at d_over_h",
                  "[time-step]", f'date = "{datetime.date.today().isoformat()}"',
                  f'case = "{time_step["case"]}"']
        for key in ("d_over_h", "tau", "slope", "offset"):
            lines.append(f"{key} = {time_step[key]:.6g}")
        lines += [f"dt_over_tau = {[round(v, 6) for v in time_step['dt_over_tau']]}", ""]
    Path(path).write_text("\n".join(lines))
