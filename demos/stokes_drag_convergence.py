# # Convergence of the Stokes drag of a resolved cylinder
#
# A cylinder of radius $R_1$ translates at $U$ (or rotates at $\Omega$) at the centre of a
# fixed cylinder of radius $R_2$. Its drag and torque per unit length are known exactly,
#
# $$ F = \frac{4\pi\mu U}{\ln(R_2/R_1) - (R_2^2 - R_1^2)/(R_2^2 + R_1^2)}, \qquad
#    T = \frac{4\pi\mu\Omega R_1^2 R_2^2}{R_2^2 - R_1^2}. $$
#
# The cylinder is not in the mesh: the penalty forcing of fdcoupling holds the fluid inside
# it in rigid motion. We refine the mesh near it and plot the errors against the number of
# cells per diameter, with and without the retraction of the indicator's surface.
#
# `python demos/stokes_drag_convergence.py` (about two minutes), `--sizes 8,16` to try.

# +
import argparse
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.verify.stokes_drag import exact_2d, stokes_drag_2d_run

parser = argparse.ArgumentParser()
parser.add_argument("--sizes", default="8,16,32", help="cells per diameter, comma-separated")
parser.add_argument("--out", type=Path, default=Path("results/stokes_drag_convergence"))
args = parser.parse_args()
sizes = [int(s) for s in args.sizes.split(",")]
comm = MPI.COMM_WORLD
u = omega = 1e-2
drag, torque = exact_2d(u, omega)
# -

# +
rows = []
for n in sizes:
    for retraction in (0.15, 0.0):
        opts = {"retraction": retraction}
        fx, _, dofs, _ = stokes_drag_2d_run(comm, n, u=u, forcing_options=opts)
        _, tz, _, _ = stokes_drag_2d_run(comm, n, omega=omega, forcing_options=opts)
        rows.append((n, retraction, dofs, fx / drag - 1, tz / torque - 1))
        if comm.rank == 0:
            print(f"d/h = {n:3d}, retraction {retraction:.2f}: {dofs} dofs, drag error "
                  f"{rows[-1][3]:+.3%}, torque error {rows[-1][4]:+.3%}")
rows = np.array(rows)
# -

# +
if comm.rank == 0:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    args.out.mkdir(parents=True, exist_ok=True)
    np.savetxt(args.out / "errors.csv", rows, delimiter=",",
               header="d_over_h,retraction,dofs,drag_error,torque_error", comments="")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for retraction, style in ((0.0, "o--"), (0.15, "s-")):
        sel = rows[:, 1] == retraction
        for col, name in ((3, "drag"), (4, "torque")):
            ax.loglog(rows[sel, 0], np.maximum(np.abs(rows[sel, col]), 1e-5), style,
                      label=f"{name}, retraction {retraction}")
    ax.loglog(rows[:, 0], 0.5 / rows[:, 0], "k:", label="first order")
    ax.set(xlabel="cells per diameter d/h", ylabel="|relative error|")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "stokes_drag_convergence.png", dpi=120)
    print(f"output: {args.out}/ (errors.csv, stokes_drag_convergence.png)")
# -
