# SPDX-License-Identifier: MIT
"""Implicit penalty (Brinkman) forcing: the momentum step solves

    ... + kappa chi (u* - U_p) = ...,     kappa = penalty * max(rho / dt, mu / h_min^2),

with chi the solid fraction at the quadrature points (sharp: sub-cell quadrature of the
indicator; smoothed: regularised Heaviside, :mod:`.indicator`). Unlike direct forcing
after the implicit solve, it holds no-slip inside the solve, so it stays right when
viscous diffusion over one step spans several cells (nu dt / h^2 >> 1, Stokes regimes).
The force on particle p is F_p = int kappa chi_p (u* - U_p) dx, its torque likewise,
by quadrature over the cells near it only.

chi is zero in the cells that hold a prescribed boundary velocity and in the cells within
a cell size of another particle: one cell cannot carry two velocities, and forcing it to
makes the force grow with kappa (a disk 0.02 d from a wall blew up in three steps). The gap
flow below the mesh size is not resolved either way.
"""

from __future__ import annotations

import basix
import basix.ufl
import numpy as np
from scipy.spatial import cKDTree

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.base import (
    INDICATOR,
    INDICATORS,
    MIN_CELLS_PER_DIAMETER,
    PENALTY,
    QUADRATURE_DEGREE,
    SMOOTHING_WIDTH,
    Neighbours,
    RigidBodies,
    add_moments,
    rigid_velocity,
    scatter_add,
    sum_over_ranks,
)
from fdcoupling.coupling.resolved.indicator import refuse_under_resolved, solid_fraction
from fdcoupling.coupling.resolved.locate import (
    ball_members,
    local_cell_size,
    smallest_cell_inside,
)
from fdcoupling.errors import InputError
from fdcoupling.fluid.components import componentwise
from fdcoupling.meshing import cell_sizes, finest_cell_size

__all__ = ["RETRACTION", "PenaltyForcing"]

#: the indicator's surface sits this many local cell sizes inside the particle
RETRACTION = 0.15


def _sum_rows(row: np.ndarray, count: int, values: np.ndarray) -> np.ndarray:
    """The rows of ``values`` summed into ``count`` rows by their index ``row``."""
    total = np.zeros((count, values[0].size))
    scatter_add(total, row, values.reshape(len(values), -1))
    return total.reshape((count,) + values.shape[1:])


class PenaltyForcing:
    """Brinkman penalty between the fluid and rigid particles.

    Create it *before* the fluid solver and pass :meth:`terms` as the solver's
    ``extra_terms``. A coupled step (:class:`~fdcoupling.coupling.CoupledStep`) then drives
    it through the :class:`~fdcoupling.coupling.base.Forcing` protocol; for particles with
    a prescribed motion, ``attach(solver, prescribed=True)`` and call :meth:`update` before
    each ``solver.step()``: ``force`` and ``torque`` then hold the result.

    Args:
        mesh: the fluid mesh.
        indicator: ``"sharp"`` or ``"smoothed"``.
        width: smoothed band half-width in local mesh sizes.
        quadrature_degree: degree of the quadrature carrying the indicator (sub-cell
            resolution of the sharp indicator); default 6 in 2D, 4 in 3D.
        penalty: kappa relative to max(rho / dt, mu / h_min^2).
        retraction: the indicator's surface sits at R - retraction * h (h the local cell
            size): the continuous velocity carries the penalty about that far outside the
            quadrature points, and the retraction compensates it (as in Breugem 2012).
            The default was fitted to the drag of the 2D translating cylinder
            (``stokes-drag-2d``; docs/verification.md); the torque and the 3D cases check it.
        min_cells_per_diameter: refuse particles resolved more coarsely than this.
    """

    def __init__(self, mesh, *, indicator: str = INDICATOR, width: float = SMOOTHING_WIDTH,
                 quadrature_degree: int | None = None, penalty: float = PENALTY,
                 retraction: float = RETRACTION,
                 min_cells_per_diameter: float = MIN_CELLS_PER_DIAMETER) -> None:
        gdim = mesh.geometry.dim
        quadrature_degree = quadrature_degree or QUADRATURE_DEGREE[gdim]
        if indicator not in INDICATORS:
            raise InputError(f"coupling: indicator must be one of {INDICATORS}, got {indicator!r}")
        if not penalty > 0 or not width > 0:
            raise InputError("coupling: penalty and width must be positive")
        self.mesh, self.indicator, self.width = mesh, indicator, float(width)
        self.penalty, self.min_cells_per_diameter = float(penalty), min_cells_per_diameter
        self.retraction = float(retraction)
        self.gdim = gdim
        cell = mesh.basix_cell()
        self.degree = quadrature_degree
        pts, wts = basix.make_quadrature(cell, quadrature_degree)
        self.nq = len(wts)
        qs = basix.ufl.quadrature_element(cell, value_shape=(), degree=quadrature_degree)
        qv = basix.ufl.quadrature_element(cell, value_shape=(gdim,), degree=quadrature_degree)
        self.chi = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, qs))  # kappa chi
        self.chi_u = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, qv))  # kappa chi U
        imap = mesh.topology.index_map(mesh.topology.dim)
        ncells = imap.size_local + imap.num_ghosts
        self.num_owned_cells = imap.size_local
        cells = np.arange(ncells, dtype=np.int32)
        x = ufl.SpatialCoordinate(mesh)
        self.qx = dolfinx.fem.Expression(x, pts).eval(mesh, cells).reshape(ncells, self.nq, gdim)
        detj = dolfinx.fem.Expression(abs(ufl.JacobianDeterminant(mesh)), pts).eval(mesh, cells)
        self.qw = detj.reshape(ncells, self.nq) * wts[None, :]
        self.h = cell_sizes(mesh)
        self.h_min = finest_cell_size(mesh)
        self.midpoints = mid = self.qx.mean(axis=1)
        # each cell's farthest quadrature point from its midpoint: a cell whose midpoint
        # lies farther than that outside the indicator's support carries nothing
        self._reach = np.linalg.norm(self.qx - mid[:, None, :], axis=2).max(axis=1, initial=0.0)
        self.tree = cKDTree(mid)
        self.h_max = float(self.h.max()) if ncells else 0.0
        self._dofs = self.chi.function_space.dofmap.list  # (ncells, nq)
        self._points = pts
        self._touched = np.empty(0, dtype=np.int64)
        self._cells = self._owner = np.empty(0, np.int64)
        self.kappa = 0.0
        self.solver = None
        self.force = np.zeros((0, 3))
        self.torque = np.zeros((0, 3))
        self.bodies: RigidBodies | None = None
        self.cell_size = self.resolution = np.zeros(0)
        self._sums = [np.zeros((0, 3))] * 4  # this rank's force, torque, momentum changes
        self._free = np.ones(ncells)  # cells free of prescribed velocities (set by attach)

    def dx(self):
        """The integration measure carrying the indicator (its quadrature degree)."""
        return ufl.dx(domain=self.mesh, metadata={"quadrature_degree": self.degree})

    @componentwise
    def terms(self, u, v):
        """The solver's ``extra_terms``: kappa chi u.v on the left, kappa chi U.v on the right
        (the left acts on each velocity component alike)."""
        dx = self.dx()
        return self.chi * ufl.inner(u, v) * dx, ufl.inner(self.chi_u, v) * dx

    def attach(self, solver, *, prescribed: bool = False) -> None:
        """Bind to the solver: the penalty scale from its dt, the fields to measure.
        ``prescribed``: the particles' motion is given (no coupled step): measure force and
        torque in every ``solver.step()``, as a pre-projection hook."""
        self.solver = solver
        self.kappa = self.penalty * max(solver.density / solver.dt,
                                        solver.viscosity / self.h_min**2)
        self._u_at_q = dolfinx.fem.Expression(solver.u_star, self._points)
        self._u_new_at_q = dolfinx.fem.Expression(solver.u, self._points)
        self._grad_u_at_q = dolfinx.fem.Expression(ufl.grad(solver.u), self._points)
        self._u_old_at_q = dolfinx.fem.Expression(solver.u_n, self._points)
        # no forcing in the cells that hold a prescribed velocity dof: a particle next to
        # a wall would ask one cell to carry both the wall's and the particle's velocity
        # (penalty locking: the force then grows with kappa, not with the viscosity)
        self._free = (~solver.prescribed_velocity_cells()).astype(float)
        if prescribed:
            solver.pre_projection_hooks.append(self)

    def check_resolution(self, centres: np.ndarray, radius: np.ndarray) -> None:
        """Refuse particles with fewer than ``min_cells_per_diameter`` cells per diameter
        where they are (the finest cell under each: a refined zone elsewhere does not
        count; collective)."""
        size = local_cell_size(self.mesh, centres, radius, cells=(self.tree, self.h))
        refuse_under_resolved(radius, size, self.min_cells_per_diameter, "penalty")

    def _rigid(self, owner: np.ndarray, rel: np.ndarray) -> np.ndarray:
        """Rigid-body velocity U + omega x r at the points ``rel`` of particles ``owner``."""
        b = self.bodies
        return rigid_velocity(b.v[owner][:, None, :], b.omega[owner][:, None, :], rel)

    def update(self, bodies: RigidBodies, neighbours: Neighbours | None = None) -> None:
        """Set kappa chi and kappa chi U at the quadrature points near the particles.

        All particles at once: one k-d tree query for every centre, then the cells near
        every particle as one array (``owner`` says whose they are). ``neighbours``: the
        particles' k-d tree of this step (built here when not given).
        """
        self.bodies = bodies
        chi = self.chi.x.array
        chi_u = self.chi_u.x.array.reshape(-1, self.gdim)
        chi[self._touched] = 0.0
        chi_u[self._touched] = 0.0
        margin = self.h_max * (1.0 + (self.width if self.indicator == "smoothed" else 0.0))
        n = len(bodies.radius)
        centres = bodies.x[:, : self.gdim]
        cells, owner = ball_members(self.tree, centres, bodies.radius + margin)
        # the ball (its margin the coarsest cell) is mostly cells no point of which the
        # indicator reaches: keep those whose midpoint is within its support (the retracted
        # radius, plus the smoothing band) and their own reach, before the per-point work
        h = self.h[cells]
        support = bodies.radius[owner] - self.retraction * h + self._reach[cells] + (
            self.width * h if self.indicator == "smoothed" else 0.0)
        near = np.linalg.norm(self.midpoints[cells] - centres[owner], axis=1) < (
            support * (1.0 + 1e-9))
        cells, owner = cells[near].astype(np.int32), owner[near]  # int32: Expression.eval
        rel = self.qx[cells] - centres[owner][:, None, :]
        h = self.h[cells][:, None]
        radius = bodies.radius[owner][:, None] - self.retraction * h
        frac = solid_fraction(np.linalg.norm(rel, axis=2), radius, h, self.indicator,
                              self.width) * self._free[cells][:, None]
        if n > 1:
            if neighbours is None:
                neighbours = Neighbours(centres, bodies.radius)
            frac *= neighbours.apart(self.midpoints[cells], owner, self.h[cells])[:, None]
        # only the cells the indicator reaches carry anything: the ball's outer shell of
        # zeros (about half its cells) is dropped before the sums
        forced = frac.any(axis=1)
        cells, owner, frac, rel = cells[forced], owner[forced], frac[forced], rel[forced]
        # per particle, the smallest cell carrying its forcing, and its resolution (all
        # ranks; inf: none)
        sizes = np.full((2, n), np.inf)
        np.minimum.at(sizes[0], owner, self.h[cells])
        # over owned and ghost cells: a ghost has its owner's size, the MIN is the same
        sizes[1] = smallest_cell_inside(self.tree, self.h, centres, bodies.radius)
        self.mesh.comm.Allreduce(MPI.IN_PLACE, sizes, op=MPI.MIN)
        self.cell_size, self.resolution = sizes
        # the rigid velocity at the points, kept for the step's force and momentum sums
        rigid = self._rigid(owner, rel)
        self._cells, self._owner, self._frac, self._rel = cells, owner, frac, rel
        self._rigid_q = rigid
        # a cell near two particles appears twice: sum its rows first, then add once
        weight, moving = self.kappa * frac, self.kappa * frac[..., None] * rigid
        shared, row = np.unique(cells, return_inverse=True)
        if len(shared) < len(cells):
            weight, moving = (_sum_rows(row, len(shared), w) for w in (weight, moving))
            cells = shared  # the rows now follow the sorted cells
        dofs = self._dofs[cells]
        chi[dofs] += weight
        np.minimum(chi, self.kappa, out=chi)
        chi_u[dofs] += moving
        self._touched = dofs.ravel()

    @property
    def forced_cells(self) -> int:
        """This rank's owned cells the indicator reaches (a cell near two particles counts
        twice): what the forcing's cost follows."""
        return int(np.count_nonzero(self._cells < self.num_owned_cells))

    def measure(self, solver) -> None:
        """This rank's share of the force and torque of the penalty on each particle:
        F_p = int kappa chi_p (u* - U_p) dx over the owned cells near it."""
        b = self.bodies
        n = 0 if b is None else len(b.radius)
        force, torque = np.zeros((n, 3)), np.zeros((n, 3))
        keep = self._cells < self.num_owned_cells if n else np.zeros(0, bool)
        if keep.any():
            cells, owner = self._cells[keep], self._owner[keep]
            frac, rel = self._frac[keep], self._rel[keep]
            u = self._u_at_q.eval(self.mesh, cells).reshape(len(cells), self.nq, self.gdim)
            # the fluid feels -kappa chi (u - U); the particle the opposite
            density = (self.kappa * frac * self.qw[cells])[..., None] * (u - self._rigid_q[keep])
            scatter_add(force[:, :self.gdim], owner, density.sum(axis=1))
            add_moments(torque, owner, rel, density)
        zero = np.zeros((n, 3))
        self._sums = [force, torque, zero, zero]

    def __call__(self, solver) -> None:
        """As a pre-projection hook of ``solver.step()`` (a prescribed particle motion):
        :meth:`measure` and :meth:`reduce`."""
        self.measure(solver)
        self.reduce()

    def reduce(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sum force, torque and the momentum changes over the ranks in one collective."""
        force, torque, change, angular = sum_over_ranks(self.mesh.comm, *self._sums)
        self.force, self.torque = force, torque
        return force, torque, change, angular

    def momentum_change(self, before: RigidBodies | None = None) -> None:
        """This rank's share of the change over the step of the momentum and angular
        momentum of the fluid inside each particle (after the projection), by Reynolds'
        transport theorem for the region moving rigidly with U_p = U + w x r:

            dP/dt = rho int chi (du/dt + (U_p . grad) u),

        du/dt = (u^{n+1} - u^n) / dt on the quadrature points of the step, weighted by the
        step's indicator (so cells that enter or leave a particle, as the pair rule switches
        them, add no jump); the advective part is the flux of momentum through the moving
        surface. The torque's counterpart adds int (w x r) x rho u. Kept multiplied by dt;
        ``before`` is not needed (the fluid's own history is)."""
        b, solver = self.bodies, self.solver
        n = 0 if b is None else len(b.radius)
        change, angular = np.zeros((n, 3)), np.zeros((n, 3))
        keep = self._cells < self.num_owned_cells if n else np.zeros(0, bool)
        if keep.any():
            cells, owner = self._cells[keep], self._owner[keep]
            g, rel = self.gdim, self._rel[keep]
            shape = (len(cells), self.nq, g)
            u = self._u_new_at_q.eval(self.mesh, cells).reshape(shape)
            grad = self._grad_u_at_q.eval(self.mesh, cells).reshape(len(cells), self.nq, g, g)
            rigid = self._rigid_q[keep]
            # (U_p . grad) u by components (a batched 3x3 matmul is slower)
            advect = sum(grad[..., j] * rigid[..., j:j + 1] for j in range(g))
            du = u - self._u_old_at_q.eval(self.mesh, cells).reshape(shape) + solver.dt * advect
            weight = solver.density * self._frac[keep][..., None] * self.qw[cells][..., None]
            dmom = weight * du
            scatter_add(change[:, :g], owner, dmom.sum(axis=1))
            add_moments(angular, owner, rel, dmom)
            # int (w x r) x rho u dt: the moment of the flux about the moving centre
            spin = rigid - self.bodies.v[owner][:, None, :g]
            add_moments(angular, owner, spin, weight * solver.dt * u)
        self._sums[2:] = [change, angular]
