# # A sphere settling in a closed box (after ten Cate et al. 2002)
#
# A sphere (d = 15 mm, 1120 kg/m³) is released at rest 0.1275 m above the bottom of a
# 10 x 10 x 16 cm box of silicone oil (case E1: 970 kg/m³, 0.373 Pa s) and settles. This
# demo builds the whole case with the Python API, in the order of the method:
#
# 1. a gmsh mesh of the box, refined along the path of the sphere;
# 2. the implicit penalty (Brinkman) forcing, created before the fluid solver because it
#    adds its terms to the momentum equation;
# 3. the incremental pressure-correction Navier–Stokes solver;
# 4. the sphere as a DEM particle, with the box's walls;
# 5. the coupled step, which advances DEM, forcing and fluid together;
# 6. the loop, writing fields and particles for ParaView and the velocity for a plot
#    against the experiment.
#
# `python demos/sedimenting_sphere.py` (about a minute at the default coarse resolution),
# `mpiexec -n 2 python demos/sedimenting_sphere.py --d-over-h 8 --t-end 1.5` for more.
# The same case at the verification's resolutions is `fdcoupling verify ten-cate`.

# +
import argparse
import json
from pathlib import Path

import matplotlib
import numpy as np
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling import CoupledStep, PenaltyForcing
from fdcoupling.data import load_table
from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.io import FieldWriter, ParticleWriter

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

parser = argparse.ArgumentParser()
parser.add_argument("--case", default="E1", choices=("E1", "E2", "E3"))
parser.add_argument("--d-over-h", type=float, default=5.0, help="cells per diameter on the path")
parser.add_argument("--dt", type=float, default=0.02)
parser.add_argument("--t-end", type=float, default=1.0)
parser.add_argument("--out", type=Path, default=Path("results/sedimenting_sphere"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
# -

# The box, the sphere and the fluid of the case (ten Cate et al. 2002, Table 2):

# +
box = (0.10, 0.10, 0.16)
d, rho_p, z0, g = 0.015, 1120.0, 0.1275, 9.81
table = load_table("tencate2002_cases.csv", text_columns=("case",))
row = list(table["case"]).index(args.case)
rho_f, mu_f = table["rho_f_kg_m3"][row], table["mu_f_Pa_s"][row]
u_max_experiment = table["u_max_exp_m_s"][row]
# -

# ## 1. Mesh
# `d / h` cells across the sphere inside balls strung along its path, 1.5 cells per
# diameter far from it: the forcing needs at least 4 cells per diameter where the
# particle is (it refuses a coarser mesh, and stops a particle that leaves the path).

# +
h = d / args.d_over_h
path = [meshing.Refinement((box[0] / 2, box[1] / 2, z), 0.6 * d, h, 0.5 * d)
        for z in np.arange(0.05, z0 + 0.5 * d, 0.5 * d)]
domain = meshing.box(comm, (0.0, 0.0, 0.0), box, h=d / 1.5, refinements=path)
# -

# ## 2–3. Forcing and fluid
# The penalty kappa chi (u - U_p) is taken implicitly in the momentum solve (chi: the
# sharp indicator at the quadrature points of each cell); gravity acts on the particle
# only (in the fluid it would just add the hydrostatic pressure).

# +
forcing = PenaltyForcing(domain.mesh, quadrature_degree=4, penalty=1e3)
solver = ProjectionSolver(domain, [NoSlip(name) for name in domain.boundary_names],
                          density=rho_f, viscosity=mu_f, dt=args.dt, extra_terms=forcing.terms)
# -

# ## 4. The sphere in the DEM
# Its walls are the box's; the DEM step defaults to a fraction of the Rayleigh time and
# sub-cycles inside each fluid step once the sphere comes near a wall.

# +
particles = Particles.create([[box[0] / 2, box[1] / 2, z0]], d / 2, rho_p)
dem = DEM(particles, [Material(1e7, 0.3, restitution=0.9, friction=0.1)],
          walls=box_walls((0.0, 0.0, 0.0), box), gravity=(0.0, 0.0, -g), fluid_density=rho_f)
# -

# ## 5. The coupled step
# Each step: DEM, hand the sphere's motion to the forcing, tentative velocity, force and
# torque, projection, the momentum change of the fluid inside the sphere. The defaults
# stabilise the explicit coupling at this density ratio of 1.15 (a virtual mass of one
# displaced fluid mass, the Stokes drag taken implicitly) and add the squeeze-film force
# once the gap to the bottom drops below a cell.

# +
step = CoupledStep(solver, dem, forcing)
# -

# ## 6. March and write
# Fields every 0.1 s (ParaView: `velocity.bp`), the sphere at the same times
# (`particles.pvd`), the settling velocity every step.

# +
fields = FieldWriter(comm, args.out, [solver.u, solver.p])
spheres = ParticleWriter(args.out) if comm.rank == 0 else None
every = max(1, int(round(0.1 / args.dt)))
times, velocity = [0.0], [0.0]
while solver.t < args.t_end - 1e-12:
    step.step()
    times.append(solver.t)
    velocity.append(-particles.v[0, 2])
    if solver.step_count % every == 0:
        fields.write(solver.t)
        if spheres:
            spheres.write(solver.t, particles)
fields.close()
# -

# The settling velocity against the experiment (digitised Fig. 5b):

# +
if comm.rank == 0:
    name = {"E1": "E1_Re1.5", "E2": "E2_Re4.1", "E3": "E3_Re11.6"}[args.case]
    experiment = load_table(f"tencate2002_{name}_velocity_basilisk.csv")
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(times, velocity, label="fdcoupling")
    ax.plot(experiment["t_s"], -experiment["u_m_per_s"], "o", mfc="none", ms=4,
            label="ten Cate et al. 2002 (digitised)")
    ax.set(xlabel="t (s)", ylabel="settling velocity (m/s)", title=f"case {args.case}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / f"ten_cate_{args.case}_velocity.png", dpi=120)
    u_max = float(np.max(velocity))
    summary = {"case": args.case, "u_max": u_max, "u_max_experiment": u_max_experiment,
               "dofs": solver.num_dofs, "steps": solver.step_count,
               "time_shares": step.times.shares()}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    np.savetxt(args.out / "track.csv", np.column_stack([times, velocity]), delimiter=",",
               header="t_s,settling_velocity_m_s", comments="")
    print(f"{solver.num_dofs} dofs: u_max = {u_max:.4f} m/s (experiment "
          f"{u_max_experiment:.4f}); time shares "
          + ", ".join(f"{k} {v:.0%}" for k, v in step.times.shares().items()))
    print(f"output: {args.out}/ (velocity.bp, particles.pvd, track.csv, "
          f"ten_cate_{args.case}_velocity.png)")
# -
