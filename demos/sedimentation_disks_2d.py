# # Hundreds of disks settling in a closed box
#
# A regular array of resolved disks, slightly heavier than the fluid, sits above clear fluid
# in a closed box and is released at rest: the heavy suspension above the light fluid is
# unstable and falls in fingers, a Rayleigh–Taylor-like instability (after the 504-disk
# simulation of Glowinski et al. 2001, J. Comput. Phys. 169:363, and Pan, Joseph &
# Glowinski 2001, J. Fluid Mech. 434:23; here with the disks and fluid of their DKT case,
# d = 0.2 cm, 1.01 g/cm³, nu = 0.01 cm²/s, in cgs, not their box). Every disk is resolved
# by the penalty forcing on one uniform mesh (d/h = 4.2 by default, just above the
# forcing's floor of 4) and collides through the DEM (Hertz–Mindlin, lubrication below a
# cell). The run reports what a stress test must show: no disk overlaps another by more
# than the DEM's few per cent of a radius, no velocity blows up, the budgets of mass (the
# liquid's net momentum, zero in a closed box) and momentum (the disks' and the liquid's
# against the impulse of their submerged weight and the walls' load), and the cost split
# between fluid, forcing and DEM.
# `demos/scenes/sedimentation_disks_2d.toml` is the same case as a scene.
#
# `python demos/sedimentation_disks_2d.py` (504 disks, 1 s: about three minutes on one core),
# `--rows 4 --t-end 0.1` to try.

# +
import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI
from scipy.spatial import cKDTree

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.coupling import CoupledStep, PenaltyForcing
from fdcoupling.coupling.base import COUPLING_TOLERANCE
from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.io import FieldWriter, ParticleWriter

parser = argparse.ArgumentParser()
parser.add_argument("--rows", type=int, default=21, help="rows of 24 disks (21: 504)")
parser.add_argument("--d-over-h", type=float, default=4.2, help="cells per diameter")
parser.add_argument("--t-end", type=float, default=1.0)
parser.add_argument("--dt", type=float, default=0.01)
parser.add_argument("--coupling-iterations", type=int, default=10,
                    help="most passes per step while the disks' load converges (1: partitioned)")
parser.add_argument("--coupling-tolerance", type=float, default=COUPLING_TOLERANCE,
                    help="a step has converged when the fluid's load at its end is this "
                    "close (relative) to the one the disks moved with")
parser.add_argument("--virtual-mass", type=float, default=None,
                    help="added-mass stabilisation in rho_f V (default: the coupling's, 1 here)")
parser.add_argument("--out", type=Path, default=Path("results/sedimentation_disks_2d"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
d, rho_f, rho_p, nu, g = 0.2, 1.0, 1.01, 0.01, 981.0
columns, spacing = 24, 1.25 * d
width = columns * spacing + d            # half a gap of clear fluid beside the walls
height = args.rows * spacing + 12 * d    # and 12 d of clear fluid below the array
# -

# One uniform mesh: the disks will go everywhere. The array fills the top of the box,
# row by row, with a gap of a quarter diameter between neighbours (about a cell).
#
# The coupling is strong: each step is taken again, from its start, until the load the
# fluid gives the disks at its end is the one they moved with (`coupling_iterations`, at
# most 10 passes here; about three are needed). The partitioned step (1), which moves the
# disks with the last step's load stabilised by a virtual mass, holds one or two disks but
# not this array: a row of disks a cell apart under a lid is a piston whose added mass is
# many times its displaced fluid, and the rows oscillate against the lid with growing
# amplitude unless the virtual mass is raised to about 16 (docs/verification.md).

# +
domain = meshing.box(comm, (0.0, 0.0), (width, height), h=d / args.d_over_h)
forcing = PenaltyForcing(domain.mesh)
solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names],
                          density=rho_f, viscosity=rho_f * nu, dt=args.dt,
                          extra_terms=forcing.terms)
i, j = np.meshgrid(np.arange(columns), np.arange(args.rows))
centres = np.column_stack([(i.ravel() + 0.5) * spacing + 0.5 * d,
                           height - (j.ravel() + 0.5) * spacing - 0.5 * d])
particles = Particles.create(centres, d / 2, rho_p, dim=2)
dem = DEM(particles, [Material(1e5, 0.3, restitution=0.5, friction=0.1)],
          walls=box_walls((0.0, 0.0), (width, height)), gravity=(0.0, -g),
          fluid_density=rho_f)
sim = CoupledStep(solver, dem, forcing, virtual_mass=args.virtual_mass,
                  coupling_iterations=args.coupling_iterations,
                  coupling_tolerance=args.coupling_tolerance)
if comm.rank == 0:
    print(f"{len(centres)} disks, {solver.num_dofs} dofs, DEM dt {dem.dt:.2e} s")
# -

# Time loop: fields and particles every 0.05 s; each step the largest overlap between two
# disks (relative to the radius), the largest speed, the disks' centre of mass and the
# budgets. Mass: in a closed box an incompressible flow carries no net momentum (the
# integral of u is minus that of x div u, with u = 0 on the walls), so the integral of
# rho_f u, against the momentum the disks carry, measures the mass the discrete flow loses
# or makes; beside it the divergence's L2 norm against the velocity gradient's. Momentum:
# what the disks and the liquid carry, sum (rho_p - rho_f) V v + integral of rho_f u (the
# liquid inside a disk moves with it), changes only by the disks' submerged weight and the
# walls' load: the disks' contacts (the DEM's wall forces) and the liquid's (its consistent
# reaction force on all four walls at once: their corners counted once). The impulse of
# weight and load, summed step by step, against the momentum: what the coupling gains or
# loses.

# +
u, dx = solver.u, ufl.dx(domain=solver.mesh)
budget_forms = [dolfinx.fem.form(f) for f in (rho_f * u[1] * dx, ufl.div(u) ** 2 * dx,
                                              ufl.inner(ufl.grad(u), ufl.grad(u)) * dx)]
submerged_weight = len(centres) * (rho_p - rho_f) * np.pi * d**2 / 4 * g
buoyant_mass = (rho_p - rho_f) * np.pi * d**2 / 4
fields = FieldWriter(comm, args.out, [solver.u, solver.p])
pwriter = ParticleWriter(args.out) if comm.rank == 0 else None
every = max(1, int(round(0.05 / args.dt)))
history, impulse = [], 0.0
while solver.t < args.t_end - 1e-12:
    sim.step()
    x = particles.x[:, :2]
    pairs = cKDTree(x).query_pairs(d, output_type="ndarray")
    gap = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - d if len(pairs) else [0.0]
    budget = comm.allreduce(np.array([dolfinx.fem.assemble_scalar(f) for f in budget_forms]),
                            op=MPI.SUM)
    loads = (-solver.boundary_force(domain.boundary_names)[1], -dem.wall_force[:, 1].sum())
    impulse += (sum(loads) - submerged_weight) * solver.dt
    history.append([solver.t, max(0.0, -np.min(gap)) / (d / 2),
                    np.abs(particles.v[:, :2]).max(), *x.mean(axis=0), budget[0],
                    buoyant_mass * particles.v[:, 1].sum(), *np.sqrt(budget[1:]),
                    *np.array(loads) / submerged_weight, impulse])
    if solver.step_count % every == 0:
        fields.write(solver.t)
        if pwriter:
            pwriter.write(solver.t, particles)
fields.close()
history = np.array(history)
# -

# Results: the stress-test figures, the cost split, and how far the array has fallen.

# +
if comm.rank == 0:
    shares = sim.times.shares()
    per_step = {k: getattr(sim.times, k) / solver.step_count for k in shares}
    after = history[:, 0] >= min(0.1, history[-1, 0])
    summary = {"disks": len(centres), "dofs": solver.num_dofs, "steps": solver.step_count,
               "max_overlap_over_radius": float(history[:, 1].max()),
               "max_speed_cm_s": float(history[:, 2].max()),
               "centre_of_mass_drop_cm": float(history[0, 4] - history[-1, 4]),
               # after the start (the first 0.1 s: the pressure builds up), against the
               # momentum of the liquid the disks displace
               "liquid_momentum_over_displaced_after_start": float(
                   np.abs(history[after, 5]).max()
                   / (rho_f / (rho_p - rho_f) * np.abs(history[:, 6]).max())),
               "divergence_over_gradient_median": float(np.median(history[:, 7]
                                                                  / history[:, 8])),
               "momentum_budget_error_over_weight_impulse": float(
                   np.abs(history[:, 5] + history[:, 6] - history[:, 11]).max()
                   / (submerged_weight * solver.t)),
               "wall_load_over_submerged_weight_at_end": {"liquid": float(history[-1, 9]),
                                                          "contacts": float(history[-1, 10])},
               "passes_per_step": sim.passes_per_step,
               "unconverged_steps": sim.unconverged_steps,
               "largest_unconverged_residual": sim.unconverged_residual,
               # each step's first pass: the partitioned step's load lag (docs/accuracy.md)
               "coupling_lag": sim.lag(),
               "time_shares": shares, "seconds_per_step": per_step}
    np.savetxt(args.out / "history.csv", history, delimiter=",",
               header="t,max_overlap_over_radius,max_speed,x_mean,y_mean,liquid_momentum_y,"
               "disk_momentum_y,divergence_l2,gradient_l2,liquid_load_over_weight,"
               "contact_load_over_weight,impulse_y", comments="")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(8, 4))
    ax[0].scatter(particles.x[:, 0], particles.x[:, 1], s=4)
    ax[0].set(xlabel="x (cm)", ylabel="y (cm)", xlim=(0, width), ylim=(0, height),
              aspect="equal", title=f"t = {solver.t:.2f} s")
    ax[1].plot(history[:, 0], history[0, 4] - history[:, 4], label="centre of mass drop (cm)")
    ax[1].plot(history[:, 0], history[:, 1], label="largest overlap / radius")
    ax[1].set(xlabel="t (s)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out / "sedimentation_disks_2d.png", dpi=120)
    print(f"largest overlap {summary['max_overlap_over_radius']:.3f} r, largest speed "
          f"{summary['max_speed_cm_s']:.3g} cm/s; time shares "
          + ", ".join(f"{k} {v:.0%}" for k, v in shares.items())
          + f"; {summary['passes_per_step']:.2f} passes per step, "
          f"{summary['unconverged_steps']} steps unconverged (residual up to "
          f"{summary['largest_unconverged_residual']:.1e}); first passes' load lag: median "
          "{median:.2g}, largest {largest:.2g}".format(**summary["coupling_lag"]))
    print(f"output: {args.out}/ (velocity.bp, particles.pvd, history.csv, "
          "sedimentation_disks_2d.png)")
# -
