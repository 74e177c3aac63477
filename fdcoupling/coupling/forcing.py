# SPDX-License-Identifier: MIT
"""Direct forcing of the tentative velocity towards the rigid-body motion (DESIGN.md §4).

At every velocity dof x_i near a particle (centre X, velocity U, angular velocity w),

    u~_i = (1 - chi_i) u*_i + chi_i (U + w x (x_i - X)),     f = rho (u~ - u*) / dt,

with chi the solid fraction of :mod:`.indicator`. The force and torque that the forcing
exchanges with the particle are exact integrals of the forced velocity field,

    F = -(rho/dt) int du_h dx = -(rho/dt) sum_i m_i du_i,
    T = -(rho/dt) int (x - X) x du_h dx = -(rho/dt) sum_i (c_i - X m_i) x du_i,

with m_i = int phi_i dx and c_i = int x phi_i dx assembled once (the Lagrange basis
reproduces 1 and x exactly). Only dofs near the particle are touched; as in the penalty
forcing, never the dofs a boundary condition fixes, nor those within a cell size of another
particle's surface (two rigid velocities asked of the same fluid).
"""

from __future__ import annotations

import typing

import numpy as np
from scipy.spatial import cKDTree

from fdcoupling._dolfinx import MPI, PETSc, dolfinx, ufl
from fdcoupling.coupling.indicator import INDICATORS, refuse_under_resolved, solid_fraction
from fdcoupling.coupling.locate import DofLocator
from fdcoupling.errors import InputError

__all__ = ["DirectForcing", "RigidBodies"]


def _numerics(**given) -> list:
    """The given values, each ``None`` replaced by the scene schema's ``[numerics]``
    default of that key (imported here: the scene package imports the coupling)."""
    from fdcoupling.scene.schema import default

    return [default("numerics", k) if v is None else v for k, v in given.items()]


class RigidBodies(typing.NamedTuple):
    """Centres, velocities, angular velocities (n x 3) and radii (n) of the particles."""

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray


class DirectForcing:
    """The explicit fictitious-domain correction, as a pre-projection hook.

    Right only while viscous diffusion over a step stays within a cell (nu dt / h^2 < 1):
    the implicit momentum solve otherwise smears the particle before the correction (a
    measured Stokes drag came out five times too small at nu dt / h^2 = 13). Use
    :class:`~fdcoupling.coupling.penalty.PenaltyForcing` (the default) otherwise.

    Args:
        solver: the fluid solver (its ``u_star`` is corrected in place).
        indicator: ``"sharp"`` or ``"smoothed"``.
        width: half-width of the smoothed band in local mesh sizes.
        min_cells_per_diameter: refuse particles resolved more coarsely than this.

    ``None`` takes the default of the scene schema's ``[numerics]`` key of that meaning
    (``indicator``, ``smoothing_width``).
    """

    def __init__(self, solver, *, indicator: str | None = None, width: float | None = None,
                 min_cells_per_diameter: float = 4.0) -> None:
        indicator, width = _numerics(indicator=indicator, smoothing_width=width)
        if indicator not in INDICATORS:
            raise InputError(f"coupling: indicator must be one of {INDICATORS}, got {indicator!r}")
        if not width > 0:
            raise InputError(f"coupling: width must be positive, got {width}")
        self.solver, self.indicator, self.width = solver, indicator, float(width)
        self.min_cells_per_diameter = min_cells_per_diameter
        V = solver.V
        self.gdim = gdim = solver.gdim
        self.locator = DofLocator(V)
        self.bs = V.dofmap.index_map_bs
        # zeroth and first moments of the scalar basis functions, per block
        v = ufl.TestFunction(V)
        x = ufl.SpatialCoordinate(solver.mesh)
        e0 = dolfinx.fem.Constant(solver.mesh, np.eye(gdim)[0].astype(PETSc.ScalarType))
        forms = [ufl.inner(e0, v) * ufl.dx] + [x[k] * v[0] * ufl.dx for k in range(gdim)]
        moments = []
        for form in forms:
            b = dolfinx.fem.petsc.assemble_vector(dolfinx.fem.form(form))
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            b.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            with b.localForm() as loc:
                moments.append(loc.array.reshape(-1, self.bs)[:, 0].copy())
            b.destroy()
        self.m = moments[0]
        self.c = np.column_stack(moments[1:])
        self.bodies: RigidBodies | None = None
        self.fluid_momentum = None  # rigid-body estimate used by the coupled scheme
        self.force = np.zeros((0, 3))
        self.torque = np.zeros((0, 3))
        self.forced_dofs = 0
        self._free = ~solver.prescribed_velocity_dofs()

    def terms(self, u, v):
        """No extra momentum terms (the correction acts after the momentum solve)."""
        return None, None

    def attach(self, solver) -> None:
        """Run as the solver's pre-projection hook."""
        solver.pre_projection_hooks.append(self)

    def update(self, bodies: RigidBodies) -> None:
        """The particle state to force towards in the next step."""
        self.bodies = bodies

    def check_resolution(self, radius: np.ndarray) -> None:
        """Refuse particles with fewer than ``min_cells_per_diameter`` cells per diameter."""
        refuse_under_resolved(radius, self.locator.h_min, self.min_cells_per_diameter,
                              f"direct ({self.indicator})")

    def __call__(self, solver) -> None:
        """Correct ``solver.u_star`` inside the particles; store force and torque."""
        bodies = self.bodies
        n = 0 if bodies is None else len(bodies.radius)
        force, torque = np.zeros((n, 3)), np.zeros((n, 3))
        if n:
            u = solver.u_star.x.array.reshape(-1, self.bs)
            pts, h = self.locator.points, self.locator.h
            owned = self.locator.num_owned
            gdim = self.gdim
            margin = self.width * float(h.max()) if self.indicator == "smoothed" else 0.0
            # all particles at once: the dofs near each, as one array (owner: whose)
            idx, owner = self.locator.near(bodies.x, bodies.radius + margin)
            X = bodies.x[owner, :gdim]
            rel = pts[idx] - X
            chi = solid_fraction(np.linalg.norm(rel, axis=1), bodies.radius[owner], h[idx],
                                 self.indicator, self.width)
            chi *= self._free[idx]
            if n > 1:  # leave out the dofs within a cell of another particle's surface
                near_d, nearest = cKDTree(bodies.x[:, :gdim]).query(pts[idx], k=2)
                other = (nearest[:, 0] == owner).astype(int)
                rows = np.arange(len(idx))
                gap = near_d[rows, other] - bodies.radius[nearest[rows, other]]
                chi *= gap > h[idx]
            w = bodies.omega[owner]
            if gdim == 2:
                rigid = bodies.v[owner, :2] + w[:, 2:3] * np.column_stack([-rel[:, 1], rel[:, 0]])
            else:
                rigid = bodies.v[owner] + np.cross(w, rel)
            du = chi[:, None] * (rigid - u[idx])
            np.add.at(u, idx, du)
            mine = idx < owned
            forced = int(np.count_nonzero(chi[mine]))
            du_o, idx_o, own_o = du[mine], idx[mine], owner[mine]
            m = self.m[idx_o]
            np.add.at(force[:, :gdim], own_o, m[:, None] * du_o)
            arm = self.c[idx_o] - X[mine] * m[:, None]
            if gdim == 2:
                np.add.at(torque[:, 2], own_o, arm[:, 0] * du_o[:, 1] - arm[:, 1] * du_o[:, 0])
            else:
                np.add.at(torque, own_o, np.cross(arm, du_o))
            solver.u_star.x.scatter_forward()
            self.forced_dofs = solver.comm.allreduce(forced, op=MPI.SUM)
        scale = -solver.density / solver.dt
        self.force = solver.comm.allreduce(force, op=MPI.SUM) * scale
        self.torque = solver.comm.allreduce(torque, op=MPI.SUM) * scale
