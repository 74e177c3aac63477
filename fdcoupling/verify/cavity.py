# SPDX-License-Identifier: MIT
"""Lid-driven cavity against Ghia, Ghia & Shin (1982), and its cost-of-accuracy sweep."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.data import load_table
from fdcoupling.fluid import MovingWall, NoSlip, Probe, ProjectionSolver
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["bench_cavity", "cavity", "ghia", "plot_profiles", "solve_cavity"]


def ghia(re: int) -> tuple[np.ndarray, np.ndarray]:
    """Ghia's interior points: (y, u) on x = 0.5 and (x, v) on y = 0.5 (walls excluded)."""
    tables = []
    for name, col in (("ghia1982_u_vertical_centerline.csv", f"u_Re{re}"),
                      ("ghia1982_v_horizontal_centerline.csv", f"v_Re{re}")):
        data = load_table(name)
        coord = data[next(iter(data))]
        inside = (coord > 0.0) & (coord < 1.0)
        tables.append((coord[inside], data[col][inside]))
    return tables[0], tables[1]


def solve_cavity(comm: MPI.Comm, re: int, n: int, *, elements: str = "P2/P1",
                 dt: float | None = None, steady_tol: float = 1e-4, t_max: float = 80.0,
                 target_error: float | None = None):
    """March the cavity at Reynolds number ``re`` on an n x n mesh to steady state.

    Stops when max |u^{n+1} - u^n| / dt < ``steady_tol`` (or, with ``target_error``, as soon
    as the error against Ghia is below it, checked every unit of time).

    Returns:
        (solver, error_u, error_v): max |u - u_Ghia| on x = 0.5 and |v - v_Ghia| on y = 0.5.
    """
    domain = meshing.box(comm, (0.0, 0.0), (1.0, 1.0), (n, n))
    bcs = [MovingWall("top", (1.0, 0.0)), NoSlip("left"), NoSlip("right"), NoSlip("bottom")]
    if dt is None:
        dt = min(0.05, 1.0 / n)  # about one cell per step at the lid speed
    solver = ProjectionSolver(domain, bcs, density=1.0, viscosity=1.0 / re, dt=dt,
                              elements=elements)
    (yu, uref), (xv, vref) = ghia(re)
    probe_u = Probe(domain.mesh, np.column_stack([np.full_like(yu, 0.5), yu]))
    probe_v = Probe(domain.mesh, np.column_stack([xv, np.full_like(xv, 0.5)]))

    def errors():
        return (float(np.abs(probe_u(solver.u)[:, 0] - uref).max()),
                float(np.abs(probe_v(solver.u)[:, 1] - vref).max()))

    check_every = max(1, int(round(1.0 / dt)))
    previous = solver.u.x.array.copy()
    while solver.t < t_max:
        solver.step()
        if solver.step_count % 10 == 0:
            change = np.max(np.abs(solver.u.x.array - previous), initial=0.0) / solver.dt
            change = comm.allreduce(change, op=MPI.MAX)
            if change < steady_tol:
                break
        previous[:] = solver.u.x.array
        if target_error is not None and solver.step_count % check_every == 0:
            if max(errors()) <= target_error:
                break
    eu, ev = errors()
    return solver, eu, ev


#: level -> {Re: n}; the full level is the acceptance resolution.
_LEVELS = {"quick": {100: 16, 1000: 24}, "full": {100: 32, 1000: 64}}
#: Issue acceptance (lid speeds): 0.01 at Re = 100, 0.02 at Re = 1000, at both levels.
_TOL = {"quick": {100: 0.01, 1000: 0.02}, "full": {100: 0.01, 1000: 0.02}}


def cavity(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Re = 100 and Re = 1000: max |u - u_Ghia| and |v - v_Ghia| at Ghia's interior points."""
    metrics, dofs, notes = {}, 0, {}
    for re, n in _LEVELS[level].items():
        solver, eu, ev = solve_cavity(comm, re, n, steady_tol=1e-4 if level == "full" else 1e-3)
        tol = _TOL[level][re]
        metrics[f"u_error_Re{re}"] = Metric(eu, 0.0, tol, mode="max")
        metrics[f"v_error_Re{re}"] = Metric(ev, 0.0, tol, mode="max")
        dofs = max(dofs, solver.num_dofs)
        notes[f"Re{re}"] = {"n": n, "t_end": round(solver.t, 3), "steps": solver.step_count}
        if out is not None:
            plot_profiles(comm, Path(out), re, solver)
    return CaseResult(metrics, dofs, notes)


def plot_profiles(comm, out: Path, re: int, solver: ProjectionSolver) -> None:
    """Centre-line profiles of the solution against Ghia's points, as a PNG in ``out``."""
    (yu, uref), (xv, vref) = ghia(re)
    s = np.linspace(0.0, 1.0, 101)
    u = Probe(solver.mesh, np.column_stack([np.full_like(s, 0.5), s]))(solver.u)[:, 0]
    v = Probe(solver.mesh, np.column_stack([s, np.full_like(s, 0.5)]))(solver.u)[:, 1]
    if comm.rank != 0:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(8, 3.6))
    ax[0].plot(u, s, label="fdcoupling")
    ax[0].plot(uref, yu, "o", mfc="none", label="Ghia et al. 1982")
    ax[0].set(xlabel="u(0.5, y)", ylabel="y", title=f"Re = {re}")
    ax[1].plot(s, v, label="fdcoupling")
    ax[1].plot(xv, vref, "o", mfc="none", label="Ghia et al. 1982")
    ax[1].set(xlabel="x", ylabel="v(x, 0.5)")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out / f"cavity_Re{re}.png", dpi=120)
    plt.close(fig)


def bench_cavity(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Re = 1000: per resolution and element pair, dofs, wall time to steady state, error."""
    sizes = {"quick": {"P2/P1": (16, 24), "P1/P1": (32,)},
             "full": {"P2/P1": (16, 24, 32, 48, 64), "P1/P1": (32, 64, 128)}}[level]
    metrics, dofs, rows = {}, 0, []
    for elements, ns in sizes.items():
        for n in ns:
            start = time.perf_counter()
            solver, eu, ev = solve_cavity(comm, 1000, n, elements=elements, steady_tol=1e-4)
            wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
            key = f"{elements.replace('/', '')}_n{n}"
            metrics[f"{key}_error"] = Metric(max(eu, ev), mode="info")
            metrics[f"{key}_wall_s"] = Metric(wall, mode="info", unit="s")
            metrics[f"{key}_dofs"] = Metric(solver.num_dofs, mode="info")
            rows.append({"elements": elements, "n": n, "dofs": solver.num_dofs,
                         "steps": solver.step_count, "t_end": round(solver.t, 3),
                         "wall_s": round(wall, 2), "error_u": eu, "error_v": ev})
            dofs = max(dofs, solver.num_dofs)
    return CaseResult(metrics, dofs, {"rows": rows})
