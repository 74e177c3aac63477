# SPDX-License-Identifier: MIT
"""Dynamic refinement: the fluid mesh refined around each particle and re-made, from the
coarse base mesh, when a particle nears the edge of its refined zone.

Each particle gets a ball of cells of mean edge d / ``cells_per_diameter`` reaching
``shell`` diameters beyond its surface, graded to the base size over ``transition``
diameters (:func:`fdcoupling.meshing.refine_locally`, edge bisection). The mesh is re-made
when a particle has moved ``trigger`` x ``shell`` diameters from where it was at the last
remesh (or particles were added), always from the base mesh, so the cells coarsen again
behind the particles; or, given a ``mesher``, made anew by the mesh generator with the
balls as size fields (gmsh's graded tetrahedra: fewer cells for the same size near the
particles than bisection's, docs/performance.md). The flow moves to the new mesh by
interpolation and a projection (:meth:`fdcoupling.fluid.ProjectionSolver.take_state`); the
solver, the forcing and whatever holds them are rebuilt by the caller's ``build``.
"""

from __future__ import annotations

import gc
import typing
from collections.abc import Callable

import numpy as np

from fdcoupling.errors import InputError

if typing.TYPE_CHECKING:  # the scene schema reads the defaults without DOLFINx
    from fdcoupling.meshing import Refinement, TaggedMesh

__all__ = ["CELLS_PER_DIAMETER", "REMESH", "REMESH_METHODS", "SHELL", "TRANSITION",
           "TRIGGER", "FollowingMesh"]

#: the refined cells' mean edge around a particle: its diameter over this (d/h)
CELLS_PER_DIAMETER = 8.0
#: the refined zone reaches this many diameters beyond the particle's surface
SHELL = 1.5
#: over this many diameters beyond the zone the size grows back to the base's
TRANSITION = 1.0
#: remesh once a particle has moved this fraction of its shell
TRIGGER = 0.5
#: how a scene's mesh is re-made: the base bisected in the balls, or meshed anew by gmsh
#: with the balls as size fields (a generated domain only: box, disk, tube); "auto": gmsh
#: where the domain is generated (as many cells or fewer for the same size near the
#: particles, half or fewer in 3D, and closer to a static gmsh mesh), bisection otherwise
REMESH = "auto"
REMESH_METHODS = ("auto", "bisect", "gmsh")

#: build(domain) -> (forcing, solver, *more) on a new mesh; the coupled step's
#: ``replace_fluid(solver, forcing, *more)`` takes them (a hybrid step: its phase fields)
Build = Callable[["TaggedMesh"], tuple[typing.Any, ...]]


class FollowingMesh:
    """A base mesh and the refined mesh that follows the particles.

    Args:
        base: the coarse mesh every refined mesh is made from.
        cells_per_diameter: the cells' mean edge inside a particle's zone is d / this.
        shell: the zone's reach beyond the surface, in diameters.
        transition: the grading back to the base size, in diameters.
        trigger: the fraction of ``shell`` a particle may move before the mesh is re-made
            (in (0, 1]: a particle never leaves its zone).
        mesher: makes the mesh of the base's domain with these refinements from scratch
            (the base's generator, such as :func:`fdcoupling.meshing.box` with its
            arguments; collective); None: the base mesh bisected in the balls.
    """

    def __init__(self, base: TaggedMesh, *, cells_per_diameter: float = CELLS_PER_DIAMETER,
                 shell: float = SHELL, transition: float = TRANSITION,
                 trigger: float = TRIGGER,
                 mesher: Callable[[list[Refinement]], TaggedMesh] | None = None) -> None:
        for name, value, low in (("cells_per_diameter", cells_per_diameter, 1.0),
                                 ("shell", shell, 0.0), ("transition", transition, 0.0)):
            if not (np.isfinite(value) and value > low):
                raise InputError(f"adapt: {name} must be a number > {low:g}, got {value}")
        if not (np.isfinite(trigger) and 0 < trigger <= 1):
            raise InputError(f"adapt: trigger must lie in (0, 1], got {trigger}")
        self.base = base
        self.cells_per_diameter, self.shell = float(cells_per_diameter), float(shell)
        self.transition, self.trigger = float(transition), float(trigger)
        self.mesher = mesher
        self.centres = np.zeros((0, 3))  # where the particles were when the mesh was made
        self.radius = np.zeros(0)
        self.remeshes = 0  # meshes made after the first

    def refinements(self, x: np.ndarray, radius: np.ndarray) -> list[Refinement]:
        """One ball per particle: size d / cells_per_diameter to R + shell d."""
        from fdcoupling.meshing import Refinement

        gdim = self.base.mesh.geometry.dim
        d = 2 * np.asarray(radius, float)
        return [Refinement(tuple(c[:gdim]), r + self.shell * di, di / self.cells_per_diameter,
                           self.transition * di)
                for c, r, di in zip(np.asarray(x, float), radius, d, strict=True)]

    def mesh_around(self, x: np.ndarray, radius: np.ndarray) -> TaggedMesh:
        """The base mesh refined around particles at ``x``, or the mesher's mesh
        (remembered for :meth:`due`)."""
        from fdcoupling.meshing import refine_locally

        self.centres, self.radius = np.array(x, float), np.array(radius, float)
        balls = self.refinements(x, radius)
        return refine_locally(self.base, balls) if self.mesher is None else self.mesher(balls)

    def due(self, x: np.ndarray, radius: np.ndarray) -> bool:
        """Whether a particle has moved ``trigger`` x ``shell`` diameters since the mesh
        was made, or the particles changed (the same on every rank: the DEM is)."""
        if len(x) != len(self.centres) or not np.array_equal(radius, self.radius):
            return True
        moved = np.linalg.norm(np.asarray(x) - self.centres, axis=1)
        return bool(np.any(moved > self.trigger * self.shell * 2 * self.radius))

    def follow(self, coupled, build: Build) -> bool:
        """Remesh ``coupled`` if it is :meth:`due`; whether it did (call before each step)."""
        p, rows = coupled.dem.particles, coupled.rows
        if not self.due(p.x[rows], p.radius[rows]):
            return False
        self.remesh(coupled, build)
        return True

    def remesh(self, coupled, build: Build) -> None:
        """Re-make the mesh around the resolved particles of ``coupled`` (a
        :class:`~fdcoupling.coupling.CoupledStep` or
        :class:`~fdcoupling.coupling.hybrid.HybridStep`: its ``rows``) and move its flow
        onto it; the wall time goes to the step's ``times.remesh``."""
        with coupled.times.timing("remesh"):
            p, rows = coupled.dem.particles, coupled.rows
            old = coupled.solver
            # its flow is all the new solver takes: its matrices go before the new ones
            # come (never both at once: docs/performance.md, memory across remeshes)
            old.free_linear_algebra()
            domain = self.mesh_around(p.x[rows], p.radius[rows])
            forcing, solver, *more = build(domain)
            coupled.replace_fluid(solver, forcing, *more)
            solver.take_state(old)
            # the old solver and forcing sit in reference cycles (forms, functions):
            # collected only when Python's collector runs, which counts objects, not
            # bytes (8 spheres: +150 MB per remesh without this)
            del old
            gc.collect()
        self.remeshes += 1

    def state_dict(self) -> dict[str, np.ndarray]:
        """Where the particles were when the mesh was made: a restart re-makes that mesh."""
        return {"centres": self.centres.copy(), "radius": self.radius.copy(),
                "remeshes": np.array(self.remeshes)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> TaggedMesh:
        """The mesh of :meth:`state_dict` (the caller rebuilds the solver on it)."""
        self.remeshes = int(state["remeshes"])
        return self.mesh_around(state["centres"], state["radius"])

