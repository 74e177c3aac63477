# SPDX-License-Identifier: MIT
"""Direct forcing of the tentative velocity towards the rigid-body motion (Uhlmann 2005).

At every velocity dof x_i near a particle (centre X, velocity U, angular velocity w),

    u~_i = (1 - chi_i) u*_i + chi_i (U + w x (x_i - X)),     f = rho a0 (u~ - u*) / dt,

with chi the solid fraction of :mod:`.indicator` and a0 the leading coefficient of the
step's BDF formula (3/2; 1 on a first step): u* is the unknown of the momentum equation
rho (a0 u* + a1 u^n + a2 u^{n-1}) / dt = ..., so changing it by du is the force density
rho a0 du / dt. The force and torque that the forcing exchanges with the particle are
exact integrals of the forced velocity field,

    F = -(rho a0/dt) int du_h dx = -(rho a0/dt) sum_i m_i du_i,
    T = -(rho a0/dt) int (x - X) x du_h dx = -(rho a0/dt) sum_i (c_i - X m_i) x du_i,

with m_i = int phi_i dx and c_i = int x phi_i dx assembled once (the Lagrange basis
reproduces 1 and x exactly). In a volume-averaged fluid (the hybrid coupling's) the fluid's
momentum is rho eps u, so the moments are int eps phi_i dx and int eps x phi_i dx,
assembled again every step (the fraction moves with the small particles; it is 1 inside a
large particle, less in the forcing's band outside it). Only dofs near the particle are
touched; as in the penalty forcing, never the dofs a boundary condition fixes, nor those
within a cell size of another particle's surface (two rigid velocities asked of the same
fluid).

The correction comes after the implicit momentum solve, in which the fluid inside the
particle was free: it accelerated under the pressure gradient and dragged its neighbours
along, so the viscous stress at the surface, and the force with it, come out low, by an
error that shrinks like sqrt(nu dt) / h. ``iterations`` > 1 feeds each correction but the
last back into the momentum solve as a source
(:meth:`~fdcoupling.fluid.ProjectionSolver.repeat_tentative`, one solve each), as
multi-direct forcing does (Luo et al. 2007; Breugem 2012); they converge to the implicit
limit, slowly (measured: docs/method.md, "The direct forcing's force"). With the smoothed
indicator they drive every dof of the band towards the rigid velocity, not only its chi
share.
"""

from __future__ import annotations

import numpy as np

from fdcoupling._dolfinx import MPI, PETSc, dolfinx, ufl
from fdcoupling.coupling.base import (
    DIRECT_ITERATIONS,
    INDICATOR,
    INDICATORS,
    MIN_CELLS_PER_DIAMETER,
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
    DofLocator,
    cell_midpoints,
    local_cell_size,
    smallest_cell_inside,
)
from fdcoupling.errors import InputError

__all__ = ["DirectForcing"]


class DirectForcing:
    """The explicit fictitious-domain correction of the tentative velocity.

    Right only while viscous diffusion over a step stays within a cell (nu dt / h^2 < 1):
    the implicit momentum solve otherwise smears the particle before the correction (see
    the module's notes on the error and on ``iterations``). Use
    :class:`~fdcoupling.coupling.resolved.penalty.PenaltyForcing` (the default) otherwise.
    It holds no fluid of its own inside a particle: the inner fluid's momentum change is
    the rigid body's, rho_f V dU (and rho_f I / rho_p d omega).

    Args:
        solver: the fluid solver (its ``u_star`` is corrected in place).
        indicator: ``"sharp"`` or ``"smoothed"``.
        width: half-width of the smoothed band in local mesh sizes.
        min_cells_per_diameter: refuse particles resolved more coarsely than this.
        iterations: corrections per step; all but the last solved again as a source of
            the momentum equation (one momentum solve each).
    """

    def __init__(self, solver, *, indicator: str = INDICATOR, width: float = SMOOTHING_WIDTH,
                 min_cells_per_diameter: float = MIN_CELLS_PER_DIAMETER,
                 iterations: int = DIRECT_ITERATIONS) -> None:
        if isinstance(iterations, bool) or not (isinstance(iterations, (int, np.integer))
                                                and iterations >= 1):
            raise InputError(f"coupling: the direct forcing's iterations must be an integer "
                             f">= 1, got {iterations!r}")
        self.iterations = int(iterations)
        if indicator not in INDICATORS:
            raise InputError(f"coupling: indicator must be one of {INDICATORS}, got {indicator!r}")
        if not width > 0:
            raise InputError(f"coupling: width must be positive, got {width}")
        self.solver, self.indicator, self.width = solver, indicator, float(width)
        self.min_cells_per_diameter = min_cells_per_diameter
        V = solver.V
        self.gdim = gdim = solver.gdim
        self.locator = DofLocator(V)
        self.h_min = self.locator.h_min
        self.bs = V.dofmap.index_map_bs
        # zeroth and first moments of the scalar basis functions, per block
        v = ufl.TestFunction(V)
        x = ufl.SpatialCoordinate(solver.mesh)
        e0 = dolfinx.fem.Constant(solver.mesh, np.eye(gdim)[0].astype(PETSc.ScalarType))
        averaging = solver.volume_averaging
        weight = 1.0 if averaging is None else averaging.fraction
        self._moment_forms = [dolfinx.fem.form(f * weight * ufl.dx) for f in
                              [ufl.inner(e0, v)] + [x[k] * v[0] for k in range(gdim)]]
        self._weighted = averaging is not None
        self._assemble_moments()
        self.bodies: RigidBodies | None = None
        self.neighbours: Neighbours | None = None
        self.force = np.zeros((0, 3))
        self.torque = np.zeros((0, 3))
        self.cell_size = self.resolution = np.zeros(0)
        self._owned_tree, self._owned_h = cell_midpoints(solver.mesh)
        self._sums = [np.zeros((0, 3))] * 4
        self._free = ~solver.prescribed_velocity_dofs()

    def _assemble_moments(self) -> None:
        """m_i and c_i (weighted by the fluid fraction in a volume-averaged fluid)."""
        moments = []
        for form in self._moment_forms:
            b = dolfinx.fem.petsc.assemble_vector(form)
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            b.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            with b.localForm() as loc:
                moments.append(loc.array.reshape(-1, self.bs)[:, 0].copy())
            b.destroy()
        self.m = moments[0]
        self.c = np.column_stack(moments[1:])

    def terms(self, u, v):
        """No extra momentum terms (the correction acts after the momentum solve)."""
        return None, None

    def attach(self, solver, *, prescribed: bool = False) -> None:
        """Check the solver is the one given at construction. ``prescribed``: the particles'
        motion is given (no coupled step): correct u* and measure force and torque in every
        ``solver.step()``, as a pre-projection hook."""
        if solver is not self.solver:
            raise InputError("coupling: a DirectForcing corrects the solver it was made with")
        if prescribed:
            solver.pre_projection_hooks.append(self)

    def update(self, bodies: RigidBodies, neighbours: Neighbours | None = None) -> None:
        """The particle state to force towards in the next step; per particle the smallest
        cell carrying its forcing (``cell_size``, from the dofs it covers) and its
        ``resolution``."""
        self.bodies = bodies
        n = len(bodies.radius)
        if n > 1 and neighbours is None:
            neighbours = Neighbours(bodies.x[:, :self.gdim], bodies.radius)
        self.neighbours = neighbours
        self._idx, self._owner, self._chi = self._forced(bodies)
        sizes = np.full((2, n), np.inf)
        forced = self._chi > 0
        np.minimum.at(sizes[0], self._owner[forced], self.locator.h[self._idx[forced]])
        sizes[1] = smallest_cell_inside(self._owned_tree, self._owned_h, bodies.x,
                                        bodies.radius)
        self.solver.comm.Allreduce(MPI.IN_PLACE, sizes, op=MPI.MIN)
        self.cell_size, self.resolution = sizes

    def _forced(self, bodies: RigidBodies) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The dofs near the particles (all at once: ``owner`` says whose) and the solid
        fraction there; none where a boundary condition fixes the velocity or within a cell
        of another particle's surface."""
        pts, h = self.locator.points, self.locator.h
        margin = self.width * float(h.max()) if self.indicator == "smoothed" and len(h) else 0.0
        idx, owner = self.locator.near(bodies.x, bodies.radius + margin)
        rel = pts[idx] - bodies.x[owner, :self.gdim]
        chi = solid_fraction(np.linalg.norm(rel, axis=1), bodies.radius[owner], h[idx],
                             self.indicator, self.width)
        chi *= self._free[idx]
        if len(bodies.radius) > 1:
            chi *= self.neighbours.apart(pts[idx], owner, h[idx])
        return idx, owner, chi

    def check_resolution(self, centres: np.ndarray, radius: np.ndarray) -> None:
        """Refuse particles with fewer than ``min_cells_per_diameter`` cells per diameter
        where they are (the finest cell under each; collective)."""
        size = local_cell_size(self.solver.mesh, centres, radius,
                               cells=(self._owned_tree, self._owned_h))
        refuse_under_resolved(radius, size, self.min_cells_per_diameter,
                              f"direct ({self.indicator})")

    def measure(self, solver) -> None:
        """Correct ``solver.u_star`` inside the particles (solving the momentum equation
        again between ``iterations``); keep this rank's share of the force and torque:
        F = -(rho a0/dt) sum_i m_i du_i, T = -(rho a0/dt) sum_i (c_i - X m_i) x du_i, du
        the sum of the corrections."""
        bodies = self.bodies
        n = 0 if bodies is None else len(bodies.radius)
        force, torque = np.zeros((n, 3)), np.zeros((n, 3))
        if n and self._weighted:
            self._assemble_moments()
        if n:
            idx, owner, chi = self._idx, self._owner, self._chi
            X = bodies.x[owner, :self.gdim]
            rel = self.locator.points[idx] - X
            rigid = rigid_velocity(bodies.v[owner], bodies.omega[owner], rel)
            du = np.zeros((len(idx), self.gdim))
            if self.iterations > 1:
                pushed = solver.tentative_increment.x.array.reshape(-1, self.bs)
                pushed[:] = 0.0
            for k in range(self.iterations):
                u = solver.u_star.x.array.reshape(-1, self.bs)
                change = chi[:, None] * (rigid - u[idx])
                du += change
                if k + 1 < self.iterations:  # the change as a source of the momentum solve
                    scatter_add(pushed, idx, change)
                    solver.tentative_increment.x.scatter_forward()
                    solver.repeat_tentative()
                else:
                    scatter_add(u, idx, change)
            mine = idx < self.locator.num_owned
            du_o, idx_o, own_o = du[mine], idx[mine], owner[mine]
            m = self.m[idx_o]
            scatter_add(force[:, :self.gdim], own_o, m[:, None] * du_o)
            arm = self.c[idx_o] - X[mine] * m[:, None]  # int (x - X) phi_i dx
            add_moments(torque, own_o, arm[:, None, :], du_o[:, None, :])
            solver.u_star.x.scatter_forward()
        scale = -solver.density * solver.time_coefficient / solver.dt
        zero = np.zeros((n, 3))
        self._sums = [force * scale, torque * scale, zero, zero]

    def __call__(self, solver) -> None:
        """As a pre-projection hook of ``solver.step()`` (a prescribed particle motion):
        :meth:`measure` and :meth:`reduce`."""
        self.measure(solver)
        self.reduce()

    def momentum_change(self, before: RigidBodies) -> None:
        """The rigid body's: rho_f V (U - U_before) and rho_f (I / rho_p) (w - w_before),
        the same on every rank (so only rank 0 contributes it to the sum)."""
        b, rho = self.bodies, self.solver.density
        if self.solver.comm.rank or b is None:
            zero = np.zeros((0 if b is None else len(b.radius), 3))
            self._sums[2:] = [zero, zero]
            return
        r = b.radius
        if self.gdim == 2:
            volume, inertia = np.pi * r**2, 0.5 * np.pi * r**4
        else:
            volume, inertia = 4.0 / 3.0 * np.pi * r**3, 0.4 * 4.0 / 3.0 * np.pi * r**5
        self._sums[2:] = [rho * volume[:, None] * (b.v - before.v),
                          rho * inertia[:, None] * (b.omega - before.omega)]

    def reduce(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sum force, torque and the momentum changes over the ranks in one collective."""
        force, torque, change, angular = sum_over_ranks(self.solver.comm, *self._sums)
        self.force, self.torque = force, torque
        return force, torque, change, angular
