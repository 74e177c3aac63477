# SPDX-License-Identifier: MIT
"""Linear solves beside the flow: the small symmetric positive definite systems of the
fields (mass matrices, a short diffusion step added to one), and a solve that is safe
into a DOLFINx vector written through numpy.

CG with Jacobi preconditioning solves them on any number of ranks: it converges in a few
tens of iterations on these well conditioned matrices, and its sums are the same in every
run. A factorisation is no cheaper: on one rank MUMPS' Cholesky factor of a 3D mesh's
matrix has much fill, and its two triangular solves per right-hand side made a diffusion
coarse graining's step (142 569 tetrahedra, 10⁴ particles) 5 times slower than CG
(docs/performance.md). On several ranks MUMPS' dynamic scheduling of its fronts over the
ranks depends on their timing, so two runs of the same case round differently; a restarted
run then does not repeat the uninterrupted one, and a chaotic particle system amplifies the
difference.

PETSc caches a vector's norms until PETSc itself changes the vector; a write through
``Function.x.array`` does not tell it. Once a vector is known to be zero (a solve gave
zero, or it was zeroed by PETSc), ``KSPSolve`` with a zero first guess skips zeroing it
again, and a Krylov method that starts from r = b adds the values written since to its
answer (PETSc 3.25, measured: a CG solution off by exactly those values). :func:`solve`
tells PETSc first.
"""

from __future__ import annotations

from fdcoupling._dolfinx import PETSc

__all__ = ["SPD_RTOL", "solve", "spd_solver"]

#: relative residual of the CG solves: far below what a coarse-grained field resolves, so
#: that the conservation of a deposit holds to round-off
SPD_RTOL = 1e-12


def spd_solver(comm, matrix: PETSc.Mat, prefix: str) -> PETSc.KSP:
    """A KSP for the symmetric positive definite, well conditioned ``matrix`` (module
    docstring): CG + Jacobi to :data:`SPD_RTOL`. ``prefix`` lets PETSc options override
    it."""
    ksp = PETSc.KSP().create(comm)
    ksp.setOperators(matrix)
    ksp.setType("cg")
    ksp.getPC().setType("jacobi")
    ksp.setTolerances(rtol=SPD_RTOL)
    ksp.setErrorIfNotConverged(True)
    ksp.setOptionsPrefix(prefix)
    ksp.setFromOptions()
    return ksp


def solve(ksp: PETSc.KSP, b: PETSc.Vec, x: PETSc.Vec) -> None:
    """``ksp.solve(b, x)`` after telling PETSc that ``x`` may have changed behind its back
    (module docstring): without it a stale cached zero norm corrupts the answer."""
    x.stateIncrease()
    ksp.solve(b, x)
