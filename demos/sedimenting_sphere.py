# # A sphere settling in a closed box (after ten Cate et al. 2002)
#
# A sphere (d = 15 mm, 1120 kg/m³) is released at rest 0.1275 m above the bottom of a
# 10 x 10 x 16 cm box of silicone oil (case E1: 970 kg/m³, 0.373 Pa s) and settles. The
# fluid is solved on a gmsh mesh refined along the path of the sphere; the sphere is a DEM
# particle; the implicit penalty forcing couples them (sharp indicator at the quadrature
# points), with the momentum of the fluid inside the sphere measured, and a virtual-mass
# stabilisation that keeps the explicit coupling stable at this density ratio of 1.15.
#
# `python demos/sedimenting_sphere.py` (about a minute at the default coarse resolution),
# `mpiexec -n 2 python demos/sedimenting_sphere.py --d-over-h 8 --t-end 1.5` for more.

# +
import argparse
import json
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.io import FieldWriter, ParticleWriter
from fdcoupling.verify.ten_cate import cases, plot_velocity, settling_sphere

parser = argparse.ArgumentParser()
parser.add_argument("--case", default="E1", choices=("E1", "E2", "E3"))
parser.add_argument("--d-over-h", type=float, default=5.0, help="cells per diameter on the path")
parser.add_argument("--dt", type=float, default=0.02)
parser.add_argument("--t-end", type=float, default=1.0)
parser.add_argument("--out", type=Path, default=Path("results/sedimenting_sphere"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
# -

# The run writes the fields every 0.1 s and the sphere every step (ParaView: open
# `velocity.bp` and `particles.pvd`); the velocity is plotted against the experiment.

# +
state = {}


def output(sim):
    if "fields" not in state:
        state["fields"] = FieldWriter(comm, args.out, [sim.solver.u, sim.solver.p])
        state["particles"] = ParticleWriter(args.out) if comm.rank == 0 else None
    if sim.solver.step_count % max(1, int(round(0.1 / args.dt))) == 0:
        state["fields"].write(sim.solver.t)
        if state["particles"]:
            state["particles"].write(sim.solver.t, sim.dem.particles)


times, velocity, sim = settling_sphere(comm, args.case, d_over_h=args.d_over_h, dt=args.dt,
                                       t_end=args.t_end, progress=output)
state["fields"].close()
# -

# +
if comm.rank == 0:
    u_exp = cases()[args.case]["u_max_exp_m_s"]
    summary = {"case": args.case, "u_max": float(velocity.max()), "u_max_experiment": u_exp,
               "dofs": sim.solver.num_dofs, "steps": sim.solver.step_count,
               "time_shares": sim.times.shares()}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    np.savetxt(args.out / "track.csv", np.column_stack([times, velocity]), delimiter=",",
               header="t_s,settling_velocity_m_s", comments="")
    plot_velocity(args.out, args.case, times, velocity)
    print(f"{sim.solver.num_dofs} dofs: u_max = {velocity.max():.4f} m/s "
          f"(experiment {u_exp:.4f}); time shares "
          + ", ".join(f"{k} {v:.0%}" for k, v in sim.times.shares().items()))
    print(f"output: {args.out}/ (velocity.bp, particles.pvd, track.csv, "
          f"ten_cate_{args.case}_velocity.png)")
# -
