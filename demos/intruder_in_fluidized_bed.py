# SPDX-License-Identifier: MIT
# # A large sphere dropped into a liquid-fluidised bed: hybrid coupling
#
# Glass beads of 1 mm are fluidised by water at a fluid fraction of 0.6, so the bed is a
# suspension of bulk density rho_bulk = eps rho + (1 - eps) rho_p = 1600 kg/m^3. A sphere
# of 8 mm, lighter than the bed but heavier than water, is released just above it: it
# sinks through the clear water, enters the bed and floats in it like a body in a liquid
# of the bed's bulk density. The beads are smaller than the cells (unresolved: volume-
# averaged fluid, diffusion coarse graining, Di Felice drag), the sphere larger than them
# (resolved: penalty forcing, 5 cells per diameter along its path); one DEM holds both
# populations and their contacts.
#
# Expected: the sphere comes to rest with the part of its volume below the bed's surface
# that makes its weight the buoyancy of both layers, V_bed / V = (rho_s - rho) /
# (rho_bulk - rho): half immersed, its centre at the surface, for 1300 kg/m^3; a sphere
# heavier than the bed (`--density 1900`) sinks to the distributor plate. Measured
# (2026-12-17): the sphere reaches that height at 0.21 s, overshoots and oscillates about
# a level 1-1.5 mm higher, damped (last quarter of 0.8 s: 19.5 mm above the plate against
# 18.0 mm): the bed lifts a sphere more than its bulk density says where the liquid has
# to flow around it (docs/verification.md, `hybrid-buoyancy`).
#
# Run: `python demos/intruder_in_fluidized_bed.py` (8 712 beads and 53 843 fluid dofs;
# 0.8 s of flow, about 8 minutes on one core). Open the `.bp` folders (velocity,
# pressure, fluid fraction) and `particles.pvd` in ParaView; the plot is
# `intruder.png`. The scene `demos/scenes/intruder_in_fluidized_bed.toml` is the same
# case for `fdcoupling run`.

import argparse
from pathlib import Path

import matplotlib
import numpy as np
from mpi4py import MPI
from scipy.optimize import brentq

from fdcoupling import meshing
from fdcoupling.coupling import PhaseFields
from fdcoupling.coupling.hybrid import HybridStep, classify
from fdcoupling.coupling.resolved.locate import local_cell_size
from fdcoupling.coupling.resolved.penalty import PenaltyForcing
from fdcoupling.coupling.unresolved.drag import terminal_velocity
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.packing import lattice_at_fraction
from fdcoupling.dem.walls import box_walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.io import FieldWriter, ParticleWriter

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

parser = argparse.ArgumentParser()
parser.add_argument("--density", type=float, default=1300.0, help="the sphere's (kg/m^3)")
parser.add_argument("--t-end", type=float, default=0.8, help="simulated time (s)")
parser.add_argument("--out", type=Path, default=Path("results/intruder_in_fluidized_bed"))
args = parser.parse_args()
comm = MPI.COMM_WORLD

# ## The scene
# Beads d = 1 mm, rho_p = 2500 kg/m^3 in water; the sphere D = 8 mm. A square column three
# sphere diameters wide with slip walls; the bed (2.5 D tall) rests on a distributor plate
# two bandwidths above the inlet, so that its smoothed solid does not reach it; clear water
# above it for the sphere's release and the outlet.
d, rho_p, rho, mu, g = 1e-3, 2500.0, 1000.0, 1e-3, 9.81
D, rho_s = 8e-3, args.density
eps = 0.6
bandwidth = 3 * d
width, plate, bed = 3 * D, 2 * bandwidth, 2.5 * D
top = plate + bed + 2.5 * D
material = Material(young=5e6, poisson=0.3, restitution=0.5, friction=0.3)

# The inlet fluidises the bed at eps: with model A's closure (each bead's drag carries eps
# of its buoyant weight, the fluid's pressure gradient the rest) the interstitial slip is
# the closure's terminal velocity of a bead of density rho + eps (rho_p - rho), and the
# superficial velocity eps times that.
superficial = eps * terminal_velocity("di-felice", d, rho + eps * (rho_p - rho), rho, mu, g,
                                      eps)

# ## The mesh
# 4 mm cells (four bead diameters: the beads are unresolved), refined to D / 5 in a tube
# along the sphere's way down, from its release to the plate.
h = D / 5
release = np.array([width / 2, width / 2, plate + bed + 0.75 * D])
path = np.linspace(release[2], plate + D / 2, 12)
tube = [meshing.Refinement((width / 2, width / 2, z), D / 2 + 2 * h, h, D) for z in path]
domain = meshing.box(comm, (0.0, 0.0, 0.0), (width, width, top), h=4e-3, refinements=tube)

# ## The particles
# The bed: a lattice at the solid fraction 1 - eps from wall to wall over the plate,
# jittered by a few per cent of the gaps, with room for the sphere above it.
beads = lattice_at_fraction((0.0, 0.0, plate), (width, width, plate + bed), d, 1 - eps,
                            jitter=0.1, seed=7)
positions = np.vstack([release, beads])
radius = np.r_[D / 2, np.full(len(beads), d / 2)]
particles = Particles.create(positions, radius, np.r_[rho_s, np.full(len(beads), rho_p)])
dem = DEM(particles, [material], walls=box_walls((0.0, 0.0, plate), (width, width, top)),
          gravity=(0.0, 0.0, -g), fluid_density=rho)

# ## The fluid and the coupling
# The phase fields (the beads' fluid fraction and drag) are made first; each particle is
# classified by its size against the cells around it; the volume-averaged solver takes the
# phase fields and the penalty's terms; the hybrid step joins them with the DEM.
fields = PhaseFields(domain.mesh, d, bandwidth=bandwidth, fraction_rate=False)
classes = classify(2 * radius, local_cell_size(domain.mesh, positions, radius),
                   fields.cell_size)
forcing = PenaltyForcing(domain.mesh)
inlet = Velocity("bottom", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                   np.full(x.shape[1], superficial)]),
                 time_dependent=False)
walls = [Slip(b) for b in ("left", "right", "front", "back")]
# the coupling interval: half the beads' relaxation time, and a CFL of 0.5 in the refined
# cells at the sphere's speed in clear water (Stokes' estimate, at most 0.2 m/s)
tau = rho_p * d**2 / (18 * mu)
falling = min(0.2, (rho_s - rho) * g * D**2 / (18 * mu))
dt = min(tau / 2, 0.5 * h / falling)
solver = ProjectionSolver(domain, [inlet, Outflow("top"), *walls], density=rho, viscosity=mu,
                          dt=dt, extra_terms=forcing.terms,
                          volume_averaging=fields.volume_averaging)
step = HybridStep(solver, dem, forcing, fields, resolved=classes.resolved, drag="di-felice")
if comm.rank == 0:
    print("\n".join(classes.lines(2 * radius)))
    print(f"{len(beads)} beads, {solver.num_dofs} fluid dofs, dt {dt:.2e} s, inlet "
          f"{superficial:.4f} m/s")

# ## Running
# The sphere's height and velocity, the bed's surface (the top one per cent of the beads)
# and the fluid fraction of the beads within a diameter of the sphere's surface.
args.out.mkdir(parents=True, exist_ok=True)
writer = FieldWriter(comm, args.out, [solver.u, solver.p, fields.fraction])
spheres = ParticleWriter(args.out) if comm.rank == 0 else None
rows = []
steps = round(args.t_end / dt)
for k in range(steps):
    step.step()
    z = particles.x[1:, 2]
    surface = float(np.quantile(z, 0.99)) + d / 2
    near = np.linalg.norm(particles.x[1:] - particles.x[0], axis=1) < 1.5 * D
    rows.append((solver.t, particles.x[0, 2], particles.v[0, 2], surface,
                 float(np.mean(step.unresolved.fluid_fraction[1:][near]))))
    if k % 10 == 9 or k == steps - 1:
        writer.write(solver.t)
        if spheres:
            spheres.write(solver.t, particles)
writer.close()

# ## Against the bulk-density prediction
# A sphere in two layers, water over a bed of bulk density rho_bulk, floats with the cap
# below the surface holding V (rho_s - rho) / (rho_bulk - rho); a cap of height a has
# volume pi a^2 (3 R - a) / 3. Heavier than the bed, it rests on the plate.
bulk = eps * rho + (1 - eps) * rho_p
R = D / 2
if rho_s < bulk:
    immersed = (rho_s - rho) / (bulk - rho)
    cap = brentq(lambda a: a**2 * (3 * R - a) / (4 * R**3) - immersed, 0.0, 2 * R)
    depth = cap - R  # the centre below the surface
else:
    depth = None
if comm.rank == 0:
    t, zc, vz, surface, eps_around = np.array(rows).T
    np.savetxt(args.out / "intruder.csv", np.array(rows), delimiter=",",
               header="t,z,vz,bed_surface,eps_around", comments="")
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    ax[0].plot(t, 1e3 * (zc - plate), label="sphere's centre")
    ax[0].plot(t, 1e3 * (surface - plate), "k:", lw=1.5, label="bed surface")
    if depth is not None:
        ax[0].plot(t, 1e3 * (surface - plate - depth), "C3--", lw=0.8,
                   label=f"floating in rho_bulk = {bulk:.0f} kg/m$^3$")
    else:
        ax[0].axhline(1e3 * R, color="k", lw=0.8, label="on the plate")
    ax[0].set(xlabel="t (s)", ylabel="height above the plate (mm)")
    ax[1].plot(t, eps_around)
    ax[1].axhline(eps, color="k", lw=0.8, label="bed")
    ax[1].set(xlabel="t (s)", ylabel="fluid fraction around the sphere")
    for a in ax:
        a.legend(fontsize=7)
    fig.suptitle(f"{rho_s:.0f} kg/m$^3$ sphere in a bed of bulk density {bulk:.0f} kg/m$^3$")
    fig.tight_layout()
    fig.savefig(args.out / "intruder.png", dpi=120)
    late = slice(len(t) * 3 // 4, None)
    predicted = ("on the plate" if depth is None
                 else f"{1e3 * (np.mean(surface[late]) - plate - depth):.1f} mm")
    print(f"t = {t[-1]:.3f} s: the sphere's centre {1e3 * (zc[-1] - plate):.1f} mm above the "
          f"plate (last quarter: mean {1e3 * (np.mean(zc[late]) - plate):.1f} mm, velocity "
          f"{1e3 * np.mean(vz[late]):+.2f} mm/s); predicted {predicted}; bed surface "
          f"{1e3 * (surface[-1] - plate):.1f} mm; fluid fraction around it "
          f"{eps_around[-1]:.3f}")
