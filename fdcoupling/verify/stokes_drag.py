# SPDX-License-Identifier: MIT
"""Stokes drag and torque of resolved particles with prescribed motion.

``stokes-drag-2d``: a cylinder of radius R1 at the centre of a fixed circular cylinder of
radius R2 (reference README §3, exact): translating at U it feels the drag per unit length
F = 4 pi mu U / (ln(R2/R1) - (R2^2 - R1^2)/(R2^2 + R1^2)); rotating at Omega, the torque
T = 4 pi mu Omega R1^2 R2^2 / (R2^2 - R1^2) (circular Couette flow).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling import PenaltyForcing, RigidBodies
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["exact_2d", "stokes_drag_2d", "stokes_drag_2d_run"]

R1, R2, MU, RHO = 0.25, 1.0, 1.0, 1.0


def exact_2d(u: float, omega: float) -> tuple[float, float]:
    """Exact drag (on the inner cylinder, along -U) and torque (along -Omega)."""
    drag = 4 * np.pi * MU * u / (np.log(R2 / R1) - (R2**2 - R1**2) / (R2**2 + R1**2))
    torque = 4 * np.pi * MU * omega * R1**2 * R2**2 / (R2**2 - R1**2)
    return -drag, -torque


def stokes_drag_2d_run(comm: MPI.Comm, d_over_h: float, *, u: float = 0.0, omega: float = 0.0,
                       forcing_options: dict | None = None, elements: str = "P2/P1",
                       dt: float = 0.05, steady_tol: float = 1e-5, t_max: float = 10.0):
    """March to steady state with the particle's motion prescribed.

    Returns (force_x, torque_z, dofs, steps).
    """
    h = 2 * R1 / d_over_h
    domain = meshing.disk(comm, R2, max(h, 0.1), refinements=[
        meshing.Refinement((0.0, 0.0), 1.5 * R1, h, 0.25)])
    forcing = PenaltyForcing(domain.mesh, **(forcing_options or {}))
    solver = ProjectionSolver(domain, [NoSlip("wall")], density=RHO, viscosity=MU, dt=dt,
                              elements=elements, extra_terms=forcing.terms)
    forcing.attach(solver)
    forcing.check_resolution(np.array([R1]))
    bodies = RigidBodies(np.zeros((1, 3)), np.array([[u, 0.0, 0.0]]),
                         np.array([[0.0, 0.0, omega]]), np.array([R1]))
    previous = None
    while solver.t < t_max - 1e-12:
        forcing.update(bodies)
        solver.step()
        current = np.array([forcing.force[0, 0], forcing.torque[0, 2]])
        if previous is not None:
            scale = np.abs(current).max()
            if np.abs(current - previous).max() < steady_tol * scale * dt:
                break
        previous = current
    return (float(forcing.force[0, 0]), float(forcing.torque[0, 2]), solver.num_dofs,
            solver.step_count)


_LEVELS = {"quick": (8, 16), "full": (8, 16, 32)}


def stokes_drag_2d(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Drag and torque errors against the exact values (acceptance: 2 % at every d/h)."""
    u, omega = 1e-2, 1e-2  # Re = rho U 2 R1 / mu = 0.005
    drag_ref, torque_ref = exact_2d(u, omega)
    metrics, notes, dofs = {}, {"d_over_h": [], "drag_error": [], "torque_error": []}, 0
    for n in _LEVELS[level]:
        fx, _, nd, _ = stokes_drag_2d_run(comm, n, u=u)
        _, tz, _, _ = stokes_drag_2d_run(comm, n, omega=omega)
        metrics[f"drag_dh{n}"] = Metric(fx, drag_ref, 0.02)
        metrics[f"torque_dh{n}"] = Metric(tz, torque_ref, 0.02)
        notes["d_over_h"].append(n)
        notes["drag_error"].append(fx / drag_ref - 1)
        notes["torque_error"].append(tz / torque_ref - 1)
        dofs = max(dofs, nd)
    return CaseResult(metrics, dofs, notes)
