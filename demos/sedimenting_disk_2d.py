# # A disk settling in a 2D channel
#
# A rigid disk of diameter d, denser than the fluid (density ratio 1.5), is released at
# rest slightly off the axis of a closed channel of width 4 d and falls under gravity. The
# fluid (incompressible Navier–Stokes, P2/P1) and the disk (DEM: Newton–Euler with
# Hertz–Mindlin contacts against the walls) are coupled by the implicit penalty forcing of
# `fdcoupling.coupling.PenaltyForcing`: inside the disk the momentum equation carries
# $\kappa\chi(u - U_p - \omega_p \times (x - X_p))$, and the disk feels
#
# $$ F_p = \int \kappa\chi (u - U_p)\,dx + \rho_f V_p \frac{dU_p}{dt}, $$
#
# the penalty force plus the rate of change of the momentum of the fluid inside it.
#
# `python demos/sedimenting_disk_2d.py` (a few minutes), `--d-over-h 6 --t-end 0.5` to try.

# +
import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling import CoupledStep, PenaltyForcing
from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.io import FieldWriter, ParticleWriter

parser = argparse.ArgumentParser()
parser.add_argument("--d-over-h", type=float, default=12.0, help="cells per diameter near the path")
parser.add_argument("--t-end", type=float, default=4.0)
parser.add_argument("--dt", type=float, default=0.01)
parser.add_argument("--out", type=Path, default=Path("results/sedimenting_disk_2d"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
d, width, height = 1.0, 4.0, 12.0
rho_f, rho_p, nu, g = 1.0, 1.5, 0.05, 10.0
# -

# The mesh is fine (d / h cells per diameter) in a band around the path of the disk and
# coarser elsewhere; the walls are `left`, `right`, `bottom`, `top`.

# +
h = d / args.d_over_h
domain = meshing.box(comm, (0.0, 0.0), (width, height), h=4 * h, refinements=[
    meshing.Refinement((width / 2, y), 1.0 * d, h, 0.5 * d) for y in np.arange(0.5, height, 0.5)])
forcing = PenaltyForcing(domain.mesh)
solver = ProjectionSolver(domain, [NoSlip(n) for n in ("left", "right", "bottom", "top")],
                          density=rho_f, viscosity=rho_f * nu, dt=args.dt,
                          extra_terms=forcing.terms)
x0 = np.array([[width / 2 + 0.1 * d, height - 2 * d]])
particles = Particles.create(x0, d / 2, rho_p, dim=2)
dem = DEM(particles, [Material(1e5, 0.3, restitution=0.5, friction=0.3)],
          walls=box_walls((0.0, 0.0), (width, height)), gravity=(0.0, -g),
          fluid_density=rho_f)
sim = CoupledStep(solver, dem, forcing)
if comm.rank == 0:
    print(f"{solver.num_dofs} dofs, DEM dt {dem.dt:.2e} s ({int(np.ceil(args.dt / dem.dt))} "
          f"sub-steps per fluid step)")
# -

# Time loop: the particle track every step, the fields and the particle every 0.1.

# +
track = []
fields = FieldWriter(comm, args.out, [solver.u, solver.p])
pwriter = ParticleWriter(args.out) if comm.rank == 0 else None
every = max(1, int(round(0.1 / args.dt)))
while solver.t < args.t_end - 1e-12:
    sim.step()
    track.append([solver.t, *particles.x[0, :2], *particles.v[0, :2], particles.omega[0, 2]])
    if solver.step_count % every == 0:
        fields.write(solver.t)
        if pwriter:
            pwriter.write(solver.t, particles)
fields.close()
track = np.array(track)
# -

# Results: the settling velocity, the particle Reynolds number, the cost split.

# +
if comm.rank == 0:
    v_term = -track[-20:, 4].mean()
    shares = sim.times.shares()
    summary = {"terminal_velocity": v_term, "Re": v_term * d / nu, "dofs": solver.num_dofs,
               "steps": solver.step_count, "time_shares": shares}
    np.savetxt(args.out / "track.csv", track, delimiter=",",
               header="t,x,y,vx,vy,omega", comments="")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(8, 3.5))
    ax[0].plot(track[:, 0], -track[:, 4])
    ax[0].set(xlabel="t", ylabel="settling velocity")
    ax[1].plot(track[:, 1], track[:, 2])
    ax[1].set(xlabel="x", ylabel="y", xlim=(0, width), aspect="equal")
    fig.tight_layout()
    fig.savefig(args.out / "sedimenting_disk_2d.png", dpi=120)
    print(f"terminal velocity {v_term:.4f} (Re = {v_term * d / nu:.1f}); time shares "
          + ", ".join(f"{k} {v:.0%}" for k, v in shares.items()))
    print(f"output: {args.out}/ (velocity.bp, particles.pvd, track.csv, sedimenting_disk_2d.png)")
# -
