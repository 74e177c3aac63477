# # Lid-driven cavity at Re = 1000
#
# The unit square is closed by three no-slip walls; its lid moves at unit speed. We march
# the incompressible Navier–Stokes equations
#
# $$
# \rho\left(\partial_t u + u\cdot\nabla u\right) = -\nabla p + \mu\Delta u,
# \qquad \nabla\cdot u = 0,
# $$
#
# with fdcoupling's incremental pressure-correction scheme (Taylor–Hood P2/P1) to steady
# state and compare the centre-line velocities with the tables of Ghia, Ghia & Shin (1982).
#
# Run it with `python demos/lid_driven_cavity.py` or `mpiexec -n 2 python demos/...`;
# `--n 16` makes it small.

# +
import argparse
from pathlib import Path

from mpi4py import MPI

from fdcoupling.io import FieldWriter
from fdcoupling.verify.cavity import plot_profiles, solve_cavity

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--re", type=int, default=1000, choices=(100, 1000))
parser.add_argument("--n", type=int, default=32, help="cells per side")
parser.add_argument("--out", type=Path, default=Path("results/lid_driven_cavity"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
# -

# `solve_cavity` builds the structured gmsh mesh with the boundaries `top` (the lid),
# `left`, `right` and `bottom`, and marches until the velocity changes by less than
# 1e-4 per unit time. It returns the solver and the largest deviations from Ghia's points.

# +
solver, error_u, error_v = solve_cavity(comm, args.re, args.n, steady_tol=1e-4)
# -

# The velocity and pressure go to VTX (`.bp`) folders that ParaView opens; the
# centre-line profiles against Ghia's points go to a PNG.

# +
with FieldWriter(comm, args.out, [solver.u, solver.p]) as writer:
    writer.write(solver.t)
plot_profiles(comm, args.out, args.re, solver)
if comm.rank == 0:
    print(f"Re = {args.re}, {args.n} x {args.n} cells, {solver.num_dofs} dofs, "
          f"steady at t = {solver.t:.1f} after {solver.step_count} steps")
    print(f"max |u - u_Ghia| = {error_u:.4f}, max |v - v_Ghia| = {error_v:.4f}")
    print(f"output: {args.out}/ (velocity.bp, pressure.bp, cavity_Re{args.re}.png)")
# -
