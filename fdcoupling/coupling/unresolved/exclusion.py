# SPDX-License-Identifier: MIT
"""Keep coarse-grained fields out of solid regions (the resolved particles of a hybrid
scene), conservatively and with the adjoint that keeps the phases' momentum balance.

A smooth coarse graining spreads a small particle's volume, drag and momentum over a
bandwidth of several diameters, across the surface of a large (resolved) particle next to
it; inside that particle the fluid is the penalty's rigid fictitious fluid, and a solid
fraction there would double-count volume. The exclusion T moves what a deposit put on the
dofs inside region k (a ball of radius R_k) onto the dofs of the shell R_k < r < R_k + w
around it, as a uniform density:

    (T q)_j = 0 inside,    (T q)_s = q_s + Q_k / M_k on the shell,
    Q_k = sum_{j inside} m_j q_j,   M_k = sum_{s in shell} m_s,

with m_j = int phi_j dx, so int T q dx = int q dx exactly (the solid volume is conserved).
T is linear and fixed while the regions are, so the fluid read back at the particles stays
the adjoint of the deposit: the fluid's projected field y = M^-1 b (b the load vector
int phi_j u dx) is replaced by M^-1 T^T b before the coarse graining's own adjoint, which
makes int (T D q) u dx = sum_i q_i u_i hold as before (M the consistent mass matrix of the
fields' space; diagonal for the cellwise methods).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.errors import InputError
from fdcoupling.fluid.spd import solve, spd_solver

__all__ = ["Exclusion"]

_petsc = dolfinx.fem.petsc


class Exclusion:
    """The solid regions of a field space ``space`` (P1 or DG0) and the map T onto their
    outside (module docstring).

    Args:
        space: the coarse graining's function space.
        shell: the width w of the shell that takes what lay inside a region (m).
    """

    def __init__(self, space, shell: float) -> None:
        if not shell > 0:
            raise InputError(f"coupling: the exclusion shell must be positive, got {shell}")
        self.space, self.shell = space, float(shell)
        mesh = space.mesh
        self.comm = mesh.comm
        v = ufl.TestFunction(space)
        weight = dolfinx.fem.Function(space)
        dolfinx.fem.assemble_vector(weight.x.array, dolfinx.fem.form(v * ufl.dx))
        weight.x.scatter_reverse(dolfinx.la.InsertMode.add)
        weight.x.scatter_forward()
        #: m_j = int phi_j dx (owned and ghost dofs)
        self.weight = weight.x.array.copy()
        self.num_owned = space.dofmap.index_map.size_local
        coords = space.tabulate_dof_coordinates()[:, : mesh.geometry.dim]
        self._tree = cKDTree(coords)
        self._coords = coords
        u = ufl.TrialFunction(space)
        self._M = _petsc.assemble_matrix(dolfinx.fem.form(u * v * ufl.dx))
        self._M.assemble()
        self._solve = spd_solver(self.comm, self._M, "fdc_cg_exclusion_")
        self._work = dolfinx.fem.Function(space)
        self._load = self._M.createVecLeft()
        self.inside = np.full(len(coords), -1, dtype=np.int64)
        self.around = np.full(len(coords), -1, dtype=np.int64)
        self._shell_weight = np.zeros(0)
        self.count = 0

    def set_regions(self, centres: np.ndarray, radii: np.ndarray) -> None:
        """The balls to keep the fields out of (every rank gives all of them)."""
        centres = np.asarray(centres, dtype=float)[:, : self._coords.shape[1]]
        radii = np.asarray(radii, dtype=float)
        self.count = k = len(radii)
        self.inside[:] = -1
        self.around[:] = -1
        if not k:
            self._shell_weight = np.zeros(0)
            return
        for label, (region, dofs) in enumerate(zip(
                self._tree.query_ball_point(centres, radii + self.shell),
                self._tree.query_ball_point(centres, radii), strict=True)):
            self.around[region] = label
            self.inside[dofs] = label
        self.around[self.inside >= 0] = -1
        self._shell_weight = self._sum(self.around, self.weight[:, None])[:, 0]
        if np.any(self._shell_weight <= 0):
            raise InputError(f"coupling: a resolved particle's shell of {self.shell:.3g} m "
                             "holds no dof of the coarse-grained fields: widen it")

    def _sum(self, labels: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Per region, the sum over this rank's owned dofs labelled with it, all ranks
        (``values``: rows for the owned dofs first)."""
        owned = labels[: self.num_owned]
        mine = owned >= 0
        out = np.zeros((self.count, values.shape[1]))
        for c in range(values.shape[1]):
            out[:, c] = np.bincount(owned[mine], values[: self.num_owned][mine, c],
                                    minlength=self.count)
        self.comm.Allreduce(MPI.IN_PLACE, out, op=MPI.SUM)
        return out

    def apply(self, values: np.ndarray) -> np.ndarray:
        """T q of deposited dof values (ndofs,) or (ndofs, k), owned and ghost dofs."""
        if not self.count:
            return values
        q = np.array(values, dtype=float).reshape(len(values), -1)
        moved = self._sum(self.inside, self.weight[:, None] * q) / self._shell_weight[:, None]
        q[self.inside >= 0] = 0.0
        shell = self.around >= 0
        q[shell] += moved[self.around[shell]]
        return q.reshape(np.shape(values))

    def adjoint(self, values: np.ndarray) -> np.ndarray:
        """M^-1 T^T M y of projected fluid values y ((ndofs,) or (ndofs, k)): what the
        coarse graining's adjoint must read for the fluid at the particles to stay the
        adjoint of :meth:`apply` after the deposit."""
        if not self.count:
            return values
        y = np.array(values, dtype=float).reshape(len(values), -1)
        out = np.empty_like(y)
        work, load = self._work, self._load
        for c in range(y.shape[1]):
            work.x.array[:] = y[:, c]
            self._M.mult(work.x.petsc_vec, load)  # b = M y (owned rows)
            b = load.getArray()
            shell = self._sum(self.around, b[:, None])[:, 0] / self._shell_weight
            inside = self.inside[: self.num_owned] >= 0
            b[inside] = self.weight[: self.num_owned][inside] * shell[
                self.inside[: self.num_owned][inside]]
            solve(self._solve, load, work.x.petsc_vec)
            work.x.scatter_forward()
            out[:, c] = work.x.array
        return out.reshape(np.shape(values))
