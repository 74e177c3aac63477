# SPDX-License-Identifier: MIT
"""The coupled time step of unresolved CFD–DEM, in the order of the literature's algorithm
(Tsuji et al. 1993; Zhou et al. 2010; docs/method.md, "Unresolved coupling"):

1. DEM: advance the particles over the fluid step dt (sub-cycled at the DEM step, chosen
   from the Rayleigh time) with the fluid force of the last step held, its drag taken
   semi-implicitly;
2. locate and coarse-grain: the solid fraction, the exchange coefficient beta and the
   exchange momentum beta v_s on the fluid mesh, each particle's drag coefficient K_i from
   the closure at its fluid fraction and slip;
3. the volume-averaged fluid solve (model A or B, beta u^{n+1} implicit);
4. interpolate (the adjoint of 2) the velocity, pressure gradient and fluid fraction back
   to the particles;
5. the fluid force on each particle, F_i = K_i (u_i - v_i) plus the asked-for closures of
   :mod:`~fdcoupling.coupling.unresolved.forces` (model A's default: -V_i (grad p)_i),
   held for 1.

The two consistent forms (Zhou et al. 2010, sets I and II) give a homogeneous bed the same
force balance: model A puts -eps grad p in the fluid and -V grad p on the particles;
model B puts -grad p in the fluid and divides each particle's drag by its fluid fraction,
K_i = K(eps_i, ...) / eps_i, in both the particle's force and the fluid's exchange (so the
momentum the phases exchange still balances to round-off).

Gravity acts on the particles only, with buoyancy (the DEM's ``fluid_density``); the
fluid's pressure is the dynamic one, so its gradient carries the bed's weight.
"""

from __future__ import annotations

import typing

import numpy as np

from fdcoupling.coupling.base import (
    DRAG,
    HELD_VELOCITY,
    MAX_DIAMETER_PER_CELL,
    PARTICLE_FORCES,
    relaxation_time,
)
from fdcoupling.coupling.step import StepTimes
from fdcoupling.coupling.unresolved import forces as particle_forces
from fdcoupling.coupling.unresolved.drag import coefficient
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.forces import FLUID_CARRIED
from fdcoupling.dem.particles import registered
from fdcoupling.errors import InputError

__all__ = ["UnresolvedStep"]

#: the unresolved step's per-particle vectors and scalars, in the particles' registry
_VECTORS = ("hydro_force", "fluid_velocity")
_SCALARS = ("drag_coefficient", "fluid_fraction")


class UnresolvedStep:
    """A volume-averaged fluid solver, a DEM system and the fields between them.

    Args:
        solver: the ProjectionSolver (its dt is the coupling interval), made with
            ``volume_averaging=fields.volume_averaging``.
        dem: the DEM system (spheres), made with ``fluid_density`` = the fluid's (buoyancy).
        fields: the :class:`~fdcoupling.coupling.unresolved.fields.PhaseFields` on the
            solver's mesh.
        drag: the drag closure's name (:data:`~fdcoupling.coupling.unresolved.drag.CLOSURES`).
        particles: instead of a DEM (``dem = None``): particles held where they are, at
            their velocities (a fixed bed); the step then measures the force on them.
        forces: the fluid forces besides drag, by name
            (:data:`~fdcoupling.coupling.unresolved.forces.FORCES`); default
            :data:`~fdcoupling.coupling.base.PARTICLE_FORCES` of the fields' model. Model A
            needs ``"pressure-gradient"`` (leave it out only to study its effect: without
            it a bed is not carried by the pressure); model B refuses it and
            ``"viscous-stress"`` (its fluid carries both whole).
        members: the indices of the particles this step treats (the hybrid step's small
            ones, :class:`~fdcoupling.coupling.hybrid.HybridStep`); None: all. The DEM
            advance is then the hybrid step's.

    With distributed fields (``PhaseFields(distributed=True)``) each rank treats the
    particles a DEM that does not gather gives it
    (:class:`~fdcoupling.dem.lammps_engine.LammpsDEM` with ``gather=False``,
    its ``owned_rows``): no rank locates, deposits or reads every particle.

    The model (A or B) is the fields' (``fields.volume_averaging.model``), so that fluid
    and particles cannot disagree on it.
    """

    hydro_force = registered("hydro_force")
    fluid_velocity = registered("fluid_velocity")
    drag_coefficient = registered("drag_coefficient")
    fluid_fraction = registered("fluid_fraction")

    def __init__(self, solver, dem, fields: PhaseFields, *, drag: str = DRAG,
                 forces: typing.Iterable[str] | None = None, particles=None,
                 members: np.ndarray | None = None) -> None:
        if (dem is None) == (particles is None):
            raise InputError("coupling: give a DEM (free particles) or the particles (held "
                             "at their positions, a fixed bed)")
        p = self.particles = dem.particles if dem is not None else particles
        if p.dim != 3:
            raise InputError("coupling: unresolved coupling needs spheres (3D); its drag "
                             "closures are for spheres")
        if dem is not None and (dem.fluid_density is None
                                or not np.isclose(dem.fluid_density, solver.density)):
            raise InputError(f"coupling: give the DEM fluid_density = {solver.density:g} (the "
                             "fluid's): the particles' buoyancy is theirs to carry")
        coefficient(drag, np.ones(1), np.ones(1), np.ones(1), 1.0, 1.0)  # the name exists
        self.model = model = fields.volume_averaging.model
        forces = PARTICLE_FORCES[model] if forces is None else tuple(forces)
        doubled = [name for name in forces if model == "B" and name in FLUID_CARRIED]
        if doubled:
            raise InputError(f"coupling: model B's fluid carries the whole pressure gradient "
                             f"and viscous stress; its particles feel drag / eps instead: "
                             f"leave {', '.join(map(repr, doubled))} out of the forces (or "
                             "use model A)")
        self.distributed = fields.distributed
        if self.distributed and (dem is None or members is not None or dem.gathers):
            raise InputError("coupling: distributed phase fields need a DEM that keeps "
                             "each particle on one rank (the LAMMPS engine with "
                             "gather=False), for all of its particles")
        self.dem, self.drag = dem, drag
        self.members = members
        self.forces = particle_forces.make(forces)
        self._added_mass = np.zeros(0)
        for name in _VECTORS:
            p.register(name, (3,))
        for name in _SCALARS:
            p.register(name, fill=1.0 if name == "fluid_fraction" else 0.0)
        p.register(HELD_VELOCITY, (3,), fill=np.nan)
        self.times = StepTimes()
        self.replace_fluid(solver, fields)
        self._read()

    def replace_fluid(self, solver, fields: PhaseFields) -> None:
        """Go on with another solver and its fields (a remeshed fluid): the fields read
        the solver's quantities the closures need and hold the particles as they are now
        (their fraction, exchange and solid velocity, for the solver's next projection);
        what the particles last read of the fluid stays until the next step's read."""
        self.solver, self.fields = solver, fields
        self.h_min = fields.cell_size
        quantities: dict = {}
        for _, module in self.forces:
            quantities.update(module.fields(solver))
        fields.attach(solver, quantities)
        self.grow()
        self._deposit(dt=None)

    @property
    def rows(self) -> slice | np.ndarray:
        """The unresolved particles' rows of the particles' arrays (distributed: those
        whose state this rank holds)."""
        if self.distributed:
            return self.dem.owned_rows
        return slice(None) if self.members is None else self.members

    @property
    def _members(self) -> slice | np.ndarray:
        """The rows of every unresolved particle (sizes and densities are on every rank)."""
        return slice(None) if self.members is None else self.members

    def grow(self) -> None:
        """Particles were added: refuse any that are too large for the cells."""
        radius = self.particles.radius[self._members]
        if not len(radius):
            return
        per_cell = 2.0 * float(radius.max()) / self.h_min
        if per_cell > MAX_DIAMETER_PER_CELL:
            raise InputError(
                f"coupling: the largest particle spans {per_cell:.2f} of the smallest cells "
                f"(h = (6 V)^(1/3) = {self.h_min:.3g} m); unresolved coupling takes at most "
                f"{MAX_DIAMETER_PER_CELL:g}: coarsen the mesh, or use the resolved mode "
                "(at least 4 cells per diameter) or the hybrid mode for such particles")

    @property
    def relaxation_time(self) -> float:
        """The shortest particle relaxation time (s)."""
        p, rows = self.particles, self._members
        return relaxation_time(p.radius[rows], p.density[rows], self.solver.viscosity)

    # -- the parts ----------------------------------------------------------------------
    def _volumes(self) -> np.ndarray:
        p, rows = self.particles, self.rows
        return p.mass[rows] / p.density[rows]

    def _deposit(self, dt: float | None) -> None:
        """2: each particle's drag coefficient from its fluid fraction and slip, then the
        fields (the solver's matrices that hold the fluid fraction re-assembled)."""
        p, solver, rows = self.particles, self.solver, self.rows
        v, eps = p.v[rows], self.fluid_fraction[rows]
        slip = np.linalg.norm(self.fluid_velocity[rows] - v, axis=1)
        k = coefficient(self.drag, 2.0 * p.radius[rows], eps, slip, solver.density,
                        solver.viscosity)
        k = k / eps if self.model == "B" else k
        self.drag_coefficient[rows] = k
        self.fields.deposit(p.x[rows], self._volumes(), k, v, dt)
        solver.update_fluid_fraction()

    def _read(self) -> None:
        """4 and 5: the fluid at the particles, and the force held for the next DEM
        advance."""
        p, solver, rows = self.particles, self.solver, self.rows
        v = p.v[rows]
        fluid = self.fields.fluid_at(p.x[rows])
        self.fluid_velocity[rows], self.fluid_fraction[rows] = fluid.velocity, fluid.fraction
        slip = fluid.velocity - v
        force = self.drag_coefficient[rows, None] * slip
        state = particle_forces.ForceState(
            self._volumes(), 2.0 * p.radius[rows], v, slip, fluid.fraction, fluid.values,
            solver.density, solver.viscosity, solver.dt)
        for _, module in self.forces:
            force += module.force(state)
        self._added_mass = particle_forces.added_mass(self.forces, state)
        self.hydro_force[rows] = force

    def _semi_implicit(self) -> np.ndarray:
        """The external force for the DEM that realises the semi-implicit drag

            (m + m_a + dt K) (v^{n+1} - v^n) / dt = F^n + W + (m_a + dt K) dv^{n-1} / dt

        (W the buoyant weight, m_a the virtual mass if asked for): contacts keep acting on
        m alone, and a particle whose relaxation time is below dt relaxes to its slip
        instead of overshooting it. dv^{n-1} is what the last advance's velocity change fell
        short of the held forces' (contacts): drag and added mass act on the change the
        particle had, so one held still by contacts presses with F + W (reached at the rate
        (m_a + dt K) / (m + m_a + dt K) per step); without contacts it is zero.

        Records the velocity this force alone gives by the end of the advance (the next
        call's dv)."""
        p, dt, rows = self.dem.particles, self.solver.dt, self.rows
        m = p.mass[rows, None]
        weight = self.dem.m_eff[rows, None] * self.dem.gravity[None, :]
        implicit = dt * self.drag_coefficient[rows, None] + self._added_mass_of(len(m))
        short = np.nan_to_num(p[HELD_VELOCITY][rows] - p.v[rows])
        force = (self.hydro_force[rows] + weight + implicit * short / dt) / (
            1.0 + implicit / m) - weight
        p[HELD_VELOCITY][rows] = p.v[rows] + dt * (force + weight) / m
        return force

    def _added_mass_of(self, count: int) -> np.ndarray:
        """The virtual mass per particle of the last read (zero for particles added
        since)."""
        extra = np.zeros((count, 1))
        n = min(count, len(self._added_mass))
        extra[:n, 0] = self._added_mass[:n]
        return extra

    # -- the step -----------------------------------------------------------------------
    def step(self) -> None:
        """One coupled step of length ``solver.dt``."""
        timing, dt = self.times.timing, self.solver.dt
        if self.dem is not None:  # a fixed bed stays where it is
            with timing("dem"):
                self.dem.advance(dt, self._dem_force())                   # 1. DEM
        self.deposit(dt)                                                  # 2. fields
        with timing("fluid"):
            self.solver.step()                                            # 3. fluid
        self.read()                                                       # 4, 5.
        self.times.steps += 1

    def _dem_force(self) -> np.ndarray:
        """1's external force for every row of the DEM (distributed: this rank's rows
        set, the others' zero and not read)."""
        force = self._semi_implicit()
        if not self.distributed:
            return force
        full = np.zeros((len(self.particles), 3))
        full[self.rows] = force
        return full

    def external_force(self) -> np.ndarray:
        """1's external force on the members (held force, buoyant weight, semi-implicit
        drag), for a DEM advanced by another step (the hybrid one)."""
        return self._semi_implicit()

    def deposit(self, dt: float | None) -> None:
        """2: the fields from the particles (timed as the coupling's share)."""
        with self.times.timing("forcing"):
            self._deposit(dt)

    def read(self) -> None:
        """4, 5: the fluid at the particles and the force held for the next advance."""
        with self.times.timing("forcing"):
            self._read()

    def state_dict(self) -> dict[str, np.ndarray]:
        """What the particles' registry does not hold: the fluid fraction of the last
        deposit (for d eps / dt), in the global dof numbering (the same on every rank, as
        the rest of the coupling's state)."""
        fraction = self.fields.fraction
        imap = fraction.function_space.dofmap.index_map
        owned = imap.size_local
        comm = fraction.function_space.mesh.comm
        dofs = np.concatenate(comm.allgather(imap.local_to_global(
            np.arange(owned, dtype=np.int32))))
        full = np.empty(imap.size_global)
        full[dofs] = np.concatenate(comm.allgather(fraction.x.array[:owned]))
        return {"fraction": full}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` (the particles' registry holds the held force and the
        drag coefficients; the next step deposits the fields anew)."""
        fraction = self.fields.fraction
        imap = fraction.function_space.dofmap.index_map
        local = np.arange(imap.size_local + imap.num_ghosts, dtype=np.int32)
        fraction.x.array[:] = np.asarray(state["fraction"])[imap.local_to_global(local)]
