# # Pouring spheres into a box: a DEM packing
#
# Spheres start at random, non-overlapping positions in the upper part of a box and fall
# under gravity. Each sphere follows Newton's laws,
#
# $$ m_i \dot u_i = m_i g + \sum_j F_{ij} + \sum_w F_{iw}, \qquad
#    I_i \dot\omega_i = \sum_j T_{ij} + \sum_w T_{iw}, $$
#
# with Hertz–Mindlin contacts (normal Hertz spring with restitution-based damping,
# tangential spring with history capped by Coulomb friction) against each other and the
# six walls. The DEM of fdcoupling needs no fluid: it runs with numpy and numba alone.
#
# `python demos/dem_packing.py` (about half a minute), `--n 200 --t-end 0.05` to try it.

# +
import argparse
from pathlib import Path

import numpy as np

from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.dem.packing import random_in_box
from fdcoupling.io import ParticleWriter

parser = argparse.ArgumentParser()
parser.add_argument("--n", type=int, default=2000)
parser.add_argument("--t-end", type=float, default=0.25, help="simulated time (s)")
parser.add_argument("--out", type=Path, default=Path("results/dem_packing"))
args = parser.parse_args()
# -

# The box is 6 x 6 x 20 cm; the particles (radius 2.5 mm, glass-like density) start in
# its upper 15 cm. Soft, dissipative material parameters keep the time step large.

# +
lower, upper = (-0.03, -0.03, 0.0), (0.03, 0.03, 0.2)
x = random_in_box(args.n, 2.5e-3, (-0.03, -0.03, 0.05), upper, seed=7)
particles = Particles.create(x, 2.5e-3, 2500.0)
material = Material(young=5e6, poisson=0.45, restitution=0.5, friction=0.5)
dem = DEM(particles, [material], walls=box_walls(lower, upper), skin=1e-3)
print(f"{args.n} spheres, dt = {dem.dt:.2e} s (0.2 of the Rayleigh time "
      f"{dem.rayleigh_time:.2e} s)")
# -

# March in chunks of 10 ms, writing the particles (VTU + PVD for ParaView) each time.

# +
writer = ParticleWriter(args.out)
writer.write(dem.time, particles)
times, heights, energies = [0.0], [particles.x[:, 2].mean()], [particles.kinetic_energy()]
chunk = max(1, int(round(0.01 / dem.dt)))
while dem.time < args.t_end - 1e-12:
    dem.run(chunk)
    writer.write(dem.time, particles)
    times.append(dem.time)
    heights.append(particles.x[:, 2].mean())
    energies.append(particles.kinetic_energy())
print(f"t = {dem.time:.3f} s: mean height {heights[-1] * 100:.2f} cm, {dem.contacts} contacts, "
      f"neighbour list rebuilt {dem.stats.builds} times (every {dem.stats.mean_lifetime:.0f} "
      "steps)")
# -

# A PNG of the mean height and kinetic energy against time, and a side view of the packing.

# +
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(1, 3, figsize=(11, 3.5))
ax[0].plot(times, np.array(heights) * 100)
ax[0].set(xlabel="t (s)", ylabel="mean height (cm)")
ax[1].semilogy(times, np.maximum(energies, 1e-12))
ax[1].set(xlabel="t (s)", ylabel="kinetic energy (J)")
ax[2].scatter(particles.x[:, 0] * 100, particles.x[:, 2] * 100, s=2, c=particles.x[:, 1])
ax[2].set(xlabel="x (cm)", ylabel="z (cm)", aspect="equal")
fig.tight_layout()
fig.savefig(args.out / "dem_packing.png", dpi=120)
print(f"output: {args.out}/ (particles.pvd, dem_packing.png)")
# -
