# SPDX-License-Identifier: MIT
"""The coupled time step, in the order of DESIGN.md §4.

1. DEM: advance the particles over dt (sub-cycled) with the hydrodynamic force and torque
   of the previous step held;
2. pass positions, velocities and angular velocities to the forcing;
3. tentative velocity u* (the fluid solver, particles ignored);
4.-6. locate the dofs near each particle, correct u* towards the rigid-body motion and
   take the force and torque of that correction (a pre-projection hook of the solver);
   add the rate of change of the momentum of the fluid inside the particle,
   rho_f V dU/dt and rho_f (I / rho_p) dw/dt;
7. keep force and torque for the DEM of the next step;
8. projection and pressure update (the fluid solver, after the hook).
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
    """

    def __init__(self, solver, dem, forcing) -> None:
        self.solver, self.dem, self.forcing = solver, dem, forcing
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

    def _timed(self, func, *args) -> None:
        start = time.perf_counter()
        func(*args)
        self._forcing_time += time.perf_counter() - start

    def step(self) -> None:
        """One coupled step of length ``solver.dt``."""
        p, dt = self.dem.particles, self.solver.dt
        start = time.perf_counter()
        v_old, w_old = p.v.copy(), p.omega.copy()
        self.dem.advance(dt, self.hydro_force, self.hydro_torque)
        t_dem = time.perf_counter()
        self._forcing_time = 0.0
        self._timed(self.forcing.update, RigidBodies(p.x, p.v, p.omega, p.radius))
        self.solver.step()
        t_fluid = time.perf_counter()
        rho_f = self.solver.density
        volume = p.mass / p.density
        inertia_fluid = rho_f * p.inertia / p.density
        self.hydro_force = (self.forcing.force
                            + rho_f * volume[:, None] * (p.v - v_old) / dt)
        self.hydro_torque = (self.forcing.torque
                             + inertia_fluid[:, None] * (p.omega - w_old) / dt)
        if p.dim == 2:
            self.hydro_force[:, 2] = 0.0
            self.hydro_torque[:, :2] = 0.0
        tm = self.times
        tm.dem += t_dem - start
        tm.forcing += self._forcing_time
        tm.fluid += t_fluid - t_dem - self._forcing_time
        tm.steps += 1
