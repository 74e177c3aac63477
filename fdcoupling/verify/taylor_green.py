# SPDX-License-Identifier: MIT
"""2D Taylor–Green vortex: observed convergence orders of the projection scheme.

On the unit square, u = (-cos(pi x) sin(pi y), sin(pi x) cos(pi y)) F(t) and
p = -(cos(2 pi x) + cos(2 pi y)) F(t)^2 / 4 with F(t) = exp(-2 pi^2 nu t) solve the
Navier–Stokes equations (rho = 1); the exact velocity is imposed on the whole boundary.
Theory of the scheme (BDF2 incremental pressure correction, Guermond, Minev & Shen 2006):
velocity L2 error O(h^{k+1}) in space for P_k velocities, O(dt^2) in time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI, PETSc, dolfinx, ufl
from fdcoupling.fluid import ProjectionSolver, Velocity
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["observed_order", "taylor_green", "taylor_green_error"]

_PI = np.pi


def _u_exact(x, t, nu):
    f = np.exp(-2 * _PI**2 * nu * t)
    return np.vstack([-np.cos(_PI * x[0]) * np.sin(_PI * x[1]) * f,
                      np.sin(_PI * x[0]) * np.cos(_PI * x[1]) * f])


def _p_exact(x, t, nu):
    return -0.25 * (np.cos(2 * _PI * x[0]) + np.cos(2 * _PI * x[1])) * np.exp(-4 * _PI**2 * nu * t)


def taylor_green_error(comm: MPI.Comm, n: int, dt: float, t_end: float, *, nu: float,
                       elements: str = "P2/P1", structured: bool = False) -> tuple[float, int]:
    """Velocity L2 error at ``t_end`` on a mesh of size 1/n; returns (error, dofs).

    The mesh is unstructured by default: structured right-diagonal meshes show
    superconvergence of P2 that would hide the order a user's mesh gets.
    """
    if structured:
        domain = meshing.box(comm, (0.0, 0.0), (1.0, 1.0), (n, n))
    else:
        domain = meshing.box(comm, (0.0, 0.0), (1.0, 1.0), h=1.0 / n)
    bcs = [Velocity(name, lambda x, t: _u_exact(x, t, nu)) for name in domain.boundary_names]
    solver = ProjectionSolver(domain, bcs, density=1.0, viscosity=nu, dt=dt, elements=elements)
    solver.set_initial(u0=lambda x: _u_exact(x, 0.0, nu), p0=lambda x: _p_exact(x, 0.0, nu),
                       u_prev=lambda x: _u_exact(x, -dt, nu))
    for _ in range(int(round(t_end / dt))):
        solver.step()
    x = ufl.SpatialCoordinate(domain.mesh)
    f = ufl.exp(-2 * _PI**2 * nu * solver.t)
    u_ex = ufl.as_vector([-ufl.cos(_PI * x[0]) * ufl.sin(_PI * x[1]) * f,
                          ufl.sin(_PI * x[0]) * ufl.cos(_PI * x[1]) * f])
    e = solver.u - u_ex
    form = dolfinx.fem.form(ufl.inner(e, e) * ufl.dx(metadata={"quadrature_degree": 8}),
                            dtype=PETSc.ScalarType)
    err2 = comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)
    return float(np.sqrt(err2)), solver.num_dofs


def observed_order(sizes, errors) -> float:
    """Least-squares slope of log(error) against log(size)."""
    return float(np.polyfit(np.log(sizes), np.log(errors), 1)[0])


#: level -> (space: {pair: meshes}, dt for space, t_end space; time: mesh, dts, t_end)
_LEVELS = {
    "quick": ({"P2/P1": (8, 16), "P1/P1": (16, 32)}, 0.001, 0.1, 40, (0.05, 0.025), 1.0),
    "full": ({"P2/P1": (8, 16, 32), "P1/P1": (16, 32, 64)}, 0.001, 0.1, 64,
             (0.05, 0.025, 0.0125, 0.00625), 1.0),
}
#: viscosity of the space and time studies: nu = 0.1 keeps both the convection and the
#: decay of the vortex significant over the run.
_NU = 0.1
_THEORY = {"P2/P1": 3.0, "P1/P1": 2.0}


def taylor_green(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Observed orders in space (P2/P1, P1/P1) and time, within 0.3 of the theory.

    The observed order is that of the two finest runs; all errors are in the notes.
    """
    space, dt_space, t_space, n_time, dts, t_time = _LEVELS[level]
    metrics, notes, dofs = {}, {}, 0
    for pair, meshes in space.items():
        errs = []
        for n in meshes:
            err, nd = taylor_green_error(comm, n, dt_space, t_space, nu=_NU, elements=pair)
            errs.append(err)
            dofs = max(dofs, nd)
        key = pair.replace("/", "")
        order = observed_order(1.0 / np.asarray(meshes[-2:]), errs[-2:])
        metrics[f"order_space_{key}"] = Metric(order, _THEORY[pair], 0.3, mode="abs")
        notes[f"space_{key}"] = {"n": list(meshes), "errors": errs}
    errs = []
    for dt in dts:
        err, nd = taylor_green_error(comm, n_time, dt, t_time, nu=_NU, elements="P2/P1")
        errs.append(err)
        dofs = max(dofs, nd)
    order = observed_order(np.asarray(dts[-2:]), errs[-2:])
    metrics["order_time"] = Metric(order, 2.0, 0.3, mode="abs")
    notes["time"] = {"n": n_time, "dt": list(dts), "errors": errs}
    return CaseResult(metrics, dofs, notes)
