# SPDX-License-Identifier: MIT
"""The three time-step constraints of a CFD–DEM run (docs/method.md, "Time steps"), and
the step the runner takes.

    fluid:     dt <= CFL h_min / U       (U: boundary velocities, terminal velocities)
    DEM:       dt_DEM = 0.2 T_R          (Rayleigh time of the smallest particle)
    coupling:  dt <= tau = rho_p d^2 / (18 mu)   (Stokes relaxation time; default tau / 2)
"""

from __future__ import annotations

import math
import typing

from fdcoupling.dem.timestep import DEM_STEP_FRACTION
from fdcoupling.errors import InputError

__all__ = ["TAU_FRACTION", "TimeSteps", "choose_time_steps", "step_count", "terminal_velocity"]

#: the default coupling step, as a fraction of the particle relaxation time
TAU_FRACTION = 0.5
#: the default coupling step keeps nu dt / h_min^2 below this: a disk settling at density
#: ratio 1000 (Ga = 1, d/h = 6) had a terminal velocity 42 % too high at 43 and 3 % at 11
VISCOUS_LIMIT = 10.0


def terminal_velocity(diameter: float, rho_p: float, rho_f: float, mu: float, g: float,
                      dim: int = 3) -> float:
    """Terminal speed of an unbounded sphere (dim 3: Schiller–Naumann, Re < 800) or circular
    cylinder (dim 2: C_D = 1 + 10 Re^(-2/3), White 1991, 1 < Re < 1e5).

    Fixed-point iteration on the force balance; the velocity scale of the CFL estimate
    (an estimate, not a result: walls slow particles down).
    """
    if rho_p == rho_f or g == 0:
        return 0.0
    drho = abs(rho_p - rho_f)
    u = drho * g * diameter**2 / (18 * mu)  # Stokes, as a start
    for _ in range(200):
        re = max(rho_f * u * diameter / mu, 1e-12)
        if dim == 3:
            cd = 24.0 / re * (1.0 + 0.15 * re**0.687)
            new = math.sqrt(4.0 * g * diameter * drho / (3.0 * rho_f * cd))
        else:  # weight pi d^2/4 drho g = drag 0.5 rho_f U^2 C_D d, per unit length
            cd = 1.0 + 10.0 * re ** (-2.0 / 3.0)
            new = math.sqrt(math.pi * g * diameter * drho / (2.0 * rho_f * cd))
        if abs(new - u) < 1e-10 * new:
            return new
        u = 0.5 * (u + new)
    return u


class TimeSteps(typing.NamedTuple):
    """The chosen steps and every constraint behind them (SI units)."""

    dt: float  # fluid / coupling step (DEM-only: the DEM step)
    dt_cfl: float | None  # CFL target x h_min / U
    velocity_scale: float | None
    velocity_source: str
    h_min: float | None
    tau: float | None  # smallest particle relaxation time
    dt_viscous: float | None  # VISCOUS_LIMIT h_min^2 / nu (coupled runs)
    dt_dem: float | None
    rayleigh: float | None
    substeps: int
    steps: int  # estimated number of (fluid) steps to t_end
    source: str  # what set dt

    def lines(self) -> list[str]:
        """The constraints as printable lines."""
        out = []
        if self.dt_cfl is not None:
            out.append(f"fluid:    CFL target -> dt <= {self.dt_cfl:.4g} s (h_min "
                       f"{self.h_min:.4g}, U {self.velocity_scale:.4g} from "
                       f"{self.velocity_source})")
        if self.dt_viscous is not None:
            out.append(f"coupling: nu dt / h_min^2 <= {VISCOUS_LIMIT:g} (accuracy) -> dt <= "
                       f"{self.dt_viscous:.4g} s")
        if self.tau is not None:
            out.append(f"coupling: particle relaxation time tau = {self.tau:.4g} s -> dt <= tau "
                       f"(default {TAU_FRACTION} tau)")
        if self.rayleigh is not None:
            sub = f" ({self.substeps} sub-step(s) per fluid step)" if self.h_min else ""
            out.append(f"DEM:      Rayleigh time {self.rayleigh:.4g} s -> dt_DEM = "
                       f"{self.dt_dem:.4g} s{sub}")
        out.append(f"chosen:   dt = {self.dt:.4g} s ({self.source}), about {self.steps} steps")
        return out


def step_count(ratio: float) -> int:
    """Steps of size dt to cover ratio = t / dt (the last may end after t); absurd ratios
    are capped at 1e18 steps (the size limits refuse them)."""
    return math.ceil(ratio - 1e-9) if ratio < 1e18 else 10**18


def choose_time_steps(source: str, numerics: dict, *, h_min: float | None,
                      boundary_speed: float, settling_speed: float, tau: float | None,
                      rayleigh: float | None, nu: float | None = None,
                      settling_label: str = "terminal velocity, Schiller-Naumann") -> TimeSteps:
    """Apply the three constraints; a user dt that violates one is refused unless
    ``numerics.force_dt``.

    Args:
        source: the scene file (for messages).
        numerics: the scene's [numerics] table.
        h_min: smallest fluid cell size (None: no fluid).
        boundary_speed: largest boundary velocity.
        settling_speed: largest estimated terminal (or imposed) speed of the particles.
        tau: smallest particle relaxation time (None: no coupling).
        rayleigh: smallest Rayleigh time (None: no DEM).
        nu: kinematic viscosity, for the viscous limit of coupled runs (None: no limit).
    """
    t_end = numerics["t_end"]
    dt_dem = None
    if rayleigh is not None:
        dt_dem = (numerics["dem_dt"] if numerics["dem_dt"] is not None
                  else DEM_STEP_FRACTION * rayleigh)
        if not (dt_dem > 0 and math.isfinite(dt_dem)):
            raise InputError(f"{source}: key 'numerics.dem_dt': the particles' Rayleigh time "
                             f"{rayleigh:.4g} s gives no DEM step; check their radius, "
                             "density and the materials' young and poisson")
        if dt_dem > rayleigh and not numerics["force_dt"]:
            raise InputError(f"{source}: key 'numerics.dem_dt': {dt_dem:.4g} s exceeds the "
                             f"Rayleigh time {rayleigh:.4g} s of the smallest particle; use "
                             f"<= {DEM_STEP_FRACTION * rayleigh:.4g} s ({DEM_STEP_FRACTION:g} "
                             "T_R) or set numerics.force_dt")
    if h_min is None:  # DEM only: the DEM step is the step
        return TimeSteps(dt_dem, None, None, "", None, None, None, dt_dem, rayleigh, 1,
                         step_count(t_end / dt_dem), f"{DEM_STEP_FRACTION:g} Rayleigh time"
                         if numerics["dem_dt"] is None else "numerics.dem_dt")
    if numerics["velocity_scale"] is not None:
        speed, what = numerics["velocity_scale"], "numerics.velocity_scale"
    elif max(boundary_speed, settling_speed) > 0:
        speed = max(boundary_speed, settling_speed)
        what = ("boundary velocities" if boundary_speed >= settling_speed
                else settling_label)
    else:
        speed, what = None, ""
    dt_cfl = numerics["cfl"] * h_min / speed if speed else None
    # half the relaxation time by default: at dt = tau the explicit coupling of a disk at
    # density ratio 2 and Ga = 1 (density-ratio case) grew an oscillation; at tau / 2 its
    # terminal velocity is within 1.2 % of Faxén's
    dt_viscous = VISCOUS_LIMIT * h_min**2 / nu if nu else None
    limits = [(v, k) for v, k in ((dt_cfl, "CFL target"),
                                  (None if tau is None else TAU_FRACTION * tau,
                                   f"{TAU_FRACTION} relaxation time"),
                                  (dt_viscous, "viscous limit")) if v is not None]
    if numerics["dt"] is not None:
        dt, why = numerics["dt"], "numerics.dt"
        if not numerics["force_dt"]:
            if dt_cfl is not None and dt * speed / h_min > 1.0:
                raise InputError(
                    f"{source}: key 'numerics.dt': {dt:.4g} s gives CFL {dt * speed / h_min:.3g}"
                    f" > 1 (U {speed:.4g} from {what}, h_min {h_min:.4g}); use dt <= "
                    f"{dt_cfl:.4g} s (CFL target {numerics['cfl']}), or set numerics.force_dt")
            if tau is not None and dt > tau:
                raise InputError(
                    f"{source}: key 'numerics.dt': {dt:.4g} s exceeds the particle relaxation "
                    f"time tau = rho_p d^2/(18 mu) = {tau:.4g} s; use dt <= {tau:.4g} s, or "
                    "set numerics.force_dt")
    elif limits:
        dt, why = min(limits)
    else:
        raise InputError(f"{source}: key 'numerics.dt': nothing moves the fluid at the start, "
                         "so the CFL target gives no step; set numerics.dt or "
                         "numerics.velocity_scale")
    if not (dt > 0 and math.isfinite(dt)):  # absurd velocities or sizes
        raise InputError(f"{source}: key 'numerics.dt': the {why} gives dt = {dt:.4g} s; "
                         "check the velocities and sizes of the scene, or set numerics.dt")
    steps = step_count(t_end / dt)  # the last step may end up to dt after t_end
    substeps = max(1, step_count(dt / dt_dem)) if dt_dem else 1
    return TimeSteps(dt, dt_cfl, speed, what, h_min, tau, dt_viscous, dt_dem, rayleigh, substeps,
                     steps, why)
