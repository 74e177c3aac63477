# SPDX-License-Identifier: MIT
"""``vans-mms``: the volume-averaged Navier–Stokes solver (model A) against a manufactured
solution with a variable fluid fraction.

On the unit square, eps = 1 - 0.3 exp(-|x - (1/2, 1/2)|^2 / 0.1) (0.7 at the centre),
eps u = (sin(pi x) cos(pi y), -cos(pi x) sin(pi y)) (so div(eps u) = 0 exactly) and
p = cos(pi x) cos(pi y) are steady; the body force f = rho eps (u . grad) u + eps grad p
- div(eps mu grad u) makes them a solution. The exact velocity is imposed on the boundary
and the run starts from the exact fields. The velocity L2 error must fall with the mesh
size at the element's order: O(h^3) for P2/P1 and O(h^2) for P1/P1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI, PETSc, dolfinx, ufl
from fdcoupling.fluid import ProjectionSolver, Velocity, VolumeAveraging
from fdcoupling.verify.report import CaseResult, Metric
from fdcoupling.verify.taylor_green import observed_order

__all__ = ["vans_error", "vans_mms"]

_PI = np.pi
RHO, MU = 1.0, 0.05


def _eps(x, exp):
    return 1.0 - 0.3 * exp(-((x[0] - 0.5) ** 2 + (x[1] - 0.5) ** 2) / 0.1)


def _u_exact(x):
    eps = _eps(x, np.exp)
    return np.vstack([np.sin(_PI * x[0]) * np.cos(_PI * x[1]) / eps,
                      -np.cos(_PI * x[0]) * np.sin(_PI * x[1]) / eps])


def _exact_ufl(mesh):
    x = ufl.SpatialCoordinate(mesh)
    eps = _eps(x, ufl.exp)
    u = ufl.as_vector([ufl.sin(_PI * x[0]) * ufl.cos(_PI * x[1]),
                       -ufl.cos(_PI * x[0]) * ufl.sin(_PI * x[1])]) / eps
    p = ufl.cos(_PI * x[0]) * ufl.cos(_PI * x[1])
    force = (RHO * eps * ufl.dot(ufl.grad(u), u) + eps * ufl.grad(p)
             - ufl.div(eps * MU * ufl.grad(u)))
    return eps, u, p, force


def vans_error(comm: MPI.Comm, n: int, *, elements: str = "P2/P1", dt: float = 0.02,
               t_end: float = 0.4) -> tuple[float, int]:
    """Velocity L2 error at ``t_end`` on an unstructured mesh of size 1/n; (error, dofs)."""
    domain = meshing.box(comm, (0.0, 0.0), (1.0, 1.0), h=1.0 / n)
    eps, u_ex, p_ex, force = _exact_ufl(domain.mesh)
    bcs = [Velocity(name, lambda x, t: _u_exact(x), time_dependent=False)
           for name in domain.boundary_names]
    solver = ProjectionSolver(domain, bcs, density=RHO, viscosity=MU, dt=dt, elements=elements,
                              body_force=force, volume_averaging=VolumeAveraging(eps))
    p0 = dolfinx.fem.Function(solver.Q)
    p0.interpolate(dolfinx.fem.Expression(p_ex, solver.Q.element.interpolation_points))
    solver.set_initial(u0=_u_exact, p0=p0, u_prev=_u_exact)
    for _ in range(int(round(t_end / dt))):
        solver.step()
    e = solver.u - u_ex
    form = dolfinx.fem.form(ufl.inner(e, e) * ufl.dx(metadata={"quadrature_degree": 8}),
                            dtype=PETSc.ScalarType)
    error = np.sqrt(comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM))
    return float(error), solver.num_dofs


#: level -> mesh sizes 1/n
_LEVELS = {"quick": (8, 16), "full": (8, 16, 32)}
#: the element pairs and the order each must reach (theory: k + 1 for P_k velocities)
_ORDERS = {"P2/P1": 3.0, "P1/P1": 2.0}


def vans_mms(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Observed spatial orders of the VANS solver with a variable fluid fraction."""
    sizes = _LEVELS[level]
    metrics, notes, dofs = {}, {"n": list(sizes)}, 0
    for elements, order in _ORDERS.items():
        errors = []
        for n in sizes:
            err, nd = vans_error(comm, n, elements=elements)
            errors.append(err)
            dofs = max(dofs, nd)
        key = elements.replace("/", "")
        notes[f"errors_{key}"] = errors
        # the order of the finest pair, within 0.3 of the theory (unstructured meshes)
        metrics[f"order_space_{key}"] = Metric(
            observed_order(1.0 / np.asarray(sizes[-2:]), errors[-2:]),
            [order - 0.3, order + 1.0], mode="range")
    return CaseResult(metrics, dofs, notes)
