# SPDX-License-Identifier: MIT
"""DFG benchmark "flow around a cylinder" 2D-1 and 2D-2 (Schäfer & Turek 1996)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.fluid import NoSlip, Outflow, Probe, ProjectionSolver, Velocity
from fdcoupling.verify import references
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["dfg_2d_1", "dfg_2d_2", "dfg_solver", "plot_coefficients"]


def dfg_solver(comm: MPI.Comm, u_max: float, h: float, h_cylinder: float, dt: float,
               elements: str = "P2/P1") -> ProjectionSolver:
    """The DFG 2D channel with the parabolic inflow of peak ``u_max``."""
    ref = references()["dfg_2d_1"]
    H = ref["height"]
    domain = meshing.dfg_channel_2d(comm, h, h_cylinder, length=ref["length"], height=H,
                                    center=ref["center"], radius=ref["radius"])

    def inflow(x, t):
        return np.vstack([4.0 * u_max * x[1] * (H - x[1]) / H**2, np.zeros_like(x[0])])

    bcs = [Velocity("inlet", inflow, time_dependent=False), NoSlip("walls"),
           NoSlip("cylinder"), Outflow("outlet")]
    return ProjectionSolver(domain, bcs, density=ref["density"], viscosity=ref["viscosity"],
                            dt=dt, elements=elements)


def _coefficients(solver: ProjectionSolver, u_max: float) -> np.ndarray:
    ref = references()["dfg_2d_1"]
    u_bar = 2.0 * u_max / 3.0
    force = solver.boundary_force("cylinder")
    return 2.0 * force / (ref["density"] * u_bar**2 * 2.0 * ref["radius"])


#: level -> (h, h_cylinder, dt, t_max); t_max bounds the march to steady state.
_LEVELS_1 = {"quick": (0.04, 0.008, 0.05, 5.0), "full": (0.02, 0.004, 0.05, 30.0)}
#: tolerances per level: (C_D, C_L, delta_p) relative. Full = the issue's acceptance.
_TOL_1 = {"quick": (0.02, 0.5, 0.02), "full": (0.005, 0.05, 0.01)}


def dfg_2d_1(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Steady flow, Re = 20: march in time until C_D, C_L and Delta p stop changing."""
    ref = references()["dfg_2d_1"]
    h, h_cyl, dt, t_max = _LEVELS_1[level]
    solver = dfg_solver(comm, ref["u_max"], h, h_cyl, dt)
    probe = Probe(solver.mesh, np.array([[0.15, 0.2], [0.25, 0.2]]))
    previous = None
    steady_tol = 1e-5 if level == "full" else 1e-3
    while solver.t < t_max - 1e-12:
        solver.step()
        if solver.step_count % 10 == 0:
            c = _coefficients(solver, ref["u_max"])
            p = probe(solver.p)[:, 0]
            current = np.array([c[0], c[1], p[0] - p[1]])
            if previous is not None:
                change = np.abs(current - previous) / np.abs(current)
                if change.max() < steady_tol * 10 * dt:  # relative change per unit time
                    break
            previous = current
    c = _coefficients(solver, ref["u_max"])
    p = probe(solver.p)[:, 0]
    tol = _TOL_1[level]
    metrics = {
        "C_D": Metric(float(c[0]), ref["C_D"], tol[0]),
        "C_L": Metric(float(c[1]), ref["C_L"], tol[1]),
        "delta_p": Metric(float(p[0] - p[1]), ref["delta_p"], tol[2]),
        "t_end": Metric(solver.t, mode="info", unit="s"),
        "h_cylinder": Metric(h_cyl, mode="info", unit="m"),
    }
    return CaseResult(metrics, solver.num_dofs, {"steps": solver.step_count})


#: level -> (h, h_cylinder, dt, t_end, averaging window)
_LEVELS_2 = {"quick": (0.04, 0.01, 0.004, 6.0, 1.5), "full": (0.02, 0.004, 0.0025, 10.0, 2.0)}


def dfg_2d_2(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Periodic vortex shedding, Re = 100: maxima of C_D and C_L, Strouhal number."""
    ref = references()["dfg_2d_2"]
    h, h_cyl, dt, t_end, window = _LEVELS_2[level]
    solver = dfg_solver(comm, ref["u_max"], h, h_cyl, dt)
    times, cd, cl = [], [], []
    nsteps = int(round(t_end / dt))
    for _ in range(nsteps):
        solver.step()
        if solver.t >= t_end - window - 1e-12:
            c = _coefficients(solver, ref["u_max"])
            times.append(solver.t)
            cd.append(c[0])
            cl.append(c[1])
    times, cd, cl = map(np.asarray, (times, cd, cl))
    diameter = 2 * references()["dfg_2d_1"]["radius"]
    strouhal = _strouhal(times, cl) * diameter / (2 * ref["u_max"] / 3)
    if level == "full":
        metrics = {
            "C_D_max": Metric(float(cd.max()), ref["C_D_max"], mode="range"),
            "C_L_max": Metric(float(cl.max()), ref["C_L_max"], mode="range"),
            "St": Metric(float(strouhal), ref["St"], mode="range"),
        }
    else:  # coarse mesh: 5 %, 20 %, 5 % of the centre of the reference ranges
        metrics = {
            "C_D_max": Metric(float(cd.max()), float(np.mean(ref["C_D_max"])), 0.05),
            "C_L_max": Metric(float(cl.max()), float(np.mean(ref["C_L_max"])), 0.2),
            "St": Metric(float(strouhal), float(np.mean(ref["St"])), 0.05),
        }
    metrics["dt"] = Metric(dt, mode="info", unit="s")
    metrics["h_cylinder"] = Metric(h_cyl, mode="info", unit="m")
    if out is not None:
        plot_coefficients(comm, Path(out), times, cd, cl)
    return CaseResult(metrics, solver.num_dofs, {"steps": solver.step_count})


def _strouhal(times: np.ndarray, signal: np.ndarray) -> float:
    """Frequency from the mean period between upward zero crossings (linear interpolation)."""
    s = signal - signal.mean()
    idx = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    if len(idx) < 2:
        return float("nan")
    tc = times[idx] - s[idx] * (times[idx + 1] - times[idx]) / (s[idx + 1] - s[idx])
    return 1.0 / float(np.mean(np.diff(tc)))


def plot_coefficients(comm: MPI.Comm, out: Path, times, cd, cl) -> None:
    """Drag and lift coefficients against time, as a PNG in ``out`` (rank 0)."""
    if comm.rank != 0:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(6, 4))
    ax[0].plot(times, cd)
    ax[0].set_ylabel("$C_D$")
    ax[1].plot(times, cl)
    ax[1].set_ylabel("$C_L$")
    ax[1].set_xlabel("t")
    fig.tight_layout()
    fig.savefig(out / "dfg_2d_2_coefficients.png", dpi=120)
    plt.close(fig)
