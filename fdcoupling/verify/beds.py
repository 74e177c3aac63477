# SPDX-License-Identifier: MIT
"""Liquid-fluidised beds of Lethe's alumina particles (after Ferreira et al. 2023, Powder
Technol. 426:118652): the particles and liquid, the bed settled by the DEM alone, and what
is measured in it. Shared by ``verify richardson-zaki`` and ``bench fluidized-bed``.

Alumina spheres d = 3.09 mm, rho_p = 3585.9 kg/m^3 (E = 1e7 Pa, Poisson 0.3, e = 0.9,
friction 0.1) in water (rho = 997 kg/m^3, nu = 8.379e-7 m^2/s). The bed rests on a
distributor plate above the inlet (a DEM wall only: the liquid passes it, so the inlet's
velocity is the superficial one). Measured in it:

- its height (the 99 % quantile of the centres plus a radius above the plate);
- the fluid fraction from the particles: the mean of what the particles in the middle
  half of the bed see, and one minus the spheres' volume in that band over the band's;
- the fluid fraction from the pressure slope, eps = 1 + (dp/dz) / ((rho_p - rho) g), with
  dp/dz averaged over the middle half of the bed (the whole cross-section: the fluid's
  pressure is the dynamic one, so its gradient carries the bed's buoyant weight);
- the superficial velocity through the outlet, int eps u_z ds / A.
"""

from __future__ import annotations

import math

import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.unresolved import drag as closures
from fdcoupling.dem import DEM, Material, Models, Particles

__all__ = ["BandGradient", "BedMonitor", "closure_fluid_fraction", "lattice_bed",
           "terminal_velocity"]

DIAMETER, PARTICLE_DENSITY = 3.09e-3, 3585.9
FLUID_DENSITY, KINEMATIC_VISCOSITY = 997.0, 8.379e-7
GRAVITY = 9.81
MATERIAL = Material(young=1e7, poisson=0.3, restitution=0.9, friction=0.1)
#: quadrature degree of the band integrals (the indicator of the bed's middle cuts cells)
QUADRATURE = 6
#: the Richardson-Zaki exponent for Re_t > 500 (no wall term: the walls slip)
EXPONENT = 2.39


def terminal_velocity(drag: str) -> float:
    """U_t of the closure's force balance at eps = 1."""
    return closures.terminal_velocity(drag, DIAMETER, PARTICLE_DENSITY, FLUID_DENSITY,
                                      FLUID_DENSITY * KINEMATIC_VISCOSITY, GRAVITY)


def closure_fluid_fraction(drag: str, superficial: float) -> float:
    """The fluid fraction at which the closure itself balances a homogeneous bed fluidised
    at ``superficial`` velocity: what the coupling, solved exactly, would give."""
    return closures.bed_fluid_fraction(drag, superficial, DIAMETER, PARTICLE_DENSITY,
                                       FLUID_DENSITY, FLUID_DENSITY * KINEMATIC_VISCOSITY,
                                       GRAVITY)


def lattice_bed(n: int, width: float, plate: float, seed: int = 11, *,
                circular: bool = False) -> np.ndarray:
    """``n`` centres on a loose lattice across a column of ``width``, from the plate up,
    each nudged sideways at random (so that the settled bed is not a crystal); the column
    is square, 0 < x, y < width, or with ``circular`` round, of diameter ``width`` about
    the z axis."""
    spacing = 1.1 * DIAMETER
    per_row = int(width // spacing)
    axis = (np.arange(per_row) + 0.5) * width / per_row - (width / 2 if circular else 0.0)
    row = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    if circular:  # a nudged sphere must stay inside: a radius and its nudge from the wall
        row = row[np.hypot(row[:, 0], row[:, 1]) <= width / 2 - 0.6 * DIAMETER]
    layers = math.ceil(n / len(row))
    z = plate + 0.7 * DIAMETER + np.arange(layers) * spacing
    x = np.column_stack([np.tile(row, (layers, 1)), np.repeat(z, len(row))])[:n]
    x[:, :2] += np.random.default_rng(seed).uniform(-0.02, 0.02, (len(x), 2)) * DIAMETER
    return x


def settle(x: np.ndarray, walls, duration: float, materials=(MATERIAL,),
           skin: float | None = None, models: Models = Models()) -> DEM:  # noqa: B008
    """The spheres at ``x`` settled for ``duration`` by the DEM alone (buoyant weight);
    ``skin``: the DEM's Verlet skin (its default when None); ``models``: the laws on."""
    dem = DEM(Particles.create(x, DIAMETER / 2, PARTICLE_DENSITY), list(materials),
              walls=walls, gravity=(0.0, 0.0, -GRAVITY), fluid_density=FLUID_DENSITY,
              skin=skin, models=models)
    dem.run(int(duration / dem.dt))
    return dem


class BandGradient:
    """The mean pressure gradient dp/dz over the band low < z < high of the whole column
    (collective): a bed's gradient away from its ends, as pressure taps inside a bed
    measure it."""

    def __init__(self, mesh, pressure) -> None:
        self.comm = mesh.comm
        self._low = dolfinx.fem.Constant(mesh, 0.0)
        self._high = dolfinx.fem.Constant(mesh, 0.0)
        z = ufl.SpatialCoordinate(mesh)[2]
        inside = ufl.conditional(ufl.And(ufl.gt(z, self._low), ufl.lt(z, self._high)), 1.0, 0.0)
        dx = ufl.dx(metadata={"quadrature_degree": QUADRATURE})  # the band cuts cells
        self._slope = dolfinx.fem.form(inside * pressure.dx(2) * dx)
        self._volume = dolfinx.fem.form(inside * dx)

    def _sum(self, form) -> float:
        return self.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)

    def __call__(self, low: float, high: float) -> float:
        self._low.value, self._high.value = low, high
        return self._sum(self._slope) / self._sum(self._volume)


class BedMonitor:
    """The bed's height, fluid fraction (from the particles and from the pressure slope)
    and the superficial velocity, in a column whose axis is z (collective)."""

    def __init__(self, domain, solver, fields, plate: float, outlet: str = "top") -> None:
        mesh = domain.mesh
        self.comm, self.plate = mesh.comm, plate
        ds = ufl.Measure("ds", domain=mesh, subdomain_data=domain.facet_tags)
        top = ds(domain.facet_tag(outlet))
        self._area = self._sum(dolfinx.fem.form(1.0 * top))
        self._flux = dolfinx.fem.form(fields.fraction * solver.u[2] * top)
        self._gradient = BandGradient(mesh, solver.p)

    def _sum(self, form) -> float:
        return self.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)

    def sample(self, centres: np.ndarray, fraction_at_particles: np.ndarray
               ) -> tuple[float, float, float, float, float]:
        """(superficial velocity, eps from the particles, eps from the pressure slope, bed
        height above the plate, eps of the band) now. The particles' mean weighs each
        place by its particles, so it leans to the denser places of a bed that is not
        uniform; the band's, one minus the volume of the spheres centred in it over its
        own, is the volume average Richardson and Zaki's eps is."""
        z = centres[:, 2] - self.plate
        top = float(np.quantile(z, 0.99)) + DIAMETER / 2
        middle = (z > 0.25 * top) & (z < 0.75 * top)
        gradient = self._gradient(self.plate + 0.25 * top, self.plate + 0.75 * top)
        eps_pressure = 1.0 + gradient / ((PARTICLE_DENSITY - FLUID_DENSITY) * GRAVITY)
        q = self._sum(self._flux) / self._area
        solid = np.count_nonzero(middle) * math.pi / 6 * DIAMETER**3
        eps_band = 1.0 - solid / (self._area * 0.5 * top)
        return (q, float(np.mean(fraction_at_particles[middle])), eps_pressure, top,
                eps_band)
