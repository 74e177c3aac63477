# SPDX-License-Identifier: MIT
"""What the cellwise methods (centroid, kernel) share: a piecewise-constant (DG0) field,
each particle's weights over the owned cells, the deposit and its adjoint."""

from __future__ import annotations

import typing

import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.base import scatter_add
from fdcoupling.coupling.unresolved.coarse_graining import OwnedCells, component_loads

__all__ = ["Cellwise"]


class Cellwise:
    """A DG0 coarse graining whose particle kernels are weights W_ic over the owned cells
    (sum_c W_ic = 1 over all ranks): rho_c = sum_i q_i W_ic / |c|, u_i = sum_c W_ic u_c.

    Subclasses define :meth:`weights`.
    """

    #: the fields' element
    ELEMENT = ("DG", 0)

    def __init__(self, mesh, distributed: bool = False) -> None:
        self.mesh = mesh
        self.space = dolfinx.fem.functionspace(mesh, self.ELEMENT)
        v = ufl.TestFunction(self.space)
        volume = dolfinx.fem.assemble_vector(dolfinx.fem.form(v * ufl.dx)).array
        self.num_owned = mesh.topology.index_map(mesh.topology.dim).size_local
        self.num_dofs = len(volume)
        #: the dof of each owned cell, and the volume of each owned cell and owned dof
        self.dof_of_cell = self.space.dofmap.list[: self.num_owned, 0].astype(np.int64)
        self.cell_volume = volume[self.dof_of_cell]
        self.dof_volume = volume[: self.space.dofmap.index_map.size_local].copy()
        self.locate = OwnedCells(mesh, distributed)
        self._ghosts = self.field()  # where a deposit's ghost values come from

    def weights(self, centres: np.ndarray, radii: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(particle, owned cell, weight) of every nonzero W_ic on this rank (cells as local
        cell indices) for particles at ``centres`` of ``radii``."""
        raise NotImplementedError

    def field(self) -> dolfinx.fem.Function:
        """A DG0 function to hold a deposited component."""
        return dolfinx.fem.Function(self.space)

    def deposit(self, centres: np.ndarray, quantities: np.ndarray,
                radii: np.ndarray | None = None) -> np.ndarray:
        """The density of ``quantities`` (n or n x k) as DG0 dof values (owned, then ghosts),
        (ndofs,) or (ndofs, k)."""
        q = np.asarray(quantities, dtype=float)
        flat = q.reshape(len(q), int(np.prod(q.shape[1:])))  # also for no particles
        particle, cell, w = self.weights(centres, radii)
        out = np.zeros((self.num_dofs, flat.shape[1]))
        scatter_add(out, self.dof_of_cell[cell], w[:, None] * flat[particle])
        owned = len(self.dof_volume)
        out[:owned] /= self.dof_volume[:, None]
        func = self._ghosts
        for k in range(flat.shape[1]):  # ghost cells take their owners' values
            func.x.array[:] = out[:, k]
            func.x.scatter_forward()
            out[:, k] = func.x.array
        return out.reshape((len(out),) + q.shape[1:])

    def interpolate(self, centres: np.ndarray, values: np.ndarray,
                    radii: np.ndarray | None = None) -> np.ndarray:
        """The adjoint of :meth:`deposit`: u_i = sum_c W_ic u_c for DG0 dof values
        ``values`` ((ndofs,) or (ndofs, k)), on every rank (distributed: on the cells' rank)."""
        u = np.asarray(values, dtype=float)
        flat = u.reshape(len(u), -1)
        particle, cell, w = self.weights(centres, radii)
        out = np.zeros((len(centres), flat.shape[1]))
        scatter_add(out, particle, w[:, None] * flat[self.dof_of_cell[cell]])
        self.locate.combine(out)
        return out.reshape((len(centres),) + u.shape[1:])

    def projection(self, expression) -> typing.Callable[[], np.ndarray]:
        """A callable giving the cell averages of the UFL ``expression`` (scalar or vector)
        as DG0 dof values ((ndofs,) or (ndofs, k)): its L2 projection, the input that makes
        :meth:`interpolate` the exact adjoint of :meth:`deposit` for the fluid's own
        fields (int rho u dx = sum_i q_i u_i)."""
        forms, shape = component_loads(self.space, expression), expression.ufl_shape
        owned = len(self.dof_volume)
        work = self.field()

        def project() -> np.ndarray:
            out = np.empty((self.num_dofs, len(forms)))
            for k, form in enumerate(forms):
                work.x.array[:] = 0.0
                dolfinx.fem.assemble_vector(work.x.array, form)
                work.x.scatter_reverse(dolfinx.la.InsertMode.add)
                work.x.array[:owned] /= self.dof_volume
                work.x.scatter_forward()
                out[:, k] = work.x.array
            return out if shape else out[:, 0]

        return project

    def evaluate(self, centres: np.ndarray, values: np.ndarray,
                 radii: np.ndarray | None = None) -> np.ndarray:
        """The field ``values`` ((ndofs,) or (ndofs, k)) at the centres: the value of the
        cell holding each (on every rank, as :meth:`interpolate`)."""
        u = np.asarray(values, dtype=float)
        flat = u.reshape(len(u), -1)
        cells = self.locate(centres)
        mine = np.flatnonzero(cells >= 0)
        out = np.zeros((len(centres), flat.shape[1]))
        out[mine] = flat[self.dof_of_cell[cells[mine]]]
        self.locate.combine(out)
        return out.reshape((len(centres),) + u.shape[1:])

    def integral(self, values: np.ndarray) -> np.ndarray:
        """int rho dx over the whole mesh (all ranks) of a deposited field."""
        v = np.asarray(values, dtype=float)
        flat = v.reshape(len(v), -1)[: len(self.dof_volume)]
        total = (self.dof_volume[:, None] * flat).sum(axis=0)
        self.mesh.comm.Allreduce(MPI.IN_PLACE, total, op=MPI.SUM)
        return total.reshape(v.shape[1:])
