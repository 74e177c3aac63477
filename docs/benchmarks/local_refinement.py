"""What local refinement buys: the stokes-drag-2d cylinder at d/h = 16 and 32 on a mesh
refined around the particle (the default of the case) and on a uniform mesh of that size.

    python docs/benchmarks/local_refinement.py
"""

import time

import numpy as np
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling import PenaltyForcing, RigidBodies
from fdcoupling.fluid import NoSlip, ProjectionSolver
from fdcoupling.verify import stokes_drag

comm = MPI.COMM_WORLD
u = 1e-2
exact = stokes_drag.exact_2d(u, 0.0)[0]
print("| d/h | mesh | dofs | steps | wall (s) | drag error |")
print("|---|---|---|---|---|---|")
for n in (16, 32):
    start = time.perf_counter()
    fx, _, dofs, steps = stokes_drag.stokes_drag_2d_run(comm, n, u=u)
    wall = time.perf_counter() - start
    print(f"| {n} | refined around the particle | {dofs} | {steps} | {wall:.1f} | "
          f"{fx / exact - 1:+.2%} |", flush=True)
    start = time.perf_counter()
    h = 2 * stokes_drag.R1 / n
    domain = meshing.disk(comm, stokes_drag.R2, h)
    forcing = PenaltyForcing(domain.mesh)
    solver = ProjectionSolver(domain, [NoSlip("wall")], density=1.0, viscosity=1.0, dt=0.05,
                              extra_terms=forcing.terms)
    forcing.attach(solver)
    bodies = RigidBodies(np.zeros((1, 3)), np.array([[u, 0, 0]]), np.zeros((1, 3)),
                         np.array([stokes_drag.R1]))
    previous = None
    while solver.t < 10.0:
        forcing.update(bodies)
        solver.step()
        current = forcing.force[0, 0]
        if previous is not None and abs(current - previous) < 1e-5 * abs(current) * 0.05:
            break
        previous = current
    wall = time.perf_counter() - start
    print(f"| {n} | uniform | {solver.num_dofs} | {solver.step_count} | {wall:.1f} | "
          f"{current / exact - 1:+.2%} |", flush=True)
