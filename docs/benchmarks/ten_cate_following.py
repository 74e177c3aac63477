"""ten Cate E1 to the bottom on the static refined path and on the mesh that follows the
sphere (dynamic refinement), at the same d/h: u_max, the gap curve and the cost of each.

    python docs/benchmarks/ten_cate_following.py [D_OVER_H] [MESH]

MESH: ``static``, ``dynamic`` or ``both`` (default; one after the other). Each run prints
one JSON line (u_max, the gap curve every 0.1 s, dofs, remeshes, core-seconds); with
``both`` the comparison follows: u_max's relative difference and the largest difference
of the gap curves over D.
"""

import json
import sys
import time

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.verify.ten_cate import settling_sphere

d_over_h = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
meshes = ["static", "dynamic"] if len(sys.argv) < 3 or sys.argv[2] == "both" else [sys.argv[2]]
comm = MPI.COMM_WORLD
runs = {}
for mesh in meshes:
    start = time.perf_counter()
    times, vel, sim = settling_sphere(comm, "E1", d_over_h=d_over_h, far_cells_per_d=1.5,
                                      dt=0.01, t_end=4.0, path_bottom=0.005,
                                      follow={} if mesh == "dynamic" else None)
    wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
    every = np.arange(0, len(times), 10)
    following = getattr(sim, "following", None)
    runs[mesh] = {"mesh": mesh, "d_over_h": d_over_h, "u_max": float(vel.max()),
                  "t_u_max": float(times[vel.argmax()]), "dofs": sim.solver.num_dofs,
                  "remeshes": getattr(following, "remeshes", 0) if following else 0,
                  "core_seconds": wall * comm.size, "shares": sim.times.shares(),
                  "t": times[every].tolist(), "gap_over_d": sim.gap_over_d[every].tolist()}
    if comm.rank == 0:
        print(json.dumps(runs[mesh]), flush=True)
if len(runs) == 2 and comm.rank == 0:
    static, dynamic = runs["static"], runs["dynamic"]
    gap = np.abs(np.subtract(static["gap_over_d"], dynamic["gap_over_d"])).max()
    print(f"u_max {static['u_max']:.5f} (static) and {dynamic['u_max']:.5f} m/s (dynamic): "
          f"{dynamic['u_max'] / static['u_max'] - 1:+.2%}; gap curves at most {gap:.4f} D "
          f"apart; {static['core_seconds']:.0f} and {dynamic['core_seconds']:.0f} core-s")
