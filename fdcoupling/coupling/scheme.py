# SPDX-License-Identifier: MIT
"""The coupled time step, in the order of DESIGN.md §4.

1. DEM: advance the particles over dt (sub-cycled) with the hydrodynamic force and
   torque of the previous step held (with the virtual-mass stabilisation and a
   linearised drag taken implicitly; the DEM adds the squeeze-film force below a cell);
2. pass positions, velocities and angular velocities to the forcing (and stop if a
   particle has moved into cells too coarse for it);
3. tentative velocity u* (the fluid solver) with the implicit penalty, or without
   particles for the direct forcing;
4. locate the quadrature points (or dofs) near each particle and take the force and
   torque of the forcing (a pre-projection hook of the solver);
5. projection and pressure update (the fluid solver, after the hook);
6. add the rate of change of the momentum of the fluid inside the particle: for the
   penalty forcing rho_f int chi ((u^{n+1} - u^n) / dt + (U_p . grad) u^{n+1}) on the
   step's quadrature points, after the projection (Reynolds' transport theorem for the
   rigidly moving region; cells that enter or leave a particle add no jump);
   rho_f V dU/dt for the direct forcing;
7. keep force and torque for the DEM of the next step.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.spatial import cKDTree

from fdcoupling.coupling.forcing import RigidBodies, _numerics
from fdcoupling.errors import SimulationError

__all__ = ["CoupledSimulation", "StepTimes", "auto_virtual_mass"]


def auto_virtual_mass(density_ratio: float) -> float:
    """The default virtual mass (x rho_f V), max(1, 1 / r^2) at density ratio r: at r = 0.5
    a disk oscillated with 2 and 3 and settled with 4; at 1.15 the ten Cate sphere is
    stable with 1 (Verification: density-ratio, ten-cate)."""
    return max(1.0, 1.0 / density_ratio**2)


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
            Default: :func:`auto_virtual_mass` of the lightest particle.
        implicit_drag: the linearised drag -D (U^{n+1} - U^n) taken implicitly, D in units
            of the Stokes drag, grown by R / gap near walls and particles
            (:meth:`_drag_rates`, :meth:`_gap_factor`). The explicit force alone oscillates
            where the drag per velocity is large against m / dt (next to a wall, near
            density ratio 1, dt near the relaxation time): with the default 1 the disk of the
            stability map at dt = tau is within 1.2 % of Faxén, explicit it blew up at step
            36; ten Cate's u_max moved by -0.8 %. 0: the explicit update.
        lubrication_range: the gap, in cells of the finest forced mesh size, from which the
            DEM adds the squeeze-film force the mesh no longer resolves
            (:mod:`fdcoupling.dem.contact.lubrication`); 0: off.
        lubrication_min_gap: the gap below which that force stops growing (roughness), in
            units of the smallest particle diameter.

    ``None`` takes the default of the scene schema's ``[numerics]`` key of the same name.
    """

    def __init__(self, solver, dem, forcing, *, virtual_mass: float | None = None,
                 implicit_drag: float | None = None, lubrication_range: float | None = None,
                 lubrication_min_gap: float | None = None) -> None:
        self.solver, self.dem, self.forcing = solver, dem, forcing
        implicit_drag, lubrication_range, lubrication_min_gap = _numerics(
            implicit_drag=implicit_drag, lubrication_range=lubrication_range,
            lubrication_min_gap=lubrication_min_gap)
        if virtual_mass is None:
            virtual_mass = auto_virtual_mass(float(dem.particles.density.min())
                                             / solver.density)
        self.virtual_mass = float(virtual_mass)
        self.implicit_drag = float(implicit_drag)
        forcing.check_resolution(dem.particles.radius)
        forcing.attach(solver)
        if lubrication_range > 0:
            h = getattr(forcing, "h_min", None)
            h = forcing.locator.h_min if h is None else h
            dem.enable_lubrication(solver.viscosity, lubrication_range * h,
                                   lubrication_min_gap * 2 * float(dem.particles.radius.min()))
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

    def _drag_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """dt D / m and dt D_r / I of the semi-implicit drag, per particle.

        D is ``implicit_drag`` times the Stokes drag per velocity, D_r the Stokes torque per
        angular velocity, both times :meth:`_gap_factor`: 3 pi mu d and pi mu d^3 for a
        sphere; 18 mu V / d^2 (the relaxation time rho_p d^2 / 18 mu of the time-step
        choice; an unbounded cylinder has no Stokes drag) and pi mu d^2 (exact) for a disk.
        """
        p, mu, dt = self.dem.particles, self.solver.viscosity, self.solver.dt
        d = 2 * p.radius
        volume = p.mass / p.density
        if p.dim == 3:
            drag, spin = 3 * np.pi * mu * d, np.pi * mu * d**3
        else:
            drag, spin = 18 * mu * volume / d**2, np.pi * mu * d**2
        k = self.implicit_drag * dt * self._gap_factor()
        return k * drag / p.mass, k * spin / p.inertia

    def _gap_factor(self) -> np.ndarray:
        """R / gap to the nearest wall or particle, at least 1: how the drag per velocity
        grows near contact (the leading lubrication term of a sphere approaching a wall,
        Brenner 1961). The gap is taken no smaller than half the smallest cell under the
        particle: below it the mesh resolves no film, and the drag stops growing. Walls: the
        DEM's planes, cylinders and triangle meshes (only gaps below R matter)."""
        p = self.dem.particles
        n = len(p)
        gap = self.dem.walls.gaps(p.x, p.radius, float(p.radius.max()) if n else 0.0)
        if n > 1:
            dist, near = cKDTree(p.x).query(p.x, k=2)
            gap = np.minimum(gap, dist[:, 1] - p.radius - p.radius[near[:, 1]])
        size = getattr(self.forcing, "cell_size", None)
        floor = (0.5 * size if size is not None and len(size) == n
                 else np.full(n, 0.5 * getattr(self.forcing, "h_min", 0.0)))
        floor = np.where(np.isfinite(floor) & (floor > 0), floor, p.radius)
        return np.maximum(1.0, p.radius / np.maximum(gap, floor))

    def _stabilised(self):
        """External force and torque for the DEM that realise the stabilised update

            (m + m_v + dt D) (U^{n+1} - U^n) / dt = F^n + W + m_v a^{n-1}

        (W the buoyant weight, F^n the hydrodynamic force of the last step, a^{n-1} the
        acceleration of the step before: virtual mass m_v; D the linearised drag taken
        implicitly). Neither term changes a steady motion. The DEM divides by the particle
        mass m; the force given to it makes gravity and the hydrodynamic force act on
        m + m_v + dt D, while contact forces keep acting on m alone (the DEM's time step and
        contact dynamics are those of the real particle).
        """
        p = self.dem.particles
        first = self._a_prev is None
        if (self.virtual_mass == 0 or first) and self.implicit_drag == 0:
            return self.hydro_force, self.hydro_torque
        m, inertia = p.mass[:, None], p.inertia[:, None]
        vm = 0.0 if first else self.virtual_mass * self.solver.density / p.density[:, None]
        a_prev = 0.0 if first else self._a_prev
        alpha_prev = 0.0 if first else self._alpha_prev
        rate, spin_rate = (r[:, None] for r in self._drag_rates())
        weight = self.dem.m_eff[:, None] * self.dem.gravity[None, :]
        force = (m * (self.hydro_force + vm * m * a_prev) - (vm + rate) * m * weight) / (
            m * (1.0 + vm + rate))
        torque = (self.hydro_torque + vm * inertia * alpha_prev) / (1.0 + vm + spin_rate)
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

    #: while running, a particle may pass cells down to this fraction of the forcing's
    #: minimum resolution (gmsh's cells vary by about 25 % along a refined path)
    RUNNING_RESOLUTION = 0.75

    def _check_resolution(self) -> None:
        """Stop when a particle has moved into cells too coarse for the forcing."""
        size = getattr(self.forcing, "cell_size", None)
        minimum = getattr(self.forcing, "min_cells_per_diameter", 0.0) * self.RUNNING_RESOLUTION
        if size is None or len(size) != len(self.dem.particles) or not len(size):
            return
        p = self.dem.particles
        per_d = 2 * p.radius / size
        worst = int(np.argmin(per_d))
        if per_d[worst] < minimum:
            where = np.round(p.x[worst, :p.dim], 6).tolist()
            found = (f"is resolved by {per_d[worst]:.2f} cells per diameter"
                     f" (smallest cell under it {size[worst]:.3g} m)" if np.isfinite(size[worst])
                     else "covers no quadrature point of the mesh")
            raise SimulationError(
                f"coupling: particle {worst} at {where} {found} at t = {self.solver.t:.6g} s; "
                f"below {minimum:g} cells per diameter the forcing is not resolved: refine the "
                "mesh along the particle's path (domain.refine_path, meshing.Refinement)")

    def step(self) -> None:
        """One coupled step of length ``solver.dt``."""
        p, dt = self.dem.particles, self.solver.dt
        start = time.perf_counter()
        force, torque = self._stabilised()
        self.dem.advance(dt, force, torque)
        t_dem = time.perf_counter()
        self._forcing_time = 0.0
        self._timed(self.forcing.update, RigidBodies(p.x, p.v, p.omega, p.radius))
        self._check_resolution()
        self.solver.step()
        t_fluid = time.perf_counter()
        momentum, angular = self._inner_momentum()
        if hasattr(self.forcing, "momentum_change") and len(momentum) == len(p):
            change, change_angular = self.forcing.momentum_change()
        else:
            change, change_angular = momentum - self._momentum, angular - self._angular
        t_change = time.perf_counter() - t_fluid
        self.hydro_force = self.forcing.force + change / dt
        self.hydro_torque = self.forcing.torque + change_angular / dt
        self._momentum, self._angular = momentum, angular
        # the acceleration the held forces gave (contacts excluded: a collision's impulse
        # must not come back as a virtual-mass force in the next step; without contacts
        # it is exactly the velocity change over the step)
        weight = self.dem.m_eff[:, None] * self.dem.gravity[None, :]
        self._a_prev = (force + weight) / p.mass[:, None]
        self._alpha_prev = torque / p.inertia[:, None]
        if p.dim == 2:
            self.hydro_force[:, 2] = 0.0
            self.hydro_torque[:, :2] = 0.0
        tm = self.times
        tm.dem += t_dem - start
        tm.forcing += self._forcing_time + t_change
        tm.fluid += t_fluid - t_dem - self._forcing_time
        tm.steps += 1
