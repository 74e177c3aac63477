# # Sixty-four spheres settling in a closed box, on a mesh that follows them
#
# A 4 x 4 x 4 array of resolved spheres, denser than the liquid, is released at rest in a
# closed box, falls as a cloud and piles up on the bottom: contacts everywhere, between
# spheres and with the walls. The spheres and the liquid are those of ten Cate et al.
# (2002, Phys. Fluids 14:4012), case E1 (d = 15 mm, 1120 kg/m³ in silicone oil of
# 970 kg/m³ and 0.373 Pa s: a single sphere's Reynolds number 1.5), whose single sphere
# `fdcoupling verify ten-cate` checks. A uniform mesh fine enough for 64 resolved spheres
# would not fit this machine; the mesh follows the spheres instead (dynamic refinement):
# gmsh meshes the box anew, fine (d / 6) within half a diameter of every sphere's surface
# and coarse (d / 1.5) elsewhere, whenever a sphere nears the edge of its zone, and the
# flow is interpolated onto the new mesh. The run reports what a stress test must show:
# no sphere overlaps another by more than the DEM's few per cent of a radius, no speed
# blows up, the spheres' centre of mass only falls; the budgets of mass (the liquid's net
# momentum, zero in a closed box) and momentum (the spheres' and the liquid's against the
# impulse of their submerged weight and the walls' load); and the cost split
# between fluid, forcing, DEM and remeshing.
#
# `mpiexec -n 2 python demos/sedimentation_spheres_3d.py` (64 spheres, 4 s: about 85
# minutes on two cores), `--side 2 --t-end 0.05` to try.

# +
import argparse
import json
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI
from scipy.spatial import cKDTree

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx, ufl
from fdcoupling.coupling import CoupledStep, FollowingMesh, PenaltyForcing
from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.io import FieldWriter, ParticleWriter
from fdcoupling.scene.sizes import peak_memory_mb

parser = argparse.ArgumentParser()
parser.add_argument("--side", type=int, default=4, help="spheres along each edge (4: 64)")
parser.add_argument("--cells-per-diameter", type=float, default=6.0,
                    help="the size asked of gmsh near the spheres: d / this")
parser.add_argument("--t-end", type=float, default=4.0)
parser.add_argument("--dt", type=float, default=0.01)
parser.add_argument("--out", type=Path, default=Path("results/sedimentation_spheres_3d"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
d, rho_f, mu, rho_p, g = 0.015, 970.0, 0.373, 1120.0, 9.81
spacing = 1.5 * d                            # half a diameter between neighbours
width = (args.side - 1) * spacing + 3.5 * d  # 1.25 d of liquid beside the array
height = width + 2 * d
box = (width, width, height)
# -

# The array's lowest row starts a diameter above the bottom. The base mesh (d / 1.5) is what gmsh
# makes far from the spheres; `FollowingMesh` asks it for d / `cells_per_diameter` within
# `shell` = 0.5 d of each surface, graded back over `transition` = 0.5 d, and re-makes the
# mesh once a sphere has moved `trigger` x `shell` = 0.25 d (gmsh's tetrahedra come out
# at about 1.3 times the size asked for: 6 gives ten Cate's sphere 4.4 cells across, the
# resolution at which its u_max is 0.1 % from the static mesh's; docs/scenes.md).

# +
axis = (np.arange(args.side) - (args.side - 1) / 2) * spacing
i, j, k = np.meshgrid(axis + width / 2, axis + width / 2, axis - axis[0] + 1.5 * d,
                      indexing="ij")
centres = np.column_stack([i.ravel(), j.ravel(), k.ravel()])
radius = np.full(len(centres), d / 2)


def mesher(balls):
    return meshing.box(comm, (0.0, 0.0, 0.0), box, h=d / 1.5, refinements=balls)


following = FollowingMesh(mesher([]), cells_per_diameter=args.cells_per_diameter,
                          shell=0.5, transition=0.5, mesher=mesher)


def build(domain):
    """The forcing and the fluid solver on a new mesh (each remesh calls it)."""
    forcing = PenaltyForcing(domain.mesh)
    solver = ProjectionSolver(domain, [NoSlip(n) for n in domain.boundary_names],
                              density=rho_f, viscosity=mu, dt=args.dt,
                              extra_terms=forcing.terms)
    return forcing, solver


forcing, solver = build(following.mesh_around(centres, radius))
particles = Particles.create(centres, d / 2, rho_p)
material = Material(1e7, 0.3, restitution=0.9, friction=0.1)
dem = DEM(particles, [material], walls=box_walls((0.0, 0.0, 0.0), box),
          gravity=(0.0, 0.0, -g), fluid_density=rho_f)
sim = CoupledStep(solver, dem, forcing)
sim.following = following
del forcing  # sim holds the mesh's forcing: a remesh replaces it (and frees the old one)
submerged_weight = len(centres) * (rho_p - rho_f) * np.pi * d**3 / 6 * g
if comm.rank == 0:
    print(f"{len(centres)} spheres in a {width * 1e3:.0f} x {width * 1e3:.0f} x "
          f"{height * 1e3:.0f} mm box, {solver.num_dofs} dofs, DEM dt {dem.dt:.2e} s",
          flush=True)
# -

# The budgets, each step. Mass: in a closed box an incompressible flow carries no net
# momentum (the integral of u is minus that of x div u, with u = 0 on the walls), so the
# integral of rho_f u over the box, against the momentum the spheres carry, measures the
# mass the discrete flow loses or makes; beside it the divergence's L2 norm against the
# velocity gradient's. Momentum: what the spheres and the liquid carry, sum (rho_p - rho_f)
# V v + integral of rho_f u (the liquid inside a sphere moves with it), changes only by the
# spheres' submerged weight and the walls' load: the spheres' contacts (the DEM's wall
# forces) and the liquid's (its consistent reaction force on all six walls at once: their
# edges counted once). The impulse of weight and load, summed step by step, against the
# momentum: what the coupling gains or loses.


# +
def budget_forms(solver):
    u, dx = solver.u, ufl.dx(domain=solver.mesh)
    forms = [rho_f * u[2] * dx, ufl.div(u) ** 2 * dx, ufl.inner(ufl.grad(u), ufl.grad(u)) * dx]
    return solver, [dolfinx.fem.form(f) for f in forms]


def budgets(solver, forms):
    """The liquid's vertical momentum, the L2 norms of div u and grad u, and the walls'
    upward load from the liquid and from the contacts."""
    values = comm.allreduce(np.array([dolfinx.fem.assemble_scalar(f) for f in forms]),
                            op=MPI.SUM)
    liquid_load = -solver.boundary_force(solver.domain.boundary_names)[2]
    return values[0], np.sqrt(values[1]), np.sqrt(values[2]), liquid_load, \
        -dem.wall_force[:, 2].sum()


pwriter = ParticleWriter(args.out) if comm.rank == 0 else None
if pwriter:
    pwriter.write(0.0, particles)
every = max(1, int(round(0.05 / args.dt)))
buoyant_mass = (rho_p - rho_f) * np.pi * d**3 / 6
history, impulse = [], 0.0
forms = (None, [])
start = time.perf_counter()
while solver.t < args.t_end - 1e-12:
    following.follow(sim, build)
    sim.step()
    solver = sim.solver
    if forms[0] is not solver:  # a new mesh: a new solver
        forms = budget_forms(solver)
    x = particles.x
    pairs = cKDTree(x).query_pairs(d, output_type="ndarray")
    gap = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - d if len(pairs) else [0.0]
    liquid_momentum, div_norm, grad_norm, liquid_load, contact_load = budgets(solver, forms[1])
    sphere_momentum = buoyant_mass * particles.v[:, 2].sum()
    impulse += (liquid_load + contact_load - submerged_weight) * solver.dt
    history.append([solver.t, max(0.0, -np.min(gap)) / (d / 2), np.abs(particles.v).max(),
                    x[:, 2].mean(), liquid_momentum, sphere_momentum, div_norm, grad_norm,
                    liquid_load / submerged_weight, contact_load / submerged_weight,
                    impulse, len(pairs), following.remeshes])
    if solver.step_count % every == 0:
        if pwriter:
            pwriter.write(solver.t, particles)
        if comm.rank == 0:
            print(f"t = {solver.t:.2f} s  mean height {x[:, 2].mean() / d:.3f} d  "
                  f"largest speed {np.abs(particles.v).max() * 1e3:.2f} mm/s  walls' load "
                  f"{(liquid_load + contact_load) / submerged_weight:.3f} W  remeshes "
                  f"{following.remeshes}  {solver.num_dofs} dofs  "
                  f"wall {time.perf_counter() - start:.0f} s", flush=True)
history = np.array(history)
with FieldWriter(comm, args.out, [solver.u, solver.p]) as fields:  # the last mesh's flow
    fields.write(solver.t)
# -

# Results: the stress-test figures, the budgets, the cost split, the peak memory.

# +
peak_mb = peak_memory_mb(comm)
if comm.rank == 0:
    shares = sim.times.shares()
    after = history[:, 0] >= min(0.1, history[-1, 0])
    summary = {
        "spheres": len(centres), "steps": solver.step_count, "remeshes": following.remeshes,
        "dofs_at_end": solver.num_dofs,
        "max_overlap_over_radius": float(history[:, 1].max()),
        "max_speed_m_s": float(history[:, 2].max()),
        "centre_of_mass_drop_over_d": float((history[0, 3] - history[-1, 3]) / d),
        "centre_of_mass_largest_rise_over_d": float(max(0.0, np.diff(history[:, 3]).max()) / d),
        # after the start (the first 0.1 s: the pressure builds up), against the momentum
        # of the liquid the spheres displace
        "liquid_momentum_over_displaced_after_start": float(
            np.abs(history[after, 4]).max()
            / (rho_f / (rho_p - rho_f) * np.abs(history[:, 5]).max())),
        "divergence_over_gradient_median": float(np.median(history[:, 6] / history[:, 7])),
        "momentum_budget_error_over_weight_impulse": float(
            np.abs(history[:, 4] + history[:, 5] - history[:, 10]).max()
            / (submerged_weight * solver.t)),
        "wall_load_over_submerged_weight_at_end": {"liquid": float(history[-1, 8]),
                                                   "contacts": float(history[-1, 9])},
        "coupling_lag": sim.lag(),  # the partitioned step's load lag (docs/accuracy.md)
        "time_shares": shares,
        "seconds_per_step": {k: getattr(sim.times, k) / solver.step_count for k in shares},
        "wall_seconds": time.perf_counter() - start, "ranks": comm.size,
        "peak_memory_mb_per_rank": peak_mb}
    np.savetxt(args.out / "history.csv", history, delimiter=",",
               header="t,max_overlap_over_radius,max_speed,z_mean,liquid_momentum_z,"
               "sphere_momentum_z,divergence_l2,gradient_l2,liquid_load_over_weight,"
               "contact_load_over_weight,impulse_z,pairs_touching,remeshes",
               comments="")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(9, 4))
    ax[0].scatter(particles.x[:, 0] / d, particles.x[:, 2] / d, s=30)
    ax[0].set(xlabel="x / d", ylabel="z / d", xlim=(0, width / d), ylim=(0, height / d),
              aspect="equal", title=f"t = {solver.t:.2f} s (side view)")
    ax[1].plot(history[:, 0], history[:, 3] / d, label="mean height / d")
    ax[1].plot(history[:, 0], history[:, 1], label="largest overlap / radius")
    ax[1].plot(history[:, 0], history[:, 8] + history[:, 9],
               label="walls' load / submerged weight")
    ax[1].set(xlabel="t (s)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out / "sedimentation_spheres_3d.png", dpi=120)
    print(json.dumps(summary))
    print(f"output: {args.out}/ (velocity.bp, particles.pvd, history.csv, summary.json, "
          "sedimentation_spheres_3d.png)")
# -
