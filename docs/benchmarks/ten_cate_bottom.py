"""ten Cate E1 followed to the bottom (t = 4 s): velocity and gap curves against Fig. 5.

    python docs/benchmarks/ten_cate_bottom.py [D_OVER_H] [CASE] [LUBRICATION_RANGE]

Writes results/ten-cate-bottom/ten_cate_CASE_{velocity,gap}.png and a line per 0.2 s.
The mesh is refined to d/h along the whole path, down to the bottom.
"""

import sys
import time
from pathlib import Path

from fdcoupling._dolfinx import MPI
from fdcoupling.verify.ten_cate import D, plot_gap, plot_velocity, settling_sphere

d_over_h = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
case = sys.argv[2] if len(sys.argv) > 2 else "E1"
lubrication = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0  # cells; 0: off
comm = MPI.COMM_WORLD
start = time.perf_counter()


def report(sim):
    if sim.solver.step_count % 20 == 0 and comm.rank == 0:
        p = sim.dem.particles
        print(f"t = {sim.solver.t:.2f} s  gap/D = {(p.x[0, 2] - D / 2) / D:.4f}  "
              f"u = {-p.v[0, 2]:.5f} m/s  wall {time.perf_counter() - start:.0f} s", flush=True)


times, vel, sim = settling_sphere(comm, case, d_over_h=d_over_h, far_cells_per_d=1.5,
                                  dt=0.01, t_end=4.0, path_bottom=0.005,
                                  lubrication_range=lubrication, progress=report)
if comm.rank == 0:
    out = Path("results/ten-cate-bottom")
    plot_velocity(out, case, times, vel)
    plot_gap(out, case, times, sim.gap_over_d)
    print(f"u_max = {vel.max():.5f} m/s, smallest gap/D = {sim.gap_over_d.min():.2e}, "
          f"{sim.solver.num_dofs} dofs, {time.perf_counter() - start:.0f} s on {comm.size} "
          f"rank(s), shares {sim.times.shares()}")
