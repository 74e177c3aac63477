# SPDX-License-Identifier: MIT
"""Implicit penalty (Brinkman) forcing: the momentum step solves

    ... + kappa chi (u* - U_p) = ...,     kappa = penalty * max(rho / dt, mu / h_min^2),

with chi the solid fraction at the quadrature points (sharp: sub-cell quadrature of the
indicator; smoothed: regularised Heaviside, :mod:`.indicator`). Unlike direct forcing
after the implicit solve, it holds no-slip inside the solve, so it stays right when
viscous diffusion over one step spans several cells (nu dt / h^2 >> 1, Stokes regimes).
The force on particle p is F_p = int kappa chi_p (u* - U_p) dx, its torque likewise,
by quadrature over the cells near it only.
"""

from __future__ import annotations

import basix
import basix.ufl
import numpy as np
from scipy.spatial import cKDTree

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.forcing import RigidBodies
from fdcoupling.coupling.indicator import INDICATORS, refuse_under_resolved, solid_fraction
from fdcoupling.errors import InputError

__all__ = ["PenaltyForcing"]


class PenaltyForcing:
    """Brinkman penalty between the fluid and rigid particles.

    Create it *before* the fluid solver and pass :meth:`terms` as the solver's
    ``extra_terms``; call :meth:`attach` with the solver, :meth:`update` with the particle
    state before each fluid step. After the step, ``force`` and ``torque`` hold the result.

    Args:
        mesh: the fluid mesh.
        indicator: ``"sharp"`` or ``"smoothed"``.
        width: smoothed band half-width in local mesh sizes.
        quadrature_degree: degree of the quadrature carrying the indicator (sub-cell
            resolution of the sharp indicator).
        penalty: kappa relative to max(rho / dt, mu / h_min^2).
        retraction: the indicator's surface sits at R - retraction * h (h the local cell
            size): the continuous velocity carries the penalty about that far outside the
            quadrature points, and the retraction compensates it (as in Breugem 2012).
            The default 0.15 was fitted to the drag of the 2D translating cylinder
            (``stokes-drag-2d``, sharp indicator, P2/P1, degree 6, d/h = 8-32: -20 % ... +6 %
            without it, within 0.6 % with it); the torque and the 3D cases check it.
        min_cells_per_diameter: refuse particles resolved more coarsely than this.
    """

    def __init__(self, mesh, *, indicator: str = "sharp", width: float = 0.5,
                 quadrature_degree: int = 6, penalty: float = 1e4, retraction: float = 0.15,
                 min_cells_per_diameter: float = 4.0) -> None:
        if indicator not in INDICATORS:
            raise InputError(f"coupling: indicator must be one of {INDICATORS}, got {indicator!r}")
        if not penalty > 0 or not width > 0:
            raise InputError("coupling: penalty and width must be positive")
        self.mesh, self.indicator, self.width = mesh, indicator, float(width)
        self.penalty, self.min_cells_per_diameter = float(penalty), min_cells_per_diameter
        self.retraction = float(retraction)
        self.gdim = gdim = mesh.geometry.dim
        cell = mesh.basix_cell()
        self.degree = quadrature_degree
        pts, wts = basix.make_quadrature(cell, quadrature_degree)
        self.nq = len(wts)
        qs = basix.ufl.quadrature_element(cell, value_shape=(), degree=quadrature_degree)
        qv = basix.ufl.quadrature_element(cell, value_shape=(gdim,), degree=quadrature_degree)
        self.chi = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, qs))  # kappa chi
        self.chi_u = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, qv))  # kappa chi U
        tdim = mesh.topology.dim
        imap = mesh.topology.index_map(tdim)
        ncells = imap.size_local + imap.num_ghosts
        self.num_owned_cells = imap.size_local
        cells = np.arange(ncells, dtype=np.int32)
        x = ufl.SpatialCoordinate(mesh)
        self.qx = dolfinx.fem.Expression(x, pts).eval(mesh, cells).reshape(ncells, self.nq, gdim)
        detj = dolfinx.fem.Expression(abs(ufl.JacobianDeterminant(mesh)), pts).eval(mesh, cells)
        self.qw = detj.reshape(ncells, self.nq) * wts[None, :]
        self.h = mesh.h(tdim, cells)
        self.h_min = mesh.comm.allreduce(float(self.h.min()) if ncells else np.inf, op=MPI.MIN)
        mid = self.qx.mean(axis=1)
        self.tree = cKDTree(mid)
        self.h_max = float(self.h.max()) if ncells else 0.0
        self._dofs = self.chi.function_space.dofmap.list  # (ncells, nq)
        self._points = pts
        self._touched = np.empty(0, dtype=np.int64)
        self._near: list[np.ndarray] = []
        self.kappa = 0.0
        self.force = np.zeros((0, 3))
        self.torque = np.zeros((0, 3))
        self.bodies: RigidBodies | None = None
        self.fluid_momentum = self.fluid_angular_momentum = None

    def measure(self):
        return ufl.dx(domain=self.mesh, metadata={"quadrature_degree": self.degree})

    def terms(self, u, v):
        """The solver's ``extra_terms``: kappa chi u . v on the left, kappa chi U . v on the right."""
        dx = self.measure()
        return self.chi * ufl.inner(u, v) * dx, ufl.inner(self.chi_u, v) * dx

    def attach(self, solver) -> None:
        """Bind to the solver: penalty scale from its dt, force after each momentum solve."""
        self.solver = solver
        self.kappa = self.penalty * max(solver.density / solver.dt,
                                        solver.viscosity / self.h_min**2)
        self._u_at_q = dolfinx.fem.Expression(solver.u_star, self._points)
        solver.pre_projection_hooks.append(self._measure_force)

    def check_resolution(self, radius: np.ndarray) -> None:
        """Refuse particles with fewer than ``min_cells_per_diameter`` cells per diameter."""
        refuse_under_resolved(radius, self.h_min, self.min_cells_per_diameter,
                              "penalty")

    def _rigid(self, p: int, rel: np.ndarray) -> np.ndarray:
        b = self.bodies
        if self.gdim == 2:
            w = b.omega[p, 2]
            return b.v[p, :2] + w * np.stack([-rel[..., 1], rel[..., 0]], axis=-1)
        return b.v[p] + np.cross(b.omega[p], rel)

    def _fraction(self, rel: np.ndarray, radius: float, cells: np.ndarray) -> np.ndarray:
        h = self.h[cells][:, None]
        return solid_fraction(np.linalg.norm(rel, axis=2), radius - self.retraction * h, h,
                              self.indicator, self.width)

    def update(self, bodies: RigidBodies) -> None:
        """Set kappa chi and kappa chi U at the quadrature points near the particles."""
        self.bodies = bodies
        chi = self.chi.x.array
        chi_u = self.chi_u.x.array.reshape(-1, self.gdim)
        chi[self._touched] = 0.0
        chi_u[self._touched] = 0.0
        margin = self.h_max * (1.0 + (self.width if self.indicator == "smoothed" else 0.0))
        touched, self._near, self._fractions = [], [], []
        for p in range(len(bodies.radius)):
            X = bodies.x[p, : self.gdim]
            R = float(bodies.radius[p])
            cells = np.asarray(self.tree.query_ball_point(X, R + margin), dtype=np.int32)
            rel = self.qx[cells] - X
            frac = self._fraction(rel, R, cells)
            self._near.append(cells)
            self._fractions.append(frac)  # reused when the force is measured
            if not len(cells):
                continue
            dofs = self._dofs[cells]
            chi[dofs] = np.minimum(chi[dofs] + self.kappa * frac, self.kappa)
            chi_u[dofs] += self.kappa * frac[..., None] * self._rigid(p, rel)
            touched.append(dofs.ravel())
        self._touched = np.concatenate(touched) if touched else np.empty(0, np.int64)

    def _measure_force(self, solver) -> None:
        b = self.bodies
        n = 0 if b is None else len(b.radius)
        force, torque = np.zeros((n, 3)), np.zeros((n, 3))
        momentum, angular = np.zeros((n, 3)), np.zeros((n, 3))
        for p in range(n):
            owned = self._near[p] < self.num_owned_cells
            cells, frac = self._near[p][owned], self._fractions[p][owned]
            if not len(cells):
                continue
            rel = self.qx[cells] - b.x[p, : self.gdim]
            u = self._u_at_q.eval(self.mesh, cells).reshape(len(cells), self.nq, self.gdim)
            # the fluid feels -kappa chi (u - U); the particle the opposite
            density = self.kappa * frac[..., None] * (u - self._rigid(p, rel))
            wts = self.qw[cells][..., None]
            force[p, : self.gdim] = (density * wts).sum(axis=(0, 1))
            # momentum of the fluid the penalty holds (the indicator's volume, band included)
            mom = solver.density * frac[..., None] * u * wts
            momentum[p, : self.gdim] = mom.sum(axis=(0, 1))
            if self.gdim == 2:
                torque[p, 2] = np.sum((rel[..., 0] * density[..., 1]
                                       - rel[..., 1] * density[..., 0]) * wts[..., 0])
                angular[p, 2] = np.sum(rel[..., 0] * mom[..., 1] - rel[..., 1] * mom[..., 0])
            else:
                torque[p] = (np.cross(rel, density) * wts).sum(axis=(0, 1))
                angular[p] = np.cross(rel, mom).sum(axis=(0, 1))
        self.force = solver.comm.allreduce(force, op=MPI.SUM)
        self.torque = solver.comm.allreduce(torque, op=MPI.SUM)
        #: momentum and angular momentum of the fluid inside each particle (u* at the
        #: quadrature points, weighted by the indicator)
        self.fluid_momentum = solver.comm.allreduce(momentum, op=MPI.SUM)
        self.fluid_angular_momentum = solver.comm.allreduce(angular, op=MPI.SUM)

