# SPDX-License-Identifier: MIT
"""The coupled time step of a resolved fluid–particle simulation, in the order of the
method (Uhlmann 2005; Breugem 2012; docs/method.md):

1. DEM: advance the particles over dt (sub-cycled) with the hydrodynamic force and torque
   of the previous step held (stabilised: virtual mass and a linearised drag taken
   implicitly; the DEM adds the squeeze-film force below a cell);
2. hand positions, velocities and angular velocities to the forcing (and stop if a
   particle has moved into cells too coarse for it);
3. tentative velocity u* (the fluid solver, with the implicit penalty's terms);
4. force and torque of the forcing on each particle (the direct forcing also corrects u*);
5. projection and pressure update (the fluid solver);
6. the rate of change of the momentum of the fluid inside each particle;
7. one sum over the ranks of 4 and 6; force and torque kept for the DEM of the next step.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time

import numpy as np

from fdcoupling.coupling.base import (
    COUPLING_ITERATIONS,
    COUPLING_TOLERANCE,
    HELD_OMEGA,
    HELD_VELOCITY,
    IMPLICIT_DRAG,
    LUBRICATION_MIN_GAP,
    LUBRICATION_RANGE,
    RUNNING_RESOLUTION,
    Forcing,
    Neighbours,
    RigidBodies,
    auto_virtual_mass,
)
from fdcoupling.dem.particles import registered
from fdcoupling.errors import InputError, SimulationError

__all__ = ["CoupledStep", "StepTimes"]


@dataclasses.dataclass
class StepTimes:
    """Accumulated wall time per part of the coupled step (seconds)."""

    dem: float = 0.0
    fluid: float = 0.0
    forcing: float = 0.0
    remesh: float = 0.0  # dynamic refinement: meshing, rebuilding, transfer
    steps: int = 0

    def shares(self) -> dict[str, float]:
        parts = ("dem", "fluid", "forcing") + (("remesh",) if self.remesh else ())
        total = sum(getattr(self, k) for k in parts)
        return {k: getattr(self, k) / total for k in parts} if total else {}

    @contextlib.contextmanager
    def timing(self, part: str):
        """Add the wall time of the block to ``part``."""
        start = time.perf_counter()
        try:
            yield
        finally:
            setattr(self, part, getattr(self, part) + time.perf_counter() - start)


#: the coupled step's per-particle vectors, kept in the particles' registry
_PER_PARTICLE = ("hydro_force", "hydro_torque", "accel_prev", "alpha_prev")


class CoupledStep:
    """A fluid solver, a DEM system and the forcing between them, advanced together.

    Args:
        solver: the ProjectionSolver (its dt is the coupling step), made with
            ``extra_terms=forcing.terms``.
        dem: the DEM system; its particles must have the fluid's dimension.
        forcing: a :class:`~fdcoupling.coupling.base.Forcing` (penalty or direct), not yet
            attached.
        virtual_mass: added-mass stabilisation, in units of the displaced fluid mass
            rho_f V: the particle is integrated as (m + m_v) dU/dt = F + m_v dU/dt|_previous,
            which converges to the same motion but keeps the explicit coupling stable near
            density ratio 1 (the fluid's added mass no longer outweighs the particle).
            Default: :func:`~fdcoupling.coupling.base.auto_virtual_mass`.
        implicit_drag: the linearised drag -D (U^{n+1} - U^n) taken implicitly, D in units
            of the Stokes drag, grown by R / gap near walls and particles
            (:meth:`_drag_rates`, :meth:`_gap_factor`): the explicit force alone oscillates
            where the drag per velocity is large against m / dt (next to a wall, near
            density ratio 1, dt near the relaxation time). 0: the explicit update.
        lubrication_range: the gap, in cells of the finest mesh size, from which the DEM
            adds the squeeze-film force the mesh no longer resolves
            (:mod:`fdcoupling.dem.contact.lubrication`); 0: off.
        lubrication_min_gap: the gap below which that force stops growing (roughness), in
            units of the smallest particle diameter.
        coupling_iterations: the most times a step is taken while the particles' load
            converges (:meth:`_converged_step`); 1: the partitioned step, whose particles
            move with the last step's load. Dense packings near density ratio 1, whose
            added mass outweighs the virtual mass, need more than one.
        coupling_tolerance: a step has converged when the load the fluid gives at its end
            differs from the one the particles moved with by this much of the load and
            the submerged weight.
        members: the indices of the DEM's particles this step resolves (the hybrid step's
            large ones, :class:`~fdcoupling.coupling.hybrid.HybridStep`); None: all. The
            others are not forced, feel no lubrication and do not count in the
            neighbourhood; the DEM advance is then the hybrid step's.

    Its per-particle state lives in the particles' registry: the hydrodynamic force and
    torque held for the next DEM advance, the accelerations of the last step (virtual
    mass) and the smallest cell under each particle (how far the mesh resolves its gaps).
    """

    hydro_force = registered("hydro_force", "dem.particles")
    hydro_torque = registered("hydro_torque", "dem.particles")
    _a_prev = registered("accel_prev", "dem.particles")
    _alpha_prev = registered("alpha_prev", "dem.particles")
    _v_held = registered(HELD_VELOCITY, "dem.particles")
    _omega_held = registered(HELD_OMEGA, "dem.particles")
    _cell_size = registered("cell_size", "dem.particles")

    def __init__(self, solver, dem, forcing: Forcing, *, virtual_mass: float | None = None,
                 implicit_drag: float = IMPLICIT_DRAG,
                 lubrication_range: float = LUBRICATION_RANGE,
                 lubrication_min_gap: float = LUBRICATION_MIN_GAP,
                 coupling_iterations: int = COUPLING_ITERATIONS,
                 coupling_tolerance: float = COUPLING_TOLERANCE,
                 members: np.ndarray | None = None) -> None:
        if not isinstance(forcing, Forcing):
            raise InputError(f"coupling: {type(forcing).__name__} is not a Forcing "
                             "(fdcoupling.coupling.base.Forcing)")
        self.solver, self.dem, self.forcing = solver, dem, forcing
        self.members = members
        if virtual_mass is None:
            virtual_mass = auto_virtual_mass(dem.particles.density[self.rows], solver.density)
        self.virtual_mass = float(virtual_mass)
        self.implicit_drag = float(implicit_drag)
        if not (int(coupling_iterations) == coupling_iterations and coupling_iterations >= 1):
            raise InputError(f"coupling: coupling_iterations must be a whole number >= 1, got "
                             f"{coupling_iterations}")
        if not (np.isfinite(coupling_tolerance) and coupling_tolerance > 0):
            raise InputError(f"coupling: coupling_tolerance must be a positive number, got "
                             f"{coupling_tolerance}")
        self.coupling_iterations = int(coupling_iterations)
        self.coupling_tolerance = float(coupling_tolerance)
        #: fluid passes taken (several per strongly coupled step), steps that stopped at
        #: ``coupling_iterations`` unconverged, the last strongly coupled pass's load
        #: residual (relative: :meth:`_converged_step`) and the largest an unconverged step
        #: stopped with
        self.passes, self.unconverged_steps, self.residual = 0, 0, 0.0
        self.unconverged_residual = 0.0
        #: each step's first pass's load residual since the start (or the restart): how far
        #: off the fluid's load at the step's end the partitioned step moved the particles
        self.lags: list[float] = []
        self._lubrication = (lubrication_range, lubrication_min_gap)
        self._attach(solver, forcing)
        self.times = StepTimes()
        p = dem.particles
        for name in _PER_PARTICLE:
            p.register(name, (3,))
        for name in (HELD_VELOCITY, HELD_OMEGA):
            p.register(name, (3,), fill=np.nan)
        # the smallest cell under each particle at the last update (the finest of the mesh
        # until the first)
        p.register("cell_size", fill=forcing.h_min)
        self._neighbours: Neighbours | None = None

    @property
    def rows(self) -> slice | np.ndarray:
        """The resolved particles' rows of the DEM's arrays."""
        return slice(None) if self.members is None else self.members

    def _attach(self, solver, forcing: Forcing) -> None:
        """Check the mesh resolves the particles, attach the forcing, and set the
        lubrication range from the mesh's finest cells."""
        dem = self.dem
        radius = dem.particles.radius[self.rows]
        forcing.check_resolution(dem.particles.x[self.rows], radius)
        forcing.attach(solver)
        reach, min_gap = self._lubrication
        if reach > 0:
            dem.enable_lubrication(solver.viscosity, reach * forcing.h_min,
                                   min_gap * 2 * float(radius.min()), rows=self.members)

    def replace_fluid(self, solver, forcing: Forcing) -> None:
        """Go on with another solver and forcing (a remeshed fluid, before or after
        ``solver`` takes the flow over); the particles and their held forces stay."""
        self._attach(solver, forcing)
        self.solver, self.forcing = solver, forcing

    # -- per-particle state ---------------------------------------------------------------
    def grow(self) -> None:
        """Particles were added to the DEM: check that the mesh resolves them (their state
        grew with the particles' registry: no hydrodynamic force yet)."""
        p = self.dem.particles
        self.forcing.check_resolution(p.x[self.rows], p.radius[self.rows])
        if self._lubrication[0] > 0 and self.members is not None:
            self.dem.lubricate(self.members)  # the members only: a poured small one not

    def state_dict(self) -> dict[str, np.ndarray]:
        """What the particles' registry does not hold: nothing (the held forces, the last
        accelerations and the held velocities are per particle)."""
        return {}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` (a checkpoint's ``first`` of earlier versions is not
        needed: the registry's zero accelerations are a first step's)."""

    # -- the stabilised particle update -------------------------------------------------
    def _neighbourhood(self) -> Neighbours:
        """The k-d tree over the particle centres, rebuilt only when they moved."""
        p, rows = self.dem.particles, self.rows
        centres = p.x[rows, :p.dim]
        if self._neighbours is None or not self._neighbours.matches(centres):
            self._neighbours = Neighbours(centres, p.radius[rows])
        return self._neighbours

    def _drag_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """dt D / m and dt D_r / I of the semi-implicit drag, per particle.

        D is ``implicit_drag`` times the Stokes drag per velocity, D_r the Stokes torque per
        angular velocity, both times :meth:`_gap_factor`: 3 pi mu d and pi mu d^3 for a
        sphere; 18 mu V / d^2 (the relaxation time rho_p d^2 / 18 mu of the time-step
        choice; an unbounded cylinder has no Stokes drag) and pi mu d^2 (exact) for a disk.
        """
        p, mu, dt, rows = self.dem.particles, self.solver.viscosity, self.solver.dt, self.rows
        d, mass = 2 * p.radius[rows], p.mass[rows]
        volume = mass / p.density[rows]
        if p.dim == 3:
            drag, spin = 3 * np.pi * mu * d, np.pi * mu * d**3
        else:
            drag, spin = 18 * mu * volume / d**2, np.pi * mu * d**2
        k = self.implicit_drag * dt * self._gap_factor()
        return k * drag / mass, k * spin / p.inertia[rows]

    def _gap_factor(self) -> np.ndarray:
        """R / gap to the nearest wall or particle, at least 1: how the drag per velocity
        grows near contact (the leading lubrication term of a sphere approaching a wall,
        Brenner 1961). The gap is taken no smaller than half the smallest cell under the
        particle: below it the mesh resolves no film, and the drag stops growing. Walls: the
        DEM's planes, cylinders and triangle meshes (only gaps below R matter)."""
        p, rows = self.dem.particles, self.rows
        radius = p.radius[rows]
        gap = self.dem.walls.gaps(p.x[rows], radius, float(radius.max()) if len(radius) else 0.0)
        gap = np.minimum(gap, self._neighbourhood().surface_gaps())
        floor = 0.5 * self._cell_size[rows]
        floor = np.where(np.isfinite(floor) & (floor > 0), floor, radius)
        return np.maximum(1.0, radius / np.maximum(gap, floor))

    def _stabilised(self, added: tuple | None = None):
        """External force and torque for the DEM that realise the stabilised update

            (m + m_v + dt D) (U^{n+1} - U^n) / dt = F^n + W + m_v a^{n-1} + D dU^{n-1}

        (W the buoyant weight, F^n the hydrodynamic force of the last step, a^{n-1} the
        acceleration the held forces gave in the step before, zero before the first, so
        that the virtual mass m_v's impulses sum to its last step's, m_v a^N dt, and give
        the particles no momentum the fluid did not; D the linearised drag taken
        implicitly). The DEM divides by the particle mass m; the force given to it makes
        gravity and the hydrodynamic force act on m + m_v + dt D, while contact forces keep
        acting on m alone (the DEM's time step and contact dynamics are those of the real
        particle). dU^{n-1} is what the last advance's velocity change fell short of the
        held forces' (contacts, lubrication): the drag is implicit in the change the
        particle had, so a particle held still by contacts presses with F + W, not
        (F + W) / (1 + dt D / m); without contacts it is zero. Neither term changes a
        steady motion.

        Records the velocities these forces alone give by the end of the advance (the next
        call's dU). ``added``: :meth:`_added_inertia` where the caller has it already.
        """
        p, rows, dt = self.dem.particles, self.rows, self.solver.dt
        # copies: the step writes the new held force into the registry in place
        held_force, held_torque = self.hydro_force[rows].copy(), self.hydro_torque[rows].copy()
        if self.virtual_mass == 0 and self.implicit_drag == 0:
            return held_force, held_torque
        m, inertia = p.mass[rows, None], p.inertia[rows, None]
        vm, rate, spin_rate = added if added is not None else self._added_inertia()
        # zero before the first step and for particles added since: released unaccelerated
        a_prev, alpha_prev = self._a_prev[rows], self._alpha_prev[rows]
        short = np.nan_to_num(self._v_held[rows] - p.v[rows])
        short_spin = np.nan_to_num(self._omega_held[rows] - p.omega[rows])
        weight = self.dem.m_eff[rows, None] * self.dem.gravity[None, :]
        drive = held_force + weight + m * (vm * a_prev + rate * short / dt)
        force = drive / (1.0 + vm + rate) - weight
        torque = (held_torque + inertia * (vm * alpha_prev + spin_rate * short_spin / dt)) / (
            1.0 + vm + spin_rate)
        self._v_held[rows] = p.v[rows] + dt * (force + weight) / m
        self._omega_held[rows] = p.omega[rows] + dt * torque / inertia
        return force, torque

    def _added_inertia(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """m_v / m, dt D / m and dt D_r / I of the stabilised update, per particle (n x 1)."""
        p, rows = self.dem.particles, self.rows
        vm = self.virtual_mass * self.solver.density / p.density[rows, None]
        rate, spin_rate = (r[:, None] for r in self._drag_rates())
        return vm, rate, spin_rate

    def _check_resolution(self) -> None:
        """Stop when a particle has moved into cells too coarse for the forcing."""
        size = self.forcing.resolution
        if not len(size):
            return
        minimum = self.forcing.min_cells_per_diameter * RUNNING_RESOLUTION
        p = self.dem.particles
        per_d = 2 * p.radius[self.rows] / size
        worst = int(np.argmin(per_d))  # among the forced particles
        if per_d[worst] < minimum:
            where = np.round(p.x[self.rows][worst, :p.dim], 6).tolist()
            row = int(np.arange(len(p))[self.rows][worst])  # the DEM's numbering
            found = (f"is resolved by {per_d[worst]:.2f} cells per diameter"
                     f" (smallest cell under it {size[worst]:.3g})" if np.isfinite(size[worst])
                     else "covers no cell midpoint of the mesh")
            raise SimulationError(
                f"coupling: particle {row} at {where} {found} at t = {self.solver.t:.6g}; "
                f"below {minimum:g} cells per diameter the forcing is not resolved: refine the "
                "mesh along the particle's path (domain.refine_path, meshing.Refinement)")

    # -- the step -----------------------------------------------------------------------
    def bodies(self) -> RigidBodies:
        """The resolved particles' state (copies)."""
        p, rows = self.dem.particles, self.rows
        return RigidBodies(p.x[rows].copy(), p.v[rows].copy(), p.omega[rows].copy(),
                           p.radius[rows].copy())

    def external_load(self) -> tuple[np.ndarray, np.ndarray]:
        """1's external force and torque on the members (:meth:`_stabilised`), for a DEM
        advanced by another step (the hybrid one)."""
        return self._stabilised()

    def step(self) -> None:
        """One coupled step of length ``solver.dt`` (taken again until the particles' load
        converges where ``coupling_iterations`` > 1)."""
        if self.coupling_iterations > 1:
            self._converged_step()
            return
        before = self.bodies()
        with self.times.timing("dem"):
            force, torque = self._stabilised()
            self.dem.advance(self.solver.dt, force, torque)                # 1. DEM
        self.fluid_step(before, force, torque)

    def _converged_step(self) -> None:
        """The step taken again until the load the fluid gives at its end is the one the
        particles moved with, a fixed point (docs/method.md, "Strong coupling"). The first
        pass is the partitioned step. Each further pass starts the DEM and the fluid again
        from the step's start, with the load moved towards the fluid's by the stabilised
        update's own relaxation, 1 / (1 + m_v / m + dt D / m) per particle, times Aitken's
        factor (Irons & Tuck 1969; Kuettler & Wall 2008, Comput. Mech. 43:61), which finds
        the step length of the slowest or diverging mode (a packing's collective added
        mass). What converges is m (U^{n+1} - U^n) / dt = F^{n+1} + W + contacts: the
        virtual mass and the linearised drag shape only the path to it."""
        solver, dem, rows, dt = self.solver, self.dem, self.rows, self.solver.dt
        p = dem.particles
        with self.times.timing("dem"):
            start = dem.state_dict()
            before = self.bodies()
            vm, rate, spin_rate = added = self._added_inertia()  # the gaps, once per step
            force, torque = self._stabilised(added)
        flow = solver.snapshot()
        n, steps = len(force), self.times.steps
        relax = np.concatenate([np.broadcast_to(1.0 / (1.0 + vm + rate), force.shape),
                                np.broadcast_to(1.0 / (1.0 + vm + spin_rate), torque.shape)])
        weight = dem.m_eff[rows, None] * dem.gravity[None, :]
        load, factor, last = np.concatenate([force, torque]), 1.0, None
        for k in range(self.coupling_iterations):
            if k:
                with self.times.timing("dem"):
                    dem.load_state_dict(start)
                solver.rewind(flow)
            with self.times.timing("dem"):
                dem.advance(dt, load[:n], load[n:])
            self.fluid_step(before, load[:n], load[n:], first=not k)
            residual = np.concatenate([self.hydro_force[rows], self.hydro_torque[rows]]) - load
            if self.residual <= self.coupling_tolerance:
                break
            if k == self.coupling_iterations - 1:
                self.unconverged_steps += 1
                self.unconverged_residual = max(self.unconverged_residual, self.residual)
                break
            move = relax * residual
            if last is not None:  # Aitken: the secant along the last two moves
                change = move - last
                squared = float(np.vdot(change, change))
                if squared > 0:
                    factor = -factor * float(np.vdot(last, change)) / squared
            last = move
            load = load + factor * move
        self.times.steps = steps + 1
        # the velocities the final load alone gives (contacts aside): the next update's dU
        self._v_held[rows] = before.v + dt * (load[:n] + weight) / p.mass[rows, None]
        self._omega_held[rows] = before.omega + dt * load[n:] / p.inertia[rows, None]

    def fluid_step(self, before: RigidBodies, force: np.ndarray, torque: np.ndarray, *,
                   first: bool = True) -> None:
        """2-7 after the DEM advanced with the external ``force`` and ``torque`` of
        :meth:`_stabilised` from the state ``before``; then the load residual of this pass
        (:attr:`residual`), kept in :attr:`lags` for a step's ``first`` pass."""
        p, dt, solver, forcing, timing = (self.dem.particles, self.solver.dt, self.solver,
                                          self.forcing, self.times.timing)
        rows = self.rows
        with timing("forcing"):
            bodies = self.bodies()
            forcing.update(bodies, self._neighbourhood())                  # 2. hand over
            self._cell_size[rows] = forcing.cell_size
            self._check_resolution()
        with timing("fluid"):
            solver.tentative()                                            # 3. u*
        with timing("forcing"):
            forcing.measure(solver)                                       # 4. F, T
        with timing("fluid"):
            solver.project()                                              # 5. projection
        with timing("forcing"):
            forcing.momentum_change(before)                               # 6. inner fluid
            hydro_force, hydro_torque, change, angular = forcing.reduce()  # 7. one sum
        self.hydro_force[rows] = hydro_force + change / dt
        self.hydro_torque[rows] = hydro_torque + angular / dt
        # the acceleration the held forces gave (contacts excluded: a collision's impulse
        # must not come back as a virtual-mass force in the next step; without contacts
        # it is exactly the velocity change over the step)
        weight = self.dem.m_eff[rows, None] * self.dem.gravity[None, :]
        self._a_prev[rows] = (force + weight) / p.mass[rows, None]
        self._alpha_prev[rows] = torque / p.inertia[rows, None]
        if p.dim == 2:
            self.hydro_force[:, 2] = 0.0
            self.hydro_torque[:, :2] = 0.0
        self.times.steps += 1
        self.passes += 1
        self.residual = self._load_residual(force, torque)
        if first:
            self.lags.append(self.residual)

    def _load_residual(self, force: np.ndarray, torque: np.ndarray) -> float:
        """How far the fluid's load at the step's end is from the ``force`` and ``torque``
        the particles moved with: the force's difference relative to the fluid's force plus
        the submerged weight (in 2-norms over the particles), the torque's relative to the
        fluid's torque plus that scale times the largest radius (the lever)."""
        p, rows = self.dem.particles, self.rows
        if not len(force):
            return 0.0
        given_force, given_torque = self.hydro_force[rows], self.hydro_torque[rows]
        weight = self.dem.m_eff[rows, None] * self.dem.gravity[None, :]
        scale = np.linalg.norm(given_force) + np.linalg.norm(weight)
        lever = float(p.radius[rows].max())
        return max(float(np.linalg.norm(given_force - force)) / max(scale, 1e-300),
                   float(np.linalg.norm(given_torque - torque))
                   / max(float(np.linalg.norm(given_torque)) + lever * scale, 1e-300))

    @property
    def passes_per_step(self) -> float:
        """Fluid passes per step taken (1 partitioned)."""
        return self.passes / max(self.times.steps, 1)

    def lag(self) -> dict[str, float]:
        """The median and the largest of :attr:`lags`, and how many steps they cover."""
        lags = np.asarray(self.lags)
        return {"median": float(np.median(lags)) if len(lags) else 0.0,
                "largest": float(lags.max()) if len(lags) else 0.0, "steps": len(lags)}
