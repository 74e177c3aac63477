"""The dem-settle scene on both DEM engines and on LIGGGHTS, interleaved, for
docs/performance.md ("DEM engines").

Rounds of: the built-in engine on 1 and 2 threads, LAMMPS on 1 and 2 ranks, LIGGGHTS on one
core (Debian ``liggghts``, skipped when absent). Prints particle-steps per second and the
final mean height of each run, and the medians.

    .venv/bin/python docs/benchmarks/dem_engines.py [--rounds 3] [--particles 5000]
                                                    [--level full]
"""

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
from pathlib import Path

BIN = Path(sys.executable).parent


def _fdcoupling(args, ranks: int, extra: list[str]) -> tuple[float, float]:
    cmd = [str(BIN / "fdcoupling"), "bench", "dem-settle", "--level", args.level,
           "--particles", str(args.particles), "--json", *extra]
    if ranks > 1:
        cmd = [str(BIN / "mpiexec"), "-n", str(ranks), *cmd]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    metrics = json.loads(out.strip().splitlines()[-1])["metrics"]
    return metrics["particle_steps_per_s"]["value"], metrics["mean_height"]["value"]


def _liggghts(args) -> tuple[float, float]:
    steps = 20000 if args.level == "full" else 2000
    out = subprocess.run([sys.executable, str(Path(__file__).with_name(
        "liggghts_dem_settle.py")), "--n", str(args.particles), "--steps", str(steps)],
        capture_output=True, text=True, check=True).stdout
    rate, height = re.search(r"([0-9.]+) M particle-steps/s, final mean height ([0-9.]+)",
                             out).groups()
    return float(rate) * 1e6, float(height)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--particles", type=int, default=5000)
    ap.add_argument("--level", default="full", choices=("quick", "full"))
    args = ap.parse_args()
    runs = {
        "built-in, 1 thread": lambda: _fdcoupling(args, 1, ["--threads", "1"]),
        "built-in, 2 threads": lambda: _fdcoupling(args, 1, ["--threads", "2"]),
        "LAMMPS, 1 rank": lambda: _fdcoupling(args, 1, ["--engine", "lammps"]),
        "LAMMPS, 2 ranks": lambda: _fdcoupling(args, 2, ["--engine", "lammps"]),
    }
    if shutil.which("liggghts"):
        runs["LIGGGHTS 3.8, 1 core"] = lambda: _liggghts(args)
    results = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, run in runs.items():
            results[name].append(run())
            rate, height = results[name][-1]
            print(f"{name}: {rate / 1e6:.2f} M particle-steps/s, mean height {height:.5f} m",
                  flush=True)
    print("\n| engine | particle-steps per second (runs) | median | mean height at end |")
    print("|---|---|---|---|")
    for name, rows in results.items():
        rates = ", ".join(f"{r / 1e6:.2f}" for r, _ in rows)
        print(f"| {name} | {rates} M | **{statistics.median(r for r, _ in rows) / 1e6:.2f} M** "
              f"| {rows[-1][1]:.5f} m |")


if __name__ == "__main__":
    main()
