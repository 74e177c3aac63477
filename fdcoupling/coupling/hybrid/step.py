# SPDX-License-Identifier: MIT
"""The hybrid coupled step: resolved (large) and unresolved (small) particles in one
volume-averaged fluid and one DEM (docs/method.md, "Hybrid coupling"). The literature's
order (the 2017 ANSYS/Fluent hybrid) is the unresolved step for the small particles, then
the resolved step for the large ones; with one fluid and one DEM both share the DEM
advance and the fluid solve:

1. DEM: both populations advance together over dt (sub-cycled at the DEM step; contacts
   within and between them by their materials' laws), the large ones with the resolved
   step's stabilised held force and torque, the small ones with the unresolved step's
   semi-implicit drag;
2. the small particles coarse-grained (fluid fraction, exchange coefficient and
   momentum), kept out of the large particles' balls (the forcing's rigid fluid is not
   porous: :meth:`~fdcoupling.coupling.unresolved.fields.PhaseFields.exclude`);
3. the resolved forcing handed the large particles, the tentative velocity with the drag
   implicit (and the penalty, or then the direct forcing's correction), the large
   particles' force and torque, the projection;
4. the fluid read back at the small particles (the adjoint of 2) and their force held.

The fluid's pressure is the dynamic one for both (gravity on the particles, with
buoyancy), so the force the forcing measures on a large particle carries the pressure
gradient of the bed around it and the small particles resting on it push by contact.

The squeeze-film lubrication below a cell acts between the large particles and between
them and the walls, as in the resolved step; not on a pair with a small particle, whose
drag closure already holds the fluid's resistance (it would count twice).
"""

from __future__ import annotations

import typing

import numpy as np

from fdcoupling.coupling.base import (
    DRAG,
    IMPLICIT_DRAG,
    LUBRICATION_MIN_GAP,
    LUBRICATION_RANGE,
    Forcing,
    RigidBodies,
)
from fdcoupling.coupling.step import CoupledStep, StepTimes
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.errors import InputError

__all__ = ["HybridStep"]


class HybridStep:
    """A fluid solver, one DEM and both couplings between them.

    Args:
        solver: the ProjectionSolver, made with ``extra_terms=forcing.terms`` and
            ``volume_averaging=fields.volume_averaging``.
        dem: the DEM of all particles (spheres), with ``fluid_density`` the fluid's; None
            with ``particles``: every particle held where it is (a fixed bed around
            resolved bodies at rest or at their velocities; the step measures the forces).
        forcing: the resolved particles' forcing (penalty or direct), not yet attached.
        fields: the small particles'
            :class:`~fdcoupling.coupling.unresolved.fields.PhaseFields`.
        resolved: per particle, True for those the forcing resolves
            (:func:`~fdcoupling.coupling.hybrid.classification.classify`).
        held: per particle, True for resolved particles held in place in the DEM (the
            small particles collide with them; :attr:`contact_force` measures what they
            push with); default none.
        drag, forces: the unresolved particles' closures
            (:class:`~fdcoupling.coupling.unresolved.step.UnresolvedStep`).
        virtual_mass, implicit_drag, lubrication_range, lubrication_min_gap: the
            resolved particles' stabilisation and their lubrication below a cell, between
            them and against the walls (:class:`~fdcoupling.coupling.step.CoupledStep`).
    """

    def __init__(self, solver, dem, forcing: Forcing, fields: PhaseFields, *,
                 resolved: np.ndarray, held: np.ndarray | None = None, drag: str = DRAG,
                 forces: typing.Iterable[str] | None = None,
                 virtual_mass: float | None = None,
                 implicit_drag: float = IMPLICIT_DRAG,
                 lubrication_range: float = LUBRICATION_RANGE,
                 lubrication_min_gap: float = LUBRICATION_MIN_GAP, particles=None) -> None:
        if (dem is None) == (particles is None):
            raise InputError("coupling: give a DEM (free particles) or the particles (held "
                             "where they are)")
        p = self.particles = dem.particles if dem is not None else particles
        resolved = np.asarray(resolved, dtype=bool)
        held = np.zeros(len(p), dtype=bool) if held is None else np.asarray(held, dtype=bool)
        for name, flags in (("resolved", resolved), ("held", held)):
            if flags.shape != (len(p),):
                raise InputError(f"coupling: give one {name} flag per particle ({len(p)}), "
                                 f"got {flags.shape}")
        if np.any(held & ~resolved):
            raise InputError("coupling: only resolved particles can be held in the hybrid "
                             "step (a fixed bed of small ones: give particles, no DEM)")
        if p.dim != 3:
            raise InputError("coupling: hybrid coupling needs spheres (3D), as the unresolved "
                             "closures do")
        self.solver, self.dem, self.forcing, self.fields = solver, dem, forcing, fields
        p.register("hydro_force", (3,))  # the sub-steps' shared held force (kept if there)
        self.large, self.small = np.flatnonzero(resolved), np.flatnonzero(~resolved)
        self.held = np.flatnonzero(held)
        #: per held particle, the mean contact force of the last step (n_held x 3)
        self.contact_force = np.zeros((len(self.held), 3))
        self.times = StepTimes()
        self.resolved = self.unresolved = None
        if len(self.large) and dem is not None:
            self.resolved = CoupledStep(solver, dem, forcing, virtual_mass=virtual_mass,
                                        implicit_drag=implicit_drag,
                                        lubrication_range=lubrication_range,
                                        lubrication_min_gap=lubrication_min_gap,
                                        members=self.large)
            self.resolved.times = self.times
        elif len(self.large):
            self._prescribe(solver, forcing)
        self._exclude()
        if len(self.small):
            self.unresolved = UnresolvedStep(solver, dem, fields, drag=drag, forces=forces,
                                             particles=None if dem is not None else p,
                                             members=self.small)
            self.unresolved.times = self.times

    @property
    def rows(self) -> np.ndarray:
        """The resolved particles' rows (what a following mesh refines around)."""
        return self.large

    def replace_fluid(self, solver, forcing: Forcing, fields: PhaseFields) -> None:
        """Go on with another solver, forcing and phase fields (a remeshed fluid; call it
        before ``solver`` takes the flow over: its projection needs the fields): the large
        particles kept out of the new fields, the small ones deposited in them."""
        self.solver, self.forcing, self.fields = solver, forcing, fields
        self._exclude()
        if self.unresolved is not None:
            self.unresolved.replace_fluid(solver, fields)
        if self.resolved is not None:
            self.resolved.replace_fluid(solver, forcing)
        elif len(self.large):
            self._prescribe(solver, forcing)

    def _prescribe(self, solver, forcing: Forcing) -> None:
        """The large particles as bodies with a prescribed motion (no DEM): the forcing
        measures their force in every ``solver.step()``."""
        p = self.particles
        forcing.check_resolution(p.x[self.large], p.radius[self.large])
        forcing.attach(solver, prescribed=True)

    def _exclude(self) -> None:
        p = self.particles
        self.fields.exclude(p.x[self.large], p.radius[self.large])

    @property
    def relaxation_time(self) -> float:
        """The small particles' shortest relaxation time (s); inf without any."""
        return self.unresolved.relaxation_time if self.unresolved is not None else np.inf

    @property
    def hydro_force(self) -> np.ndarray:
        """The fluid force on every particle (n x 3) held for the next DEM advance (the
        dynamic pressure's: add rho_f V g for the whole)."""
        return self.particles["hydro_force"]

    def _advance(self) -> tuple[np.ndarray, np.ndarray] | None:
        """1: both populations in one DEM advance (the resolved members' external load
        returned); the held particles put back, what pushed them measured."""
        p, dt, held = self.particles, self.solver.dt, self.held
        resolved, unresolved = self.resolved, self.unresolved
        force, torque = np.zeros((len(p), 3)), np.zeros((len(p), 3))
        load = None
        if resolved is not None:
            load = resolved.external_load()
            force[self.large], torque[self.large] = load
        if unresolved is not None:
            force[self.small] = unresolved.external_force()
        if len(held):  # no weight, no fluid load: the contacts alone move them in the step
            force[held] = -self.dem.m_eff[held, None] * self.dem.gravity[None, :]
            torque[held] = 0.0
            x, v, omega = p.x[held].copy(), p.v[held].copy(), p.omega[held].copy()
        self.dem.advance(dt, force, torque)
        if len(held):
            self.contact_force = p.mass[held, None] * (p.v[held] - v) / dt
            p.x[held], p.v[held], p.omega[held] = x, v, omega
        return load

    def step(self) -> None:
        """One coupled step of length ``solver.dt``."""
        dt, resolved, unresolved = self.solver.dt, self.resolved, self.unresolved
        before = resolved.bodies() if resolved is not None else None
        load = None
        if self.dem is not None:
            with self.times.timing("dem"):
                load = self._advance()                                     # 1. DEM
        if unresolved is not None:
            with self.times.timing("forcing"):
                self._exclude()
            unresolved.deposit(dt)                                         # 2. fields
        if resolved is not None:
            resolved.fluid_step(before, *load)                             # 3. resolved
        else:
            if len(self.large):  # at their prescribed motion
                p = self.particles
                with self.times.timing("forcing"):
                    self.forcing.update(RigidBodies(
                        p.x[self.large], p.v[self.large], p.omega[self.large],
                        p.radius[self.large]))
            with self.times.timing("fluid"):
                self.solver.step()
            if len(self.large):
                self.particles["hydro_force"][self.large] = self.forcing.force
            self.times.steps += 1
        if unresolved is not None:
            unresolved.read()                                              # 4. back

    def grow(self, resolved: np.ndarray | None = None) -> None:
        """Particles were appended to the DEM (poured): ``resolved`` says which of the new
        ones the forcing resolves (default: none); each sub-step checks its new members."""
        n = len(self.particles)
        new = np.arange(len(self.large) + len(self.small), n)
        flags = (np.zeros(len(new), dtype=bool) if resolved is None
                 else np.asarray(resolved, dtype=bool))
        if flags.shape != new.shape:
            raise InputError(f"coupling: give one resolved flag per new particle "
                             f"({len(new)}), got {flags.shape}")
        self._members(np.concatenate([self.large, new[flags]]),
                      np.concatenate([self.small, new[~flags]]))
        for sub in (self.resolved, self.unresolved):
            if sub is not None:
                sub.grow()

    def _members(self, large: np.ndarray, small: np.ndarray) -> None:
        """The particles each sub-step treats."""
        for name, rows, sub in (("resolved", large, self.resolved),
                                ("unresolved", small, self.unresolved)):
            if len(rows) and sub is None:
                raise InputError(f"coupling: the hybrid step was built without {name} "
                                 f"particles and cannot take {name} ones now")
        self.large, self.small = large.astype(np.intp), small.astype(np.intp)
        if self.resolved is not None:
            self.resolved.members = self.large
        if self.unresolved is not None:
            self.unresolved.members = self.small

    def state_dict(self) -> dict[str, np.ndarray]:
        """Which particles are resolved, and the sub-steps' state (what the particles'
        registry does not hold)."""
        out = {"large": self.large, "small": self.small}
        for name, sub in (("resolved", self.resolved), ("unresolved", self.unresolved)):
            if sub is not None:
                out.update({f"{name}.{k}": v for k, v in sub.state_dict().items()})
        return out

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict`."""
        if "large" in state:  # (the particles poured before the checkpoint among them)
            self._members(state["large"], state["small"])
        for name, sub in (("resolved", self.resolved), ("unresolved", self.unresolved)):
            if sub is not None:
                sub.load_state_dict({k.split(".", 1)[1]: v for k, v in state.items()
                                     if k.startswith(name + ".")})
