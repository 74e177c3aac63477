# SPDX-License-Identifier: MIT
"""The fluid solver's choices and their defaults (no DOLFINx import: the scene schema
reads them from here)."""

from __future__ import annotations

import typing

__all__ = ["ELEMENTS", "ELEMENT_PAIRS", "GRAD_DIV", "MOMENTUM_ILU_LEVELS", "SOLVER_RTOL",
           "VANS_MODEL", "VANS_MODELS", "SolverOptions"]

#: Velocity/pressure Lagrange degrees of the supported element pairs.
ELEMENT_PAIRS = {"P2/P1": (2, 1), "P1/P1": (1, 1)}
#: The default pair (Taylor–Hood).
ELEMENTS = "P2/P1"
#: Relative tolerance of the iterative momentum and pressure solves.
SOLVER_RTOL = 1e-8
#: The grad-div stabilisation gamma (Pa s) of the tentative velocity; 0: off.
GRAD_DIV = 0.0
#: The consistent forms of the volume-averaged equations (Zhou et al. 2010, sets I and
#: II): A puts eps grad p and div(eps tau) in the fluid, B grad p and div tau.
VANS_MODELS = ("A", "B")
VANS_MODEL = "A"
#: fill levels of the momentum step's ILU per dimension. In 2D ILU(1): with the penalty of
#: many resolved particles ILU(0) of the P2 matrix stalls (100 disks at d/h = 4: 4 080
#: GMRES iterations in one step against 22, 158 s against 5 s) and one disk's step is
#: faster too (1.22 s against 1.46 s); in 3D ILU(1)'s fill makes ten Cate's step 1.66x
#: slower (0.97 s against 0.585 s at d/h = 8), so 3D starts with ILU(0) and a stalling
#: solve switches the run to ILU(1) (fluid.projection.STALL_ITERATIONS; docs/performance.md)
MOMENTUM_ILU_LEVELS = {2: 1, 3: 0}


class SolverOptions(typing.NamedTuple):
    """PETSc options of the three linear solves (keys without the solver's prefix).

    The defaults: GMRES + block-Jacobi/ILU (ILU(1) in 2D, ILU(0) in 3D:
    :data:`MOMENTUM_ILU_LEVELS`) for the momentum step (its matrix changes
    every step; modified Gram–Schmidt, whose dot products round the same way in every run,
    so that a restarted run repeats an uninterrupted one), CG + GAMG for the pressure
    Poisson problem (matrix and preconditioner built once), and CG + Jacobi for the constant
    mass matrix of the velocity correction (in serial 2D a MUMPS Cholesky factorisation
    computed once).
    """

    momentum: dict
    pressure: dict
    correction: dict

    @classmethod
    def default(cls, gdim: int, parallel: bool = False) -> SolverOptions:
        """The default options for a mesh of geometric dimension ``gdim`` (``parallel``:
        distributed over several ranks)."""
        if gdim == 2 and not parallel:  # factorised once: the cheapest in serial 2D
            correction = {"ksp_type": "preonly", "pc_type": "cholesky",
                          "pc_factor_mat_solver_type": "mumps"}
        else:
            # CG + Jacobi on the (well conditioned) mass matrix; in parallel also because
            # MUMPS' dynamic scheduling rounds differently from run to run (a restarted
            # 2-rank run then does not repeat an uninterrupted one)
            correction = {"ksp_type": "cg", "pc_type": "jacobi",
                          "ksp_rtol": 1e-12 if gdim == 2 else 1e-9, "ksp_atol": 1e-14}
        return cls(
            momentum={"ksp_type": "gmres", "ksp_gmres_restart": 60, "pc_type": "bjacobi",
                      "sub_pc_type": "ilu", "sub_pc_factor_levels": MOMENTUM_ILU_LEVELS[gdim],
                      "ksp_gmres_modifiedgramschmidt": None,
                      "ksp_rtol": SOLVER_RTOL, "ksp_atol": 1e-12},
            pressure={"ksp_type": "cg", "pc_type": "gamg", "ksp_rtol": SOLVER_RTOL,
                      "ksp_atol": 1e-12,
                      "mg_levels_ksp_type": "chebyshev", "mg_levels_pc_type": "jacobi"},
            correction=correction,
        )

    def with_tolerance(self, rtol: float) -> SolverOptions:
        """The same solvers with every iterative solve at relative tolerance ``rtol`` (and
        an absolute tolerance that never stops it first): what a scene's
        ``numerics.solver_rtol`` sets."""
        solves = []
        for solve in self:
            solve = dict(solve)
            if "ksp_rtol" in solve:
                solve["ksp_rtol"] = rtol
                solve["ksp_atol"] = min(solve.get("ksp_atol", 1e-12), 1e-16)
            solves.append(solve)
        return SolverOptions(*solves)
