"""What keeping each particle on one rank saves the unresolved coupling: the particle work
of a fluid step (deposit and read-back, and where every rank has every particle, the
gather of x, v and omega that the LAMMPS engine does after each advance) with the
particles replicated and with them kept on their ranks (``PhaseFields(distributed=True)``,
routed to their cells' ranks), at a few particle counts.

    mpiexec -n 2 python docs/benchmarks/distributed_particles.py [--counts 1e4 1e5 1e6]
        [--steps 10] [--coarse-graining centroid] [--fill 0.5]

The particles fill the lower half (``--fill``) of a 0.1 x 0.1 x 0.2 m box meshed with
tetrahedra of about 4 mm; each step moves them by a tenth of a cell. A rank "owns" the
particles in its slab of x, as LAMMPS' columns along gravity would give it; the mesh is
split by DOLFINx's graph partitioner, which knows nothing of the particles, so many lie in
another rank's cells, and one rank's cells may hold most of them (printed). Prints a
Markdown table (the median step of each count, the slowest rank's).
"""

import argparse
import statistics
import time

import dolfinx_solver  # noqa: F401  (the wheel's MPI first)
import numpy as np
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.fluid import NoSlip, ProjectionSolver

parser = argparse.ArgumentParser()
parser.add_argument("--counts", type=float, nargs="+", default=[1e4, 1e5, 1e6])
parser.add_argument("--steps", type=int, default=10)
parser.add_argument("--coarse-graining", default="centroid")
parser.add_argument("--h", type=float, default=4e-3)
parser.add_argument("--fill", type=float, default=0.5,
                    help="the fraction of the box's height the particles fill")
args = parser.parse_args()
comm = MPI.COMM_WORLD
LOWER, UPPER = np.zeros(3), np.array([0.1, 0.1, 0.2])
D = 1e-3
domain = meshing.box(comm, LOWER, UPPER, h=args.h)
cells = domain.mesh.topology.index_map(3).size_global


def particles(n: int, rng) -> np.ndarray:
    return LOWER + (UPPER - LOWER) * np.array([1, 1, args.fill]) * (
        0.02 + 0.96 * rng.random((n, 3)))


def run(n: int, kept: bool) -> tuple[float, float]:
    """The median seconds of a step's particle work (the slowest rank's), and the share of
    the particles the busiest rank's cells hold at the end."""
    fields = PhaseFields(domain.mesh, D, coarse_graining=args.coarse_graining,
                         distributed=kept, fraction_rate=False)
    solver = ProjectionSolver(domain, [NoSlip(b) for b in domain.boundary_names],
                              density=1000.0, viscosity=1e-3, dt=0.01, elements="P1/P1",
                              volume_averaging=fields.volume_averaging)
    fields.attach(solver)
    rng = np.random.default_rng(1)
    x = particles(n, rng)
    v = np.zeros_like(x)
    mine = (np.arange(n) if not kept else
            np.flatnonzero(np.floor(x[:, 0] / UPPER[0] * comm.size).astype(int) == comm.rank))
    volume, drag = np.full(n, np.pi * D**3 / 6), np.full(n, 1e-4)
    walls = []
    for _ in range(args.steps + 1):
        step = 0.1 * args.h * (rng.random((n, 3)) - 0.5)
        x = np.clip(x + step, LOWER + D, UPPER - D)
        comm.barrier()
        start = time.perf_counter()
        if not kept:  # what the gathering engine does after each advance
            here = np.flatnonzero(np.floor(x[:, 0] / UPPER[0] * comm.size) == comm.rank)
            full = np.concatenate(comm.allgather(np.hstack([x[here], v[here], v[here]])))
            assert len(full) == n
        fields.deposit(x[mine], volume[mine], drag[mine], v[mine])
        fields.fluid_at(x[mine])
        walls.append(comm.allreduce(time.perf_counter() - start, op=MPI.MAX))
    held = len(fields._route[1]) if kept else np.count_nonzero(fields.method.locate(x) >= 0)
    return statistics.median(walls[1:]), comm.allreduce(held, op=MPI.MAX) / n


rows = []
for count in args.counts:
    n = int(count)
    (gathered, share), (kept, _) = run(n, kept=False), run(n, kept=True)
    rows.append(f"| {n:,} | {gathered * 1e3:.1f} | {kept * 1e3:.1f} | "
                f"{gathered / kept:.2f} | {share:.0%} |")
if comm.rank == 0:
    print(f"{comm.size} rank(s), {cells:,} cells, {args.coarse_graining}, the lower "
          f"{args.fill:g} of the box filled, median of {args.steps} steps")
    print("| particles | every particle on every rank, ms/step | kept on their ranks, "
          "ms/step | ratio | the busiest rank's cells hold |")
    print("|---|---|---|---|---|")
    print("\n".join(rows))
