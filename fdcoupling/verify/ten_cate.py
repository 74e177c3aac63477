# SPDX-License-Identifier: MIT
"""A sphere settling in a closed box: ten Cate et al. (2002), Phys. Fluids 14:4012.

Box 0.10 x 0.10 x 0.16 m, sphere d = 15 mm, rho_p = 1120 kg/m^3, released at rest with its
centre 0.1275 m above the bottom. Cases E1-E3 differ in the fluid (data/tencate2002_cases.csv).
Metric: the maximum settling velocity ``u_max`` against the measured one (Table 2).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling import CoupledStep, FollowingMesh, PenaltyForcing
from fdcoupling.coupling.base import (
    COUPLING_ITERATIONS,
    COUPLING_TOLERANCE,
    INDICATOR,
    LUBRICATION_RANGE,
)
from fdcoupling.coupling.resolved.adapt import REMESH, REMESH_METHODS
from fdcoupling.data import load_table
from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.dem.timestep import DEM_STEP_FRACTION, rayleigh_time
from fdcoupling.errors import InputError
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["cases", "path_centres", "settling_sphere", "ten_cate"]

BOX = (0.10, 0.10, 0.16)
D, RHO_P, Z0, G = 0.015, 1120.0, 0.1275, 9.81


def cases() -> dict[str, dict]:
    """The fluids of cases E1-E3 and the measured u_max (ten Cate et al. 2002, Table 2)."""
    data = load_table("tencate2002_cases.csv", text_columns=("case",))
    return {c: {k: data[k][i] for k in data if k != "case"} for i, c in enumerate(data["case"])}


def experiment_gap(case: str) -> tuple[np.ndarray, np.ndarray]:
    """Digitised gap between the sphere and the bottom over D against time (Fig. 5a)."""
    name = {"E1": "E1_Re1.5", "E2": "E2_Re4.1", "E3": "E3_Re11.6"}[case]
    data = load_table(f"tencate2002_{name}_gap_over_D_basilisk.csv")
    keys = list(data)
    return data[keys[0]], data[keys[1]]


def experiment(case: str) -> tuple[np.ndarray, np.ndarray]:
    """Digitised settling velocity (m/s, downward positive) against time (Fig. 5b)."""
    name = {"E1": "E1_Re1.5", "E2": "E2_Re4.1", "E3": "E3_Re11.6"}[case]
    data = load_table(f"tencate2002_{name}_velocity_basilisk.csv")
    return data["t_s"], -data["u_m_per_s"]


def path_centres(bottom: float = 0.05) -> list[tuple[float, float, float]]:
    """Points every D / 2 on the sphere's path, from its start down to ``bottom`` (m)."""
    return [(BOX[0] / 2, BOX[1] / 2, z) for z in np.arange(bottom, Z0 + 0.5 * D, 0.5 * D)]


def settling_sphere(comm: MPI.Comm, case: str = "E1", *, d_over_h: float = 6.0,
                    far_cells_per_d: float = 1.5, elements: str = "P2/P1", dt: float = 0.01,
                    t_end: float = 1.5, path_bottom: float = 0.05, penalty: float = 1e3,
                    indicator: str = INDICATOR, dem_dt: float = DEM_STEP_FRACTION,
                    lubrication_range: float = LUBRICATION_RANGE, progress=None,
                    follow: dict | None = None, remesh: str = REMESH, domain=None,
                    coupling_iterations: int = COUPLING_ITERATIONS,
                    coupling_tolerance: float = COUPLING_TOLERANCE):
    """Run the settling sphere; returns (times, velocities (downward), simulation).

    ``dem_dt``: the DEM step in units of the sphere's Rayleigh time (0: free flight, one
    DEM step per fluid step while the sphere is out of reach of the walls);
    ``indicator``, ``lubrication_range``: as those of
    :class:`~fdcoupling.coupling.PenaltyForcing` and
    :class:`~fdcoupling.coupling.CoupledStep`; ``follow``: dynamic refinement instead of
    the refined path, the keywords of :class:`~fdcoupling.coupling.FollowingMesh`
    (``cells_per_diameter`` defaults to ``d_over_h``) on the base mesh of size
    D / ``far_cells_per_d``, ``remesh``: ``"bisect"`` (that base bisected) or ``"gmsh"``
    (the box meshed anew by gmsh with the zone's size field; ``"auto"`` too, the box being
    generated); ``domain``: a mesh of the box to use instead of the refined path (never
    re-made); ``coupling_iterations``, ``coupling_tolerance``: those of
    :class:`~fdcoupling.coupling.CoupledStep` (strong coupling)."""
    fluid = cases()[case]
    h = D / d_over_h
    start = [[BOX[0] / 2, BOX[1] / 2, Z0]]
    following = None
    if remesh not in REMESH_METHODS:
        raise InputError(f"ten-cate: remesh is one of {', '.join(REMESH_METHODS)}, not "
                         f"{remesh!r}")
    if follow is not None:
        def mesher(balls):  # the base (no balls), or the box meshed anew around them
            return meshing.box(comm, (0.0, 0.0, 0.0), BOX, h=D / far_cells_per_d,
                               refinements=balls)

        following = FollowingMesh(mesher([]), **{"cells_per_diameter": d_over_h, **follow},
                                  mesher=None if remesh == "bisect" else mesher)
        domain = following.mesh_around(np.array(start), np.array([D / 2]))
    elif domain is None:
        domain = meshing.box(comm, (0.0, 0.0, 0.0), BOX, h=D / far_cells_per_d,
                             refinements=[meshing.Refinement(c, 0.6 * D, h, 0.5 * D)
                                          for c in path_centres(path_bottom)])

    def build(domain):
        forcing = PenaltyForcing(domain.mesh, quadrature_degree=4, penalty=penalty,
                                 indicator=indicator)
        solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names],
                                  density=fluid["rho_f_kg_m3"], viscosity=fluid["mu_f_Pa_s"],
                                  dt=dt, elements=elements, extra_terms=forcing.terms)
        return forcing, solver

    forcing, solver = build(domain)
    particles = Particles.create(start, D / 2, RHO_P)
    material = Material(1e7, 0.3, restitution=0.9, friction=0.1)
    rayleigh = rayleigh_time(D / 2, RHO_P, material.shear_modulus, material.poisson)
    dem = DEM(particles, [material], walls=box_walls((0.0, 0.0, 0.0), BOX),
              gravity=(0.0, 0.0, -G), fluid_density=fluid["rho_f_kg_m3"],
              dt=(dem_dt or DEM_STEP_FRACTION) * rayleigh, free_flight=dem_dt == 0)
    sim = CoupledStep(solver, dem, forcing, lubrication_range=lubrication_range,
                      coupling_iterations=coupling_iterations,
                      coupling_tolerance=coupling_tolerance)
    sim.following = following
    del forcing, solver, domain  # sim holds them: a remesh replaces them and frees these
    times, vel, gap = [0.0], [0.0], [(Z0 - D / 2) / D]
    while sim.solver.t < t_end - 1e-12:
        if following is not None:
            following.follow(sim, build)
        sim.step()
        times.append(sim.solver.t)
        vel.append(-particles.v[0, 2])
        gap.append((particles.x[0, 2] - D / 2) / D)
        if progress is not None:
            progress(sim)
    sim.gap_over_d = np.array(gap)
    return np.array(times), np.array(vel), sim


#: level -> (d/h, far cells per d, dt, t_end, bottom of the refined path). Following the
#: sphere to the bottom (t = 4 s, the whole gap curve of Fig. 5a) is
#: docs/benchmarks/ten_cate_bottom.py, not yet a level. The full level's dt = 0.0025 s: the
#: coupling step is most of the error (E2 at d/h = 8: +3.8 % at dt = 0.005 s, +2.5 % at
#: 0.0025 s; at d/h = 10 and 0.005 s +3.7 %; docs/verification.md)
_LEVELS = {"quick": (5.0, 1.0, 0.02, 0.6, 0.05), "full": (8.0, 1.5, 0.0025, 1.5, 0.05)}
#: u_max's tolerance per level: the full level's 3 % is the accuracy goal; the quick one about
#: 1.4 times the +2.66 % it gives (docs/verification.md)
_TOLERANCE = {"quick": 0.037, "full": 0.03}
#: E3 (Re 11.6) falls fastest: at t = 1.23 s it leaves the refined path (the runner stops
#: it), so its full level ends at 1 s, after its u_max
_T_END_FULL = {"E3": 1.0}


def ten_cate(comm: MPI.Comm, level: str = "quick", out: Path | None = None,
             case: str = "E1", coupling_iterations: int = COUPLING_ITERATIONS,
             coupling_tolerance: float = COUPLING_TOLERANCE) -> CaseResult:
    """u_max within 3 % of the experiment (full level; the quick level within 3.7 %);
    ``coupling_iterations`` > 1: each step strongly coupled."""
    if case not in cases():
        raise InputError(f"ten-cate: --case must be one of {sorted(cases())}, got {case!r}")
    d_over_h, far, dt, t_end, bottom = _LEVELS[level]
    if level == "full":
        t_end = _T_END_FULL.get(case, t_end)
    start = time.perf_counter()
    times, vel, sim = settling_sphere(comm, case, d_over_h=d_over_h, far_cells_per_d=far,
                                      dt=dt, t_end=t_end, path_bottom=bottom,
                                      coupling_iterations=coupling_iterations,
                                      coupling_tolerance=coupling_tolerance)
    wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
    ref = cases()[case]["u_max_exp_m_s"]
    u_max = float(vel.max())
    metrics = {
        "u_max": Metric(u_max, ref, _TOLERANCE[level], unit="m/s"),
        "d_over_h": Metric(d_over_h, mode="info"),
        "core_seconds": Metric(wall * comm.size, mode="info", unit="s"),
    }
    for part, share in sim.times.shares().items():
        metrics[f"share_{part}"] = Metric(share, mode="info")
    metrics["gap_min_over_d"] = Metric(float(sim.gap_over_d.min()), mode="info")
    # the partitioned step's median load lag (docs/accuracy.md, "The partitioned step's lag")
    metrics["coupling_lag"] = Metric(sim.lag()["median"], mode="info")
    metrics["passes_per_step"] = Metric(sim.passes_per_step, mode="info")
    if out is not None and comm.rank == 0:
        plot_velocity(Path(out), case, times, vel)
        plot_gap(Path(out), case, times, sim.gap_over_d)
    return CaseResult(metrics, sim.solver.num_dofs, {"case": case, "t_end": t_end, "dt": dt})


def _plot_against(out: Path, case: str, times, values, reference, ylabel: str, name: str,
                  **axes) -> None:
    """One simulated curve against the digitised experiment, as ``ten_cate_CASE_NAME.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(times, values, label="fdcoupling")
    ax.plot(*reference, "o", mfc="none", ms=4, label="ten Cate et al. 2002 (digitised)")
    ax.set(xlabel="t (s)", ylabel=ylabel, title=f"case {case}", **axes)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / f"ten_cate_{case}_{name}.png", dpi=120)
    plt.close(fig)


def plot_gap(out: Path, case: str, times, gap) -> None:
    """Gap to the bottom over D against the experiment (Fig. 5a), as a PNG in ``out``."""
    _plot_against(out, case, times, gap, experiment_gap(case), "gap / D", "gap", yscale="log")


def plot_velocity(out: Path, case: str, times, vel) -> None:
    """Settling velocity against the experiment (Fig. 5b), as a PNG in ``out``."""
    _plot_against(out, case, times, vel, experiment(case), "settling velocity (m/s)",
                  "velocity")
