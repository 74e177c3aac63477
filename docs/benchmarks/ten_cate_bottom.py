"""ten Cate E1 followed to the bottom (t = 4 s): velocity and gap curves against Fig. 5.

    python docs/benchmarks/ten_cate_bottom.py [D_OVER_H] [CASE] [LUBRICATION_RANGE] [MESH]
        [KEY=VALUE ...]

MESH: ``static`` (default: gmsh's mesh refined to h = d / D_OVER_H along the whole path,
down to the bottom), ``dynamic`` (the mesh that follows the sphere, the base bisected;
KEY=VALUE sets :class:`~fdcoupling.coupling.FollowingMesh`'s keywords,
``cells_per_diameter`` defaulting to D_OVER_H), ``dynamic-gmsh`` (the same, the box meshed
anew by gmsh at each remesh) or ``bisected`` (the dynamic run's base mesh bisected once
along the whole path with the zone the dynamic run would give the sphere at each point,
never re-made: the dynamic run's cells without its remeshing). gmsh's and the bisected
meshes do not give the same cells for the same number: gmsh's tetrahedra come out with
mean edges of about 1.3 h, the bisected ones between size / sqrt(2) and sqrt(2) x size, so
the script prints the median d / mean edge of the cells within 1 d of the sphere's start,
the figure to match the meshes by. Writes
results/ten-cate-bottom[-MESH]/ten_cate_CASE_{velocity,gap}.png, a line per 0.2 s and at
the end one JSON line (u_max, the gap curve every 0.1 s, dofs, remeshes, core-seconds) to
compare the meshes by.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI
from fdcoupling.coupling import FollowingMesh
from fdcoupling.coupling.resolved.locate import cells_per_diameter
from fdcoupling.verify.ten_cate import (
    BOX,
    D,
    path_centres,
    plot_gap,
    plot_velocity,
    settling_sphere,
)

PATH_BOTTOM = 0.005  # m: the path reaches the bottom
FAR_CELLS_PER_D = 1.5  # the background (and the dynamic runs' base) mesh: h = d / this

d_over_h = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
case = sys.argv[2] if len(sys.argv) > 2 else "E1"
lubrication = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0  # cells; 0: off
mesh = sys.argv[4] if len(sys.argv) > 4 else "static"
if mesh not in ("static", "dynamic", "dynamic-gmsh", "bisected"):
    raise SystemExit("ten_cate_bottom.py: MESH is static, dynamic, dynamic-gmsh or bisected, "
                     f"not {mesh!r}")
follow = {k: float(v) for k, v in (arg.split("=") for arg in sys.argv[5:])}
comm = MPI.COMM_WORLD
start = time.perf_counter()
resolution = []


def report(sim):
    if sim.solver.step_count == 1:
        p = sim.dem.particles  # the cells within 1 d of the centre
        resolution.append(cells_per_diameter(sim.solver.mesh, p.x, p.radius, 2 * p.radius))
        if comm.rank == 0:
            print(f"{sim.solver.num_dofs} dofs, median d / mean edge within 1 d of the "
                  f"sphere {resolution[0]:.2f}", flush=True)
    if sim.solver.step_count % 20 == 0 and comm.rank == 0:
        p = sim.dem.particles
        remeshes = sim.following.remeshes if sim.following is not None else 0
        print(f"t = {sim.solver.t:.2f} s  gap/D = {(p.x[0, 2] - D / 2) / D:.4f}  "
              f"u = {-p.v[0, 2]:.5f} m/s  remeshes {remeshes}  "
              f"wall {time.perf_counter() - start:.0f} s", flush=True)


domain = None
if mesh == "bisected":
    zone = FollowingMesh(meshing.box(comm, (0.0, 0.0, 0.0), BOX, h=D / FAR_CELLS_PER_D),
                         **{"cells_per_diameter": d_over_h, **follow})
    path = np.array(path_centres(PATH_BOTTOM))
    domain = meshing.refine_locally(zone.base, zone.refinements(path, np.full(len(path),
                                                                              D / 2)))
times, vel, sim = settling_sphere(comm, case, d_over_h=d_over_h, far_cells_per_d=FAR_CELLS_PER_D,
                                  dt=0.01, t_end=4.0, path_bottom=PATH_BOTTOM,
                                  lubrication_range=lubrication, progress=report,
                                  follow=follow if mesh.startswith("dynamic") else None,
                                  remesh="gmsh" if mesh == "dynamic-gmsh" else "bisect",
                                  domain=domain)
wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
if comm.rank == 0:
    out = Path("results/ten-cate-bottom" + ("" if mesh == "static" else f"-{mesh}"))
    plot_velocity(out, case, times, vel)
    plot_gap(out, case, times, sim.gap_over_d)
    print(f"u_max = {vel.max():.5f} m/s, smallest gap/D = {sim.gap_over_d.min():.2e}, "
          f"{sim.solver.num_dofs} dofs, {wall:.0f} s on {comm.size} rank(s), shares "
          f"{sim.times.shares()}")
    every = np.arange(0, len(times), 10)
    print(json.dumps({"mesh": mesh, "case": case,
                      "d_over_h": d_over_h, "follow": follow,
                      "cells_per_d_near": resolution[0], "u_max": float(vel.max()),
                      "dofs": sim.solver.num_dofs,
                      "remeshes": sim.following.remeshes if sim.following is not None else 0,
                      "core_seconds": wall * comm.size, "t": times[every].tolist(),
                      "gap_over_d": sim.gap_over_d[every].tolist()}))
