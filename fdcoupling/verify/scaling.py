# SPDX-License-Identifier: MIT
"""Parallel speed-up of the resolved coupling (``fdcoupling bench scaling``).

The 3D settling sphere of ten Cate et al. (2002, case E1) at d/h = 8 runs a few coupled
steps on 1, 2, 4, ... ranks (as many as the machine has cores), each rank count launched
with ``mpiexec`` from one process: the wall time per step (the median of the timed steps,
after two that compile and warm up), the speed-up and parallel efficiency against one
rank, the Krylov iterations per step of each solve against the dofs (the pressure
solve's must stay flat as the mesh is split), the peak memory per rank, and the share of
the step the particle work takes (the DEM and the forcing's locating, replicated or
local). JSON metrics: ``wall_per_step_N_ranks``, ``speedup_N_ranks``,
``efficiency_N_ranks``, ``pressure_iterations_N_ranks``, ``particle_share_N_ranks``
(forcing and DEM, of the step); the notes keep every round's wall time and speed-up.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.errors import InputError
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["bench_scaling", "measure"]

#: level -> (d/h, steps timed, rounds); two more steps run first (compilation, first
#: solves). The rounds alternate the rank counts (1, 2, 1, 2, ...): a VM whose speed drifts
#: by tens of per cent within minutes then slows both alike, and the median is taken.
_LEVELS = {"quick": (5.0, 3, 1), "full": (8.0, 10, 3)}
WARM_UP = 2
#: the coupling step of the measurement: the step of the tables in docs/performance.md (the
#: ten Cate full level's is smaller now), kept so that they compare
DT = 0.005


def measure(comm: MPI.Comm, d_over_h: float, steps: int) -> dict:
    """Run the settling sphere for ``WARM_UP + steps`` steps on ``comm``; the per-step
    wall times (slowest rank), iterations, memory and shares of the timed steps."""
    from fdcoupling.verify.ten_cate import settling_sphere

    stamps = []

    def tick(sim):
        comm.barrier()
        stamps.append(time.perf_counter())
        if len(stamps) == WARM_UP:
            sim.solver.iterations = dict.fromkeys(sim.solver.iterations, 0)
            sim.times.dem = sim.times.fluid = sim.times.forcing = 0.0

    comm.barrier()
    stamps.append(time.perf_counter())
    _, _, sim = settling_sphere(comm, "E1", d_over_h=d_over_h, dt=DT,
                                t_end=(WARM_UP + steps) * DT, progress=tick)
    walls = np.diff(stamps)[WARM_UP:]
    from fdcoupling.scene.sizes import peak_memory_mb

    peak_mb = peak_memory_mb(comm)
    times = sim.times
    total = times.dem + times.fluid + times.forcing
    return {"ranks": comm.size, "dofs": sim.solver.num_dofs, "steps": len(walls),
            "wall_per_step_s": float(np.median(walls)),
            "iterations_per_step": {k: v / len(walls) for k, v in sim.solver.iterations.items()},
            "peak_memory_mb_per_rank": peak_mb,
            "shares": {"fluid": times.fluid / total, "forcing": times.forcing / total,
                       "dem": times.dem / total}}


def _rank_counts() -> list[int]:
    return [n for n in (1, 2, 4, 8, 16) if n <= (os.cpu_count() or 1)]


def bench_scaling(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Wall time per step, speed-up and efficiency on 1, 2, ... ranks (one process here;
    it launches ``mpiexec -n N`` for each rank count)."""
    if comm.size > 1:
        raise InputError("bench scaling launches mpiexec itself: run it on one process")
    d_over_h, steps, rounds = _LEVELS[level]
    mpiexec = Path(sys.executable).with_name("mpiexec")
    runs: dict[int, list[dict]] = {n: [] for n in _rank_counts()}
    for _ in range(rounds):
        for n, done in runs.items():
            cmd = [str(mpiexec), "-n", str(n), sys.executable, "-m", __name__, str(d_over_h),
                   str(steps)]
            run = subprocess.run(cmd, capture_output=True, text=True,
                                 env={**os.environ, "OMP_NUM_THREADS": "1"})
            if run.returncode != 0:
                raise InputError(f"bench scaling: the run on {n} rank(s) failed: "
                                 f"{run.stderr[-1500:]}")
            done.append(json.loads(run.stdout.strip().splitlines()[-1]))
    rows = []
    for done in runs.values():  # the round with the median wall time stands for the count
        order = np.argsort([r["wall_per_step_s"] for r in done])
        row = done[order[len(done) // 2]]
        row["wall_per_step_rounds_s"] = [r["wall_per_step_s"] for r in done]
        rows.append(row)
    serial = rows[0]["wall_per_step_s"]
    metrics = {"d_over_h": Metric(d_over_h, mode="info"),
               "dofs": Metric(rows[0]["dofs"], mode="info")}
    for row in rows:
        n = row["ranks"]
        speedup = serial / row["wall_per_step_s"]
        row.update(speedup=speedup, efficiency=speedup / n,
                   speedup_rounds=[a / b for a, b in zip(rows[0]["wall_per_step_rounds_s"],
                                                         row["wall_per_step_rounds_s"],
                                                         strict=True)])
        metrics[f"wall_per_step_{n}_ranks"] = Metric(row["wall_per_step_s"], mode="info",
                                                     unit="s")
        metrics[f"pressure_iterations_{n}_ranks"] = Metric(
            row["iterations_per_step"]["pressure"], mode="info")
        metrics[f"peak_memory_mb_{n}_ranks"] = Metric(row["peak_memory_mb_per_rank"],
                                                      mode="info", unit="MB")
        metrics[f"particle_share_{n}_ranks"] = Metric(
            row["shares"]["forcing"] + row["shares"]["dem"], mode="info")
        if n > 1:
            metrics[f"speedup_{n}_ranks"] = Metric(speedup, mode="info")
            metrics[f"efficiency_{n}_ranks"] = Metric(speedup / n, mode="info")
    return CaseResult(metrics, rows[0]["dofs"], {"rows": rows})


if __name__ == "__main__":  # one rank count, launched by bench_scaling
    world = MPI.COMM_WORLD
    result = measure(world, float(sys.argv[1]), int(sys.argv[2]))
    if world.rank == 0:
        print(json.dumps(result), flush=True)
