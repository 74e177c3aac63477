"""Lid-driven cavity, Re = 1000: whole-process wall time to max error <= 0.02 (lid speed)
against Ghia et al. (1982) at their interior points, fdcoupling vs OpenFOAM's icoFoam.

icoFoam (Debian package `openfoam`, tutorial icoFoam/cavity adapted: unit square, nu = 1e-3,
N x N cells, Courant number 0.5) writes every 2 time units up to t = 60; its error is read at
each written time, and its wall time is prorated to the first time that reaches the target
(to its advantage). fdcoupling runs `solve_cavity(..., target_error=0.02)` in a fresh
process, imports and form compilation (cached) included. Prints a markdown table.

    .venv/bin/python docs/benchmarks/cavity_vs_icofoam.py
"""

import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from fdcoupling.verify.cavity import ghia

TUTORIAL = Path("/usr/share/doc/openfoam-examples/examples/incompressible/icoFoam/cavity/cavity")
ENV = {"FOAM_ETC": "/usr/share/openfoam/etc", "WM_PROJECT_DIR": "/usr/share/openfoam"}
T_END, WRITE = 60.0, 2.0


def _peak_and_wall(cmd, cwd=None):
    start = time.perf_counter()
    run = subprocess.run(["/usr/bin/time", "-v", *cmd], cwd=cwd, capture_output=True,
                         text=True, env={**__import__("os").environ, **ENV})
    wall = time.perf_counter() - start
    if run.returncode:
        raise RuntimeError(run.stderr[-2000:])
    peak = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", run.stderr).group(1))
    return wall, peak / 1024, run.stdout


def _errors_from_field(case: Path, time_dir: str, n: int) -> float:
    text = (case / time_dir / "U").read_text()
    body = text.split("internalField", 1)[1]
    count = int(re.search(r"\n(\d+)\n\(", body).group(1))
    vals = np.array(re.findall(r"\(([-0-9.eE+]+) ([-0-9.eE+]+) [-0-9.eE+]+\)", body)[:count],
                    dtype=float)
    u = vals[:, 0].reshape(n, n)  # [j, i]: blockMesh orders x fastest
    v = vals[:, 1].reshape(n, n)
    c = (np.arange(n) + 0.5) / n
    grid = np.concatenate([[0.0], c, [1.0]])
    def pad(f, lid):
        g = np.zeros((n + 2, n + 2))
        g[1:-1, 1:-1] = f
        g[-1, :] = lid  # y = 1
        return g
    U = RegularGridInterpolator((grid, grid), pad(u, 1.0))
    V = RegularGridInterpolator((grid, grid), pad(v, 0.0))
    (yu, uref), (xv, vref) = ghia(1000)
    eu = np.abs(U(np.column_stack([yu, np.full_like(yu, 0.5)])) - uref).max()
    ev = np.abs(V(np.column_stack([np.full_like(xv, 0.5), xv])) - vref).max()
    return max(eu, ev)


def icofoam(n: int):
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "cavity"
        shutil.copytree(TUTORIAL, case)
        bm = (case / "system/blockMeshDict").read_text()
        bm = bm.replace("scale   0.1;", "scale   1;").replace("(20 20 1)", f"({n} {n} 1)")
        (case / "system/blockMeshDict").write_text(bm)
        (case / "constant/transportProperties").write_text(
            (case / "constant/transportProperties").read_text().replace("0.01", "0.001"))
        cd = (case / "system/controlDict").read_text()
        dt = 0.5 / n
        cd = re.sub(r"endTime\s+[^;]+;", f"endTime {T_END};", cd)
        cd = re.sub(r"deltaT\s+[^;]+;", f"deltaT {dt};", cd)
        cd = cd.replace("writeControl    timeStep;", "writeControl    adjustableRunTime;")
        cd = re.sub(r"writeInterval\s+[^;]+;", f"writeInterval {WRITE};", cd)
        (case / "system/controlDict").write_text(cd)
        w_mesh, _, _ = _peak_and_wall(["blockMesh"], cwd=case)
        wall, peak, _ = _peak_and_wall(["icoFoam"], cwd=case)
        times = sorted((d.name for d in case.iterdir() if re.fullmatch(r"[0-9.]+", d.name)
                        and float(d.name) > 0), key=float)
        errs = [(float(t), _errors_from_field(case, t, n)) for t in times]
    hit = next((t for t, e in errs if e <= 0.02), None)
    total = w_mesh + wall
    to_target = None if hit is None else w_mesh + wall * hit / T_END
    return {"n": n, "final_error": errs[-1][1], "t_hit": hit, "wall_total": total,
            "wall_to_target": to_target, "peak_mb": peak}


FDC = """
import time, sys
t0 = time.perf_counter()
from mpi4py import MPI
from fdcoupling.verify.cavity import solve_cavity
s, eu, ev = solve_cavity(MPI.COMM_WORLD, 1000, {n}, target_error=0.02, steady_tol=1e-4)
print(s.num_dofs, s.t, max(eu, ev))
"""


def fdcoupling(n: int):
    wall, peak, out = _peak_and_wall([sys.executable, "-c", FDC.format(n=n)])
    dofs, t, err = out.split()
    return {"n": n, "dofs": int(dofs), "t_hit": float(t), "error": float(err),
            "wall_to_target": wall, "peak_mb": peak}


def main():
    print("| code | mesh | dofs | max error at stop | t reached | whole-process wall s | peak MB |")
    print("|---|---|---|---|---|---|---|")
    for n in (16, 24, 32):
        r = fdcoupling(n)
        print(f"| fdcoupling P2/P1 | {n} x {n} | {r['dofs']} | {r['error']:.4f} | "
              f"{r['t_hit']:.0f} | {r['wall_to_target']:.1f} | {r['peak_mb']:.0f} |", flush=True)
    for n in (64, 96, 128):
        r = icofoam(n)
        wt = "not reached" if r["wall_to_target"] is None else f"{r['wall_to_target']:.1f}"
        th = "-" if r["t_hit"] is None else f"{r['t_hit']:.0f}"
        print(f"| icoFoam | {n} x {n} | {3 * n * n} | {r['final_error']:.4f} (t = {T_END:.0f}) | "
              f"{th} | {wt} (run to t = {T_END:.0f}: {r['wall_total']:.1f}) | "
              f"{r['peak_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
