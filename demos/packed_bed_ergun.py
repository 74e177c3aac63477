# SPDX-License-Identifier: MIT
# # Gas through a packed bed: unresolved CFD–DEM against Ergun
#
# A bed of 1 mm spheres is poured into a tube by the DEM alone, then gas flows up through
# it at a rising inlet velocity (CFDEM's `ErgunTestMPI` scene, smaller). The particles
# are smaller than the fluid cells: the fluid solves the volume-averaged equations with
# the fluid fraction the particles leave, and each particle feels the Gidaspow drag and
# the pressure gradient. Below minimum fluidisation the pressure drop follows Ergun's
# equation, applied to the bed's fluid fraction layer by layer; above it the gas carries
# the bed's weight.
#
# Run: `python demos/packed_bed_ergun.py` (about two minutes on one core); the same
# check at the acceptance size is `fdcoupling verify ergun-packed-bed --level full`.

import argparse
import math
from pathlib import Path

import matplotlib
import numpy as np
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.coupling import PhaseFields, UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.packing import lattice
from fdcoupling.dem.walls import Cylinder, Plane, Walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.io import FieldWriter, ParticleWriter

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

parser = argparse.ArgumentParser()
parser.add_argument("--n", type=int, default=3000, help="particles")
parser.add_argument("--u-end", type=float, default=0.03, help="final inlet velocity (m/s)")
parser.add_argument("--steps", type=int, default=100, help="fluid steps of the ramp")
parser.add_argument("--out", type=Path, default=Path("results/packed_bed_ergun"))
args = parser.parse_args()
comm = MPI.COMM_WORLD

# ## The scene
# Spheres d = 1 mm, rho_p = 2000 kg/m^3 in a gas of rho = 10 kg/m^3, nu = 1.5e-4 m^2/s; a
# tube of radius 8 mm and height 55.3 mm; the bed rests on a distributor plate 8 mm above
# the inlet (a DEM wall only: the gas passes it).
d, rho_p, rho, nu, g = 1e-3, 2000.0, 10.0, 1.5e-4, 9.81
radius, height, plate = 0.008, 0.0553, 0.008
material = Material(young=5e6, poisson=0.45, restitution=0.3, friction=0.5)

# ## The bed, by the DEM alone
# A jittered lattice above the plate falls and settles (buoyancy included).
inside = radius - 0.6 * d
x = lattice((-radius, -radius, plate), (radius, radius, height), 1.15 * d)
x = x[np.hypot(x[:, 0], x[:, 1]) <= inside]
x = x[np.argsort(x[:, 2], kind="stable")][: args.n]
x += np.random.default_rng(5).uniform(-0.07, 0.07, x.shape) * d
walls = Walls(planes=[Plane((0, 0, plate), (0, 0, 1)), Plane((0, 0, height), (0, 0, -1))],
              cylinders=[Cylinder((0, 0, 0), (0, 0, 1), radius)])
particles = Particles.create(x, d / 2, rho_p)
dem = DEM(particles, [material], walls=walls, gravity=(0, 0, -g), fluid_density=rho)
dem.run(int((math.sqrt(2 * (x[:, 2].max() - plate) / g) + 0.1) / dem.dt))

# The bed's fluid fraction in layers of one diameter from the plate to its top: the
# spheres' exact volume between each layer's planes (spherical caps). The bed is not
# uniform over its 15 diameters: the layer on the plate and the top ones are looser.
z = particles.x[:, 2] - plate
top = z.max() + d / 2
volume = math.pi * d**3 / 6
edges = np.append(np.arange(0.0, top - 1e-9 * d, d), top)
cap = np.clip(edges[:, None] - (z[None, :] - d / 2), 0.0, d)
below = np.sum(math.pi * cap**2 * (1.5 * d - cap) / 3, axis=1)
eps = 1 - np.diff(below) / (math.pi * radius**2 * np.diff(edges))

# ## The fluid and the coupling
# The phase fields are made first (each sphere's volume to the cells it cuts, as CFDEM
# does: a smoothing bandwidth would spread the 15 d bed's end layers), the volume-averaged
# solver takes them, the step joins both. The gas slips along the wall: its no-slip layer
# in a packed bed is far thinner than a cell.
domain = meshing.tube(comm, radius, height, 0.003)
fields = PhaseFields(domain.mesh, d, coarse_graining="divided-volume")
speed = [0.002]
inlet = Velocity("inlet", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                  np.full(x.shape[1], speed[0])]))
solver = ProjectionSolver(domain, [inlet, Slip("wall"), Outflow("outlet")], density=rho,
                          viscosity=rho * nu, dt=1e-3, elements="P1/P1",
                          volume_averaging=fields.volume_averaging)
step = UnresolvedStep(solver, dem, fields, drag="gidaspow")

# The pressure drop is the mean inlet pressure (the outlet's is zero); the superficial
# velocity is the flux that reaches the outlet.
ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags)
inlet_ds, outlet_ds = ds(domain.facet_tag("inlet")), ds(domain.facet_tag("outlet"))
area = comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(1.0 * inlet_ds)))
pressure = dolfinx.fem.form(solver.p * inlet_ds)
flux = dolfinx.fem.form(fields.fraction * solver.u[2] * outlet_ds)

# ## The ramp
writer = FieldWriter(comm, args.out, [solver.u, solver.p, fields.fraction])
spheres = ParticleWriter(args.out) if comm.rank == 0 else None
rows = []
for k in range(args.steps):
    speed[0] = 0.002 + (args.u_end - 0.002) * (k + 1) / args.steps
    step.step()
    dp, u = (comm.allreduce(dolfinx.fem.assemble_scalar(f)) / area for f in (pressure, flux))
    rows.append((solver.t, u, dp, float(particles.x[:, 2].mean()), fields.extremes.minimum))
    if k % 20 == 19:
        writer.write(solver.t)
        if spheres:
            spheres.write(solver.t, particles)
writer.close()

# ## Against Ergun and the bed weight
if comm.rank == 0:
    t, u, dp, mean_height, lowest = np.array(rows).T
    mu = rho * nu
    # Ergun's gradient in each layer, times its thickness, summed
    e, dz = eps[None, :], np.diff(edges)[None, :]
    ergun = np.sum(dz * (150 * mu * u[:, None] * (1 - e) ** 2 / (e**3 * d**2)
                         + 1.75 * rho * u[:, None] ** 2 * (1 - e) / (e**3 * d)), axis=1)
    middle = 1 - np.sum((1 - eps[2:-2]) * dz[0, 2:-2]) / (edges[-3] - edges[2])
    weight = len(z) * (rho_p - rho) * volume * g / area
    np.savetxt(args.out / "pressure_drop.csv", np.column_stack([t, u, dp, ergun, mean_height,
                                                               lowest]),
               delimiter=",", header="t,U,dp,dp_ergun,mean_height,min_fluid_fraction",
               comments="")
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(u, dp, label="fdcoupling")
    ax.plot(u, ergun, "--", label=f"Ergun over the bed's layers (middle eps = {middle:.3f})")
    ax.axhline(weight, color="k", lw=0.8, label="bed weight")
    ax.set(xlabel="superficial velocity U (m/s)", ylabel="pressure drop (Pa)",
           ylim=(0, 1.5 * weight))
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "pressure_drop.png", dpi=120)
    print(f"bed: {len(z)} spheres, {1e3 * top:.1f} mm high, middle eps = {middle:.3f}, weight "
          f"{weight:.1f} Pa; last: U = {u[-1]:.4f} m/s, dp = {dp[-1]:.1f} Pa; time shares "
          + ", ".join(f"{k} {v:.0%}" for k, v in step.times.shares().items()))
    print(f"output: {args.out}/ (velocity.bp, pressure.bp, fluid_fraction.bp, particles.pvd, "
          "pressure_drop.csv, pressure_drop.png)")
