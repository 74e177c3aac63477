# # Flow around a cylinder: the DFG benchmark 2D-2 (Re = 100)
#
# A parabolic inflow of peak speed 1.5 enters the channel $[0, 2.2]\times[0, 0.41]$ and
# sheds vortices behind the cylinder of diameter 0.1 (Schäfer & Turek 1996). We follow
# the drag and lift coefficients
#
# $$ C_D = \frac{2 F_D}{\rho \bar U^2 D}, \qquad C_L = \frac{2 F_L}{\rho \bar U^2 D}, $$
#
# with the force computed by the consistent (reaction-force) method of
# `ProjectionSolver.boundary_force`, and write the flow for ParaView.
#
# `python demos/dfg_cylinder.py` (about 6 minutes on one core) or
# `mpiexec -n 2 python demos/dfg_cylinder.py --h 0.05 --t-end 1` for a quick look.

# +
import argparse
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.io import FieldWriter
from fdcoupling.verify.dfg import dfg_solver, plot_coefficients

parser = argparse.ArgumentParser()
parser.add_argument("--h", type=float, default=0.02, help="mesh size away from the cylinder")
parser.add_argument("--dt", type=float, default=0.0025)
parser.add_argument("--t-end", type=float, default=8.0)
parser.add_argument("--out", type=Path, default=Path("results/dfg_cylinder"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
u_max, u_bar, diameter = 1.5, 1.0, 0.1
# -

# The mesh is four times finer on the cylinder than in the channel; the boundaries are
# named `inlet`, `outlet`, `walls` and `cylinder`.

# +
solver = dfg_solver(comm, u_max, args.h, args.h / 5, args.dt)
if comm.rank == 0:
    print(f"{solver.num_dofs} dofs, {int(round(args.t_end / args.dt))} steps")
# -

# Time loop: the fields are written 20 times per unit time, the coefficients every step.

# +
times, coefficients = [], []
every = max(1, int(round(0.05 / args.dt)))
with FieldWriter(comm, args.out, [solver.u, solver.p]) as writer:
    while solver.t < args.t_end - 1e-12:
        solver.step()
        coefficients.append(2 * solver.boundary_force("cylinder") / (u_bar**2 * diameter))
        times.append(solver.t)
        if solver.step_count % every == 0:
            writer.write(solver.t)
coefficients = np.array(coefficients)
plot_coefficients(comm, args.out, np.array(times), coefficients[:, 0], coefficients[:, 1])
if comm.rank == 0:
    last = np.array(times) > args.t_end - 2.0
    print(f"over the last 2 time units: C_D,max = {coefficients[last, 0].max():.4f}, "
          f"C_L,max = {coefficients[last, 1].max():.4f}")
    print(f"output: {args.out}/ (velocity.bp, pressure.bp, dfg_2d_2_coefficients.png)")
# -
