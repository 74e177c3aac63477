# SPDX-License-Identifier: MIT
"""Added mass of a resolved particle released from rest, against potential flow.

``added-mass``: a disk (2D) or a sphere (3D) of radius a at the centre of a fixed circular
or spherical container of radius b = 4 a, in a liquid at rest of small viscosity, released
under gravity. Until a boundary layer has grown the liquid's force is potential flow's,
-m_a dU/dt with m_a = C_a rho V and

    C_a = (b^2 + a^2) / (b^2 - a^2)            (a cylinder inside a cylinder)
    C_a = (b^3 + 2 a^3) / (2 (b^3 - a^3))      (a sphere inside a sphere)

(the kinetic energy of the potential flow between the two; Lamb 1932, Hydrodynamics;
Brennen 1982, A review of added mass and fluid inertial forces, NCEL CR 82.010), so the
particle starts at a = (r - 1) g / (r + C_a), r = rho_p / rho. A run's effective C_a is
(r + C_a) a_exact / a - r, a its mean acceleration over the steps after the projection's
start-up. The steps are strongly coupled: the partitioned step's added mass is the
virtual mass's, not the liquid's.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling import CoupledStep, DirectForcing, PenaltyForcing
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["added_mass", "added_mass_run", "exact_added_mass"]

#: particle and container radius, liquid density, gravity (nondimensional)
RADIUS, CONTAINER, RHO, G = 0.25, 1.0, 1.0, 1.0
#: small enough that the boundary layer does not count over the run: sqrt(nu t) / a = 0.008
#: at its end (1e-5 gave the same C_a to 0.8 %)
VISCOSITY = 1e-4
#: the time step and the steps: the first four ring (the pressure starts from zero; the
#: same per step at half the step), the mean is taken over the second half
DT, STEPS = 0.0025, 16
#: the 3D runs refine a ball of this many particle radii to h, the rest of the container
#: has cells of FAR_H (a uniform 3D mesh at d/h = 12 would be 2.4 M dofs)
ZONE_RADII, FAR_H = 2.0, 0.2


def exact_added_mass(dim: int, radius: float = RADIUS, container: float = CONTAINER) -> float:
    """Potential flow's C_a of a cylinder (``dim`` 2) or sphere (3) at the container's centre."""
    a, b = radius, container
    if dim == 2:
        return (b**2 + a**2) / (b**2 - a**2)
    return (b**3 + 2 * a**3) / (2 * (b**3 - a**3))


def added_mass_run(comm: MPI.Comm, dim: int, d_over_h: float, *, forcing: str = "penalty",
                   ratio: float = 2.0, coupling_iterations: int = 20) -> dict:
    """Release the particle once; its effective C_a, dofs, passes per step and
    core-seconds."""
    start = time.perf_counter()
    h = 2 * RADIUS / d_over_h
    if dim == 2:  # uniform: the dipole's far field counts at these resolutions
        domain = meshing.disk(comm, CONTAINER, h)
    else:
        domain = meshing.ball(comm, CONTAINER, FAR_H, refinements=[
            meshing.Refinement((0.0, 0.0, 0.0), ZONE_RADII * RADIUS, h, 0.3)])
    walls = [NoSlip("wall")]
    if forcing == "direct":
        solver = ProjectionSolver(domain, walls, density=RHO, viscosity=VISCOSITY, dt=DT)
        force = DirectForcing(solver)
    else:
        force = PenaltyForcing(domain.mesh)
        solver = ProjectionSolver(domain, walls, density=RHO, viscosity=VISCOSITY, dt=DT,
                                  extra_terms=force.terms)
    particles = Particles.create(np.zeros((1, dim)), RADIUS, ratio * RHO, dim=dim)
    gravity = (0.0,) * (dim - 1) + (-G,)
    dem = DEM(particles, [Material(1e5, 0.3)], gravity=gravity, fluid_density=RHO)
    sim = CoupledStep(solver, dem, force, coupling_iterations=coupling_iterations)
    velocity = [0.0]
    for _ in range(STEPS):
        sim.step()
        velocity.append(float(particles.v[0, dim - 1]))
    c_a = exact_added_mass(dim)
    exact = (ratio - 1.0) * -G / (ratio + c_a)
    history = np.diff(velocity) / DT / exact
    mean = float(history[STEPS // 2:].mean())
    return {"c_a": (ratio + c_a) / mean - ratio, "dofs": solver.num_dofs,
            "passes_per_step": sim.passes_per_step,
            "core_seconds": comm.allreduce(time.perf_counter() - start, op=MPI.MAX) * comm.size}


#: level -> runs (dim, d/h, forcing, density ratio) and the tolerance on C_a each is held
#: to. The direct forcing is held to 5 % (8 % at 2D's d/h = 8, where it gave +6.3 %). The
#: penalty's added mass is too large by liquid that moves with the particle
#: (docs/verification.md, measured 2026-12-25: +25, +15, +9.4 and +6.4 % at d/h 8 to 64
#: in 2D, +78 and +51 % at 8 and 12 in 3D); its tolerances are those values with a
#: margin, bounds a change must not break.
_RUNS = {
    "quick": (((2, 16, "penalty", 2.0), 0.2), ((2, 16, "direct", 2.0), 0.05)),
    "full": (((2, 8, "penalty", 2.0), 0.33), ((2, 16, "penalty", 2.0), 0.2),
             ((2, 32, "penalty", 2.0), 0.13), ((2, 64, "penalty", 2.0), 0.09),
             ((2, 8, "direct", 2.0), 0.08), ((2, 16, "direct", 2.0), 0.05),
             ((2, 32, "direct", 2.0), 0.05),
             ((2, 32, "penalty", 0.5), 0.13), ((2, 32, "direct", 0.5), 0.05),
             ((3, 8, "penalty", 2.0), 1.0), ((3, 12, "penalty", 2.0), 0.65),
             ((3, 8, "direct", 2.0), 0.05), ((3, 12, "direct", 2.0), 0.05)),
}


def added_mass(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Each run's effective C_a against potential flow's."""
    metrics, dofs, core_seconds = {}, 0, 0.0
    notes: dict[str, list] = {"run": [], "c_a": [], "exact": [], "passes_per_step": []}
    curves = []
    for (dim, d_over_h, forcing, ratio), tolerance in _RUNS[level]:
        run = added_mass_run(comm, dim, d_over_h, forcing=forcing, ratio=ratio)
        exact = exact_added_mass(dim)
        name = (f"c_a_{forcing}_{dim}d_dh{d_over_h}"
                + ("" if ratio == 2.0 else f"_r{ratio:g}".replace(".", "p")))
        metrics[name] = Metric(run["c_a"], exact, tolerance)
        dofs, core_seconds = max(dofs, run["dofs"]), core_seconds + run["core_seconds"]
        notes["run"].append(name)
        notes["c_a"].append(run["c_a"])
        notes["exact"].append(exact)
        notes["passes_per_step"].append(run["passes_per_step"])
        curves.append((dim, d_over_h, forcing, ratio, run["c_a"] / exact - 1.0))
    metrics["core_seconds"] = Metric(core_seconds, mode="info", unit="s")
    if out is not None and comm.rank == 0:
        _plot(Path(out), curves)
    return CaseResult(metrics, dofs, notes)


def _plot(out: Path, curves: list) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for dim in (2, 3):
        for forcing, marker in (("penalty", "o"), ("direct", "s")):
            rows = sorted((n, e) for d, n, f, r, e in curves
                          if d == dim and f == forcing and r == 2.0)
            if rows:
                n, e = np.array(rows).T
                ax.plot(n, 100 * e, marker=marker, ls="-" if dim == 2 else "--",
                        label=f"{forcing}, {dim}D")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xscale("log")
    ax.set_xticks([8, 12, 16, 32, 64], ["8", "12", "16", "32", "64"])
    ax.minorticks_off()
    ax.set(xlabel="cells per diameter d/h", ylabel="C_a against potential flow's (%)",
           title="added mass of a particle released from rest")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "added_mass.png", dpi=120)
    plt.close(fig)
