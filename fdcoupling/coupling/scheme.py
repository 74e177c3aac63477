# SPDX-License-Identifier: MIT
"""The coupled time step, in the order of DESIGN.md §4.

1. DEM: advance the particles over dt (sub-cycled) with the hydrodynamic force and
   torque of the previous step held (with the virtual-mass stabilisation);
2. pass positions, velocities and angular velocities to the forcing;
3. tentative velocity u* (the fluid solver) with the implicit penalty, or without
   particles for the direct forcing;
4. locate the quadrature points (or dofs) near each particle and take the force and
   torque of the forcing (a pre-projection hook of the solver);
5. add the rate of change of the momentum of the fluid inside the particle (measured at
   the quadrature points by the penalty forcing, rho_f V dU/dt for the direct forcing);
6. keep force and torque for the DEM of the next step;
7. projection and pressure update (the fluid solver, after the hook).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from fdcoupling.coupling.forcing import RigidBodies

__all__ = ["CoupledSimulation", "StepTimes"]


@dataclasses.dataclass
class StepTimes:
    """Accumulated wall time per part of the coupled step (seconds)."""

    dem: float = 0.0
    fluid: float = 0.0
    forcing: float = 0.0
    steps: int = 0

    def shares(self) -> dict[str, float]:
        total = self.dem + self.fluid + self.forcing
        return {k: getattr(self, k) / total for k in ("dem", "fluid", "forcing")} if total else {}


class CoupledSimulation:
    """A fluid solver, a DEM system and the forcing between them.

    Args:
        solver: the ProjectionSolver (its dt is the coupling step), made with
            ``extra_terms=forcing.terms``.
        dem: the DEM system; its particles must have the fluid's dimension.
        forcing: a PenaltyForcing or DirectForcing, not yet attached.
        virtual_mass: added-mass stabilisation, in units of the displaced fluid mass
            rho_f V: the particle is integrated as (m + m_v) dU/dt = F + m_v dU/dt|_previous,
            which converges to the same motion but keeps the explicit coupling stable near
            density ratio 1 (the fluid's added mass no longer outweighs the particle).
    """

    def __init__(self, solver, dem, forcing, *, virtual_mass: float = 1.0) -> None:
        self.solver, self.dem, self.forcing = solver, dem, forcing
        self.virtual_mass = float(virtual_mass)
        forcing.check_resolution(dem.particles.radius)
        forcing.attach(solver)
        # time the force measurement (a hook) with the forcing, not with the fluid
        hook = solver.pre_projection_hooks.pop()
        solver.pre_projection_hooks.append(lambda s: self._timed(hook, s))
        self.times = StepTimes()
        n = len(dem.particles)
        self.hydro_force = np.zeros((n, 3))
        self.hydro_torque = np.zeros((n, 3))
        self._forcing_time = 0.0
        self._momentum, self._angular = self._rigid_momentum()
        self._a_prev = self._alpha_prev = None  # accelerations of the last step

    def grow(self, n_old: int) -> None:
        """Particles were added to the DEM after the first ``n_old``: extend the coupling's
        per-particle state (no hydrodynamic force yet; rigid inner momentum)."""
        grow = len(self.dem.particles) - n_old
        pad = np.zeros((grow, 3))
        self.hydro_force = np.concatenate([self.hydro_force, pad])
        self.hydro_torque = np.concatenate([self.hydro_torque, pad])
        momentum, angular = self._rigid_momentum()
        self._momentum = np.concatenate([self._momentum, momentum[n_old:]])
        self._angular = np.concatenate([self._angular, angular[n_old:]])
        if self._a_prev is not None:
            gravity = np.tile(self.dem.gravity, (grow, 1))
            self._a_prev = np.concatenate([self._a_prev, gravity * 0.0])
            self._alpha_prev = np.concatenate([self._alpha_prev, pad])
        self.forcing.check_resolution(self.dem.particles.radius)

    def _stabilised(self):
        """External force and torque for the DEM that realise the virtual-mass scheme.

        The DEM divides by the particle mass m; the force given to it makes gravity and
        the hydrodynamic force act on m + m_v, while contact forces keep acting on m alone
        (the DEM's time step and contact dynamics are those of the real particle).
        """
        p = self.dem.particles
        if self.virtual_mass == 0 or self._a_prev is None:
            return self.hydro_force, self.hydro_torque
        rho_f = self.solver.density
        m, inertia = p.mass[:, None], p.inertia[:, None]
        mv = self.virtual_mass * rho_f * (p.mass / p.density)[:, None]
        iv = self.virtual_mass * rho_f * (p.inertia / p.density)[:, None]
        weight = self.dem.m_eff[:, None] * self.dem.gravity[None, :]
        force = (m * (self.hydro_force + mv * self._a_prev) - mv * weight) / (m + mv)
        torque = inertia * (self.hydro_torque + iv * self._alpha_prev) / (inertia + iv)
        return force, torque

    def _rigid_momentum(self):
        p, rho_f = self.dem.particles, self.solver.density
        volume = p.mass / p.density
        return (rho_f * volume[:, None] * p.v,
                rho_f * (p.inertia / p.density)[:, None] * p.omega)

    def _inner_momentum(self):
        """Momentum of the fluid inside the particles: measured by the forcing when it can
        (the fluid it actually holds, smoothed band included), else rigid-body."""
        if getattr(self.forcing, "fluid_momentum", None) is not None and len(
                self.forcing.fluid_momentum) == len(self.dem.particles):
            return self.forcing.fluid_momentum, self.forcing.fluid_angular_momentum
        return self._rigid_momentum()

    def _timed(self, func, *args) -> None:
        start = time.perf_counter()
        func(*args)
        self._forcing_time += time.perf_counter() - start

    def step(self) -> None:
        """One coupled step of length ``solver.dt``."""
        p, dt = self.dem.particles, self.solver.dt
        start = time.perf_counter()
        force, torque = self._stabilised()
        self.dem.advance(dt, force, torque)
        t_dem = time.perf_counter()
        self._forcing_time = 0.0
        self._timed(self.forcing.update, RigidBodies(p.x, p.v, p.omega, p.radius))
        self.solver.step()
        t_fluid = time.perf_counter()
        momentum, angular = self._inner_momentum()
        self.hydro_force = self.forcing.force + (momentum - self._momentum) / dt
        self.hydro_torque = self.forcing.torque + (angular - self._angular) / dt
        self._momentum, self._angular = momentum, angular
        # the acceleration the held forces gave (contacts excluded: a collision's impulse
        # must not come back as a virtual-mass force in the next step; without contacts
        # it is exactly the velocity change over the step)
        self._a_prev = (force + self.dem.m_eff[:, None] * self.dem.gravity[None, :]) / p.mass[:, None]
        self._alpha_prev = torque / p.inertia[:, None]
        if p.dim == 2:
            self.hydro_force[:, 2] = 0.0
            self.hydro_torque[:, :2] = 0.0
        tm = self.times
        tm.dem += t_dem - start
        tm.forcing += self._forcing_time
        tm.fluid += t_fluid - t_dem - self._forcing_time
        tm.steps += 1
