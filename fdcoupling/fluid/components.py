# SPDX-License-Identifier: MIT
"""Velocity systems solved one component at a time.

The velocity operators of the projection scheme act on each velocity component alike:
the mass matrix, the viscous term mu grad u : grad v, the skew-symmetric convection, an
implicit drag or penalty beta u . v. Such a matrix is a scalar matrix S on every component
(S x I node pair by node pair), apart from the rows and columns of the boundary
conditions, which may fix some components only (a slip wall its normal one). Solving the
gdim scalar systems with one scalar matrix instead of the blocked one stores a ninth of
the entries in 3D and multiplies a third (the blocked matrix keeps each 3 x 3 block's six
zeros) and factorises a scalar ILU, with the same iterations per component
(docs/performance.md, "The fluid step of the 3D case").

The grad-div stabilisation couples the components (div u div v) and keeps the blocked
system.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from fdcoupling._dolfinx import MPI, PETSc

__all__ = ["ComponentSystems", "componentwise"]


def componentwise[T: Callable](terms: T) -> T:
    """Mark extra momentum terms (``extra_terms`` of the solver) whose matrix term acts on
    each velocity component alike, a(u, v) = sum_i s(u_i, v_i) (a penalty chi u . v): the
    solver then builds s by calling them with u e_0, v e_0 and solves per component."""
    terms.componentwise = True
    return terms


class ComponentSystems:
    """The gdim scalar systems of one velocity system.

    Args:
        comm: the solver's communicator.
        matrix: the scalar matrix S (its pattern; :meth:`set_values` after each assembly).
        fixed_rows: per component, this rank's owned global rows (scalar numbering) its
            boundary conditions fix.
        make_ksp: builds the solver of one scalar matrix (the options of the velocity
            system; the components whose conditions fix the same rows share one, so a
            step factorises its preconditioner once for all of them).
    """

    def __init__(self, comm: MPI.Comm, matrix: PETSc.Mat, fixed_rows: Sequence[np.ndarray],
                 make_ksp: Callable[[PETSc.Mat], PETSc.KSP]) -> None:
        groups: list[list[int]] = []
        for k, rows in enumerate(fixed_rows):
            for group in groups:
                first = fixed_rows[group[0]]
                same = rows.shape == first.shape and bool(np.array_equal(rows, first))
                if comm.allreduce(same, op=MPI.LAND):
                    group.append(k)
                    break
            else:
                groups.append([k])
        self.group_of = np.empty(len(fixed_rows), dtype=int)
        for g, members in enumerate(groups):
            self.group_of[members] = g
        self._rows = [fixed_rows[members[0]].astype(PETSc.IntType) for members in groups]
        self._make_ksp = make_ksp
        #: per group, its matrix and solver: the first group's is ``matrix`` itself, the
        #: others' copies of it, made once it is assembled (zeroed in place, the first last)
        self.matrices = [matrix]
        self.ksps = [make_ksp(matrix)]
        self._b, self._x = matrix.createVecRight(), matrix.createVecRight()

    def set_values(self) -> None:
        """Each group's matrix from the assembled scalar matrix: its conditions' rows and
        columns zeroed, 1 on their diagonal (what assembling the vector form with the
        conditions gives on that component)."""
        scalar = self.matrices[0]
        if len(self.matrices) < len(self._rows):
            self.matrices += [scalar.duplicate() for _ in self._rows[1:]]
            self.ksps += [self._make_ksp(M) for M in self.matrices[1:]]
        for M in self.matrices[1:]:
            scalar.copy(M, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
        for M, rows in zip(self.matrices[::-1], self._rows[::-1], strict=True):
            M.zeroRowsColumns(rows, diag=1.0)

    def destroy(self) -> None:
        """Destroy the solvers, the copies of the matrix and the work vectors (not the
        matrix given: its owner destroys it)."""
        for obj in (*self.ksps, *self.matrices[1:], self._b, self._x):
            obj.destroy()
        self.ksps, self.matrices = [], self.matrices[:1]

    def solve(self, b: PETSc.Vec, x: PETSc.Vec,
              solve_one: Callable[[PETSc.KSP, PETSc.Vec, PETSc.Vec], None]) -> None:
        """x from the blocked right-hand side b, one component after the other
        (``solve_one(ksp, b_k, x_k)`` solves one scalar system)."""
        for k, g in enumerate(self.group_of):
            b.strideGather(k, self._b)
            solve_one(self.ksps[g], self._b, self._x)
            self._x.strideScatter(k, x)
