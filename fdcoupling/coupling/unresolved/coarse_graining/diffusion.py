# SPDX-License-Identifier: MIT
"""Diffusion-based coarse graining (Sun & Xiao 2015, J. Comput. Phys. 297:149): the point
quantities, put on the P1 nodes by their barycentric weights over the lumped (nodal) mass,
rho_j = sum_i q_i phi_j(X_i) / m_j, are diffused for a pseudo-time T = b^2 / 4 by ``steps``
implicit (backward Euler) steps of d rho / d tau = lap rho with no-flux walls,
(M_L + dtau K) rho^{k+1} = M_L rho^k.

The mass is lumped so that positive quantities stay positive (the consistent mass's
inverse of a point load oscillates, and a solid fraction would go negative where the
bandwidth is near the cell size): M_L + dtau K is an M-matrix on meshes without obtuse
dihedral angles. Since the rows of K sum to zero, every step keeps int rho dx = 1^T M_L
rho: the quantity is conserved to the round-off of the solves (CG to 1e-12:
fdcoupling.fluid.spd). The bandwidth has the meaning of the Gaussian kernel's (its
variance b^2 / 2 per direction is the pseudo-time's 2 T); three steps with b = 6 d_p are
what the authors recommend. The adjoint (fluid to particles) diffuses the field the same
way, its first step from the consistent mass (int rho u dx is what it is the adjoint for),
and evaluates it at the centres.
"""

from __future__ import annotations

import typing

import numpy as np

from fdcoupling._dolfinx import MPI, PETSc, dolfinx, ufl
from fdcoupling.coupling.base import scatter_add
from fdcoupling.coupling.unresolved.coarse_graining import OwnedCells, component_loads
from fdcoupling.errors import InputError
from fdcoupling.fluid.spd import solve, spd_solver

__all__ = ["METHOD", "Diffusion"]

_petsc = dolfinx.fem.petsc


class Diffusion:
    """Diffusion coarse graining of ``bandwidth`` b in ``steps`` pseudo-time steps."""

    #: the fields' element
    ELEMENT = ("Lagrange", 1)

    def __init__(self, mesh, bandwidth: float, steps: int = 3,
                 distributed: bool = False) -> None:
        if not bandwidth > 0 or int(steps) < 1:
            raise InputError("coupling: diffusion coarse graining needs a positive bandwidth "
                             f"and at least one step, got b = {bandwidth}, steps = {steps}")
        self.mesh, self.bandwidth, self.steps = mesh, float(bandwidth), int(steps)
        self.space = V = dolfinx.fem.functionspace(mesh, self.ELEMENT)
        u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
        dtau = self.bandwidth**2 / 4.0 / self.steps
        self.M = _petsc.assemble_matrix(dolfinx.fem.form(u * v * ufl.dx))
        self.M.assemble()
        #: the lumped mass m_j = int phi_j dx (owned and ghost nodes)
        self.lumped = dolfinx.fem.Function(V)
        _petsc.assemble_vector(self.lumped.x.petsc_vec, dolfinx.fem.form(v * ufl.dx))
        self.lumped.x.petsc_vec.ghostUpdate(addv=PETSc.InsertMode.ADD,
                                            mode=PETSc.ScatterMode.REVERSE)
        self.lumped.x.scatter_forward()
        self.A = _petsc.assemble_matrix(dolfinx.fem.form(
            dtau * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx))
        self.A.assemble()
        self.A.setDiagonal(self.lumped.x.petsc_vec, addv=PETSc.InsertMode.ADD)
        self._solve_m = spd_solver(mesh.comm, self.M, "fdc_cg_mass_")
        self._solve_a = spd_solver(mesh.comm, self.A, "fdc_cg_diffusion_")
        self._rho = dolfinx.fem.Function(V)
        self._work = dolfinx.fem.Function(V)
        self._rhs = self.M.createVecLeft()
        self._integral = dolfinx.fem.form(self._rho * ufl.dx)
        self.locate = OwnedCells(mesh, distributed)
        self._basis_at: tuple[np.ndarray, tuple] | None = None

    def field(self) -> dolfinx.fem.Function:
        return dolfinx.fem.Function(self.space)

    def _basis(self, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(particle, dofs (m x d+1), P1 basis values there) of the particles this rank
        owns: the barycentric coordinates of the centre in its cell (kept for the next
        call at the same centres: a step deposits, interpolates and evaluates there)."""
        centres = np.ascontiguousarray(centres, dtype=float)
        if self._basis_at is not None and np.array_equal(self._basis_at[0], centres):
            return self._basis_at[1]
        cells = self.locate(centres)
        mine = np.flatnonzero(cells >= 0)
        basis = (mine, self.space.dofmap.list[cells[mine]],
                 self.locate.barycentric(cells[mine], centres[mine]))
        self._basis_at = (centres.copy(), basis)
        return basis

    def _smooth(self, func: dolfinx.fem.Function, consistent_first: bool = False) -> None:
        """``steps`` times: func <- (M_L + dtau K)^-1 M_L func (the first with the
        consistent M when ``consistent_first``)."""
        for k in range(self.steps):
            if k == 0 and consistent_first:
                self.M.mult(func.x.petsc_vec, self._rhs)
            else:
                self._rhs.pointwiseMult(func.x.petsc_vec, self.lumped.x.petsc_vec)
            solve(self._solve_a, self._rhs, func.x.petsc_vec)
            func.x.scatter_forward()

    def deposit(self, centres: np.ndarray, quantities: np.ndarray,
                radii: np.ndarray | None = None) -> np.ndarray:
        """The density of ``quantities`` (n or n x k) as P1 dof values (owned, then ghosts),
        (ndofs,) or (ndofs, k)."""
        q = np.asarray(quantities, dtype=float)
        flat = q.reshape(len(q), int(np.prod(q.shape[1:])))  # also for no particles
        mine, dofs, phi = self._basis(centres)
        out = []
        for k in range(flat.shape[1]):
            rho = self._rho
            rho.x.array[:] = 0.0
            scatter_add(rho.x.array, dofs, phi * flat[mine, k][:, None])
            rho.x.scatter_reverse(dolfinx.la.InsertMode.add)
            rho.x.array[:] /= self.lumped.x.array
            rho.x.scatter_forward()
            self._smooth(rho)
            out.append(rho.x.array.copy())
        return np.stack(out, axis=1).reshape((len(out[0]),) + q.shape[1:])

    def interpolate(self, centres: np.ndarray, values: np.ndarray,
                    radii: np.ndarray | None = None) -> np.ndarray:
        """The adjoint of :meth:`deposit`: the P1 field ``values`` ((ndofs,) or
        (ndofs, k)) diffused the same way and evaluated at the centres, on every rank."""
        u = np.asarray(values, dtype=float)
        flat = u.reshape(len(u), -1)
        mine, dofs, phi = self._basis(centres)
        out = np.zeros((len(centres), flat.shape[1]))
        for k in range(flat.shape[1]):
            self._work.x.array[:] = flat[:, k]
            self._smooth(self._work, consistent_first=True)
            out[mine, k] = np.sum(phi * self._work.x.array[dofs], axis=1)
        self.locate.combine(out)
        return out.reshape((len(centres),) + u.shape[1:])

    def evaluate(self, centres: np.ndarray, values: np.ndarray,
                 radii: np.ndarray | None = None) -> np.ndarray:
        """The P1 field ``values`` ((ndofs,) or (ndofs, k)) at the centres (on every
        rank)."""
        u = np.asarray(values, dtype=float)
        flat = u.reshape(len(u), -1)
        mine, dofs, phi = self._basis(centres)
        out = np.zeros((len(centres), flat.shape[1]))
        out[mine] = np.einsum("pj,pjk->pk", phi, flat[dofs])
        self.locate.combine(out)
        return out.reshape((len(centres),) + u.shape[1:])

    def projection(self, expression) -> typing.Callable[[], np.ndarray]:
        """A callable giving the L2 projection of the UFL ``expression`` (scalar or vector)
        onto P1 as dof values ((ndofs,) or (ndofs, k)): the input that makes
        :meth:`interpolate` the exact adjoint of :meth:`deposit` for the fluid's own
        fields (int rho u dx = sum_i q_i u_i)."""
        forms, shape = component_loads(self.space, expression), expression.ufl_shape
        load = _petsc.create_vector(self.space)  # ghosted: the assembly adds into ghosts
        result = self.field()

        def project() -> np.ndarray:
            out = np.empty((len(result.x.array), len(forms)))
            for k, form in enumerate(forms):
                with load.localForm() as local:
                    local.set(0.0)
                _petsc.assemble_vector(load, form)
                load.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
                solve(self._solve_m, load, result.x.petsc_vec)
                result.x.scatter_forward()
                out[:, k] = result.x.array
            return out if shape else out[:, 0]

        return project

    def integral(self, values: np.ndarray) -> np.ndarray:
        """int rho dx over the whole mesh (all ranks) of a deposited field."""
        v = np.asarray(values, dtype=float)
        flat = v.reshape(len(v), -1)
        total = np.zeros(flat.shape[1])
        for k in range(flat.shape[1]):
            self._rho.x.array[:] = flat[:, k]
            total[k] = dolfinx.fem.assemble_scalar(self._integral)
        self.mesh.comm.Allreduce(MPI.IN_PLACE, total, op=MPI.SUM)
        return total.reshape(v.shape[1:])


METHOD = Diffusion
