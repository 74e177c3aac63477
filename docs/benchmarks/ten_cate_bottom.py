"""ten Cate E1 followed to the bottom (t = 4 s): velocity and gap curves against Fig. 5.

    python docs/benchmarks/ten_cate_bottom.py [D_OVER_H] [CASE] [LUBRICATION_RANGE] [MESH]

MESH: ``static`` (default: the mesh refined to d/h along the whole path, down to the
bottom) or ``dynamic`` (the mesh that follows the sphere at the same d/h). Writes
results/ten-cate-bottom[-dynamic]/ten_cate_CASE_{velocity,gap}.png, a line per 0.2 s and
at the end one JSON line (u_max, the gap curve every 0.1 s, dofs, remeshes, core-seconds)
to compare the two meshes by.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.verify.ten_cate import D, plot_gap, plot_velocity, settling_sphere

d_over_h = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
case = sys.argv[2] if len(sys.argv) > 2 else "E1"
lubrication = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0  # cells; 0: off
dynamic = len(sys.argv) > 4 and sys.argv[4] == "dynamic"
comm = MPI.COMM_WORLD
start = time.perf_counter()


def report(sim):
    if sim.solver.step_count % 20 == 0 and comm.rank == 0:
        p = sim.dem.particles
        remeshes = sim.following.remeshes if sim.following is not None else 0
        print(f"t = {sim.solver.t:.2f} s  gap/D = {(p.x[0, 2] - D / 2) / D:.4f}  "
              f"u = {-p.v[0, 2]:.5f} m/s  remeshes {remeshes}  "
              f"wall {time.perf_counter() - start:.0f} s", flush=True)


times, vel, sim = settling_sphere(comm, case, d_over_h=d_over_h, far_cells_per_d=1.5,
                                  dt=0.01, t_end=4.0, path_bottom=0.005,
                                  lubrication_range=lubrication, progress=report,
                                  follow={} if dynamic else None)
wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
if comm.rank == 0:
    out = Path("results/ten-cate-bottom" + ("-dynamic" if dynamic else ""))
    plot_velocity(out, case, times, vel)
    plot_gap(out, case, times, sim.gap_over_d)
    print(f"u_max = {vel.max():.5f} m/s, smallest gap/D = {sim.gap_over_d.min():.2e}, "
          f"{sim.solver.num_dofs} dofs, {wall:.0f} s on {comm.size} rank(s), shares "
          f"{sim.times.shares()}")
    every = np.arange(0, len(times), 10)
    print(json.dumps({"mesh": "dynamic" if dynamic else "static", "case": case,
                      "d_over_h": d_over_h, "u_max": float(vel.max()),
                      "dofs": sim.solver.num_dofs,
                      "remeshes": sim.following.remeshes if dynamic else 0,
                      "core_seconds": wall * comm.size, "t": times[every].tolist(),
                      "gap_over_d": sim.gap_over_d[every].tolist()}))
