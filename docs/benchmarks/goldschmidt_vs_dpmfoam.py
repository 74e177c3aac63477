"""OpenFOAM's DPMFoam tutorial bed (lagrangian/DPMFoam/Goldschmidt, 24 750 glass beads in
air) against ``fdcoupling bench goldschmidt`` on the same scene: core-seconds per simulated
second over the same window from the same start, one core each, one after the other. The
start is the tutorial's lattice at rest (``--start lattice``: no bead touches another in
the first 0.01 s) or that lattice packed by fdcoupling's DEM alone (``--start packed``:
the beads in contact from the first step; DPMFoam is given the packed positions as its
``kinematicCloudPositions``).

DPMFoam (Debian package `openfoam` + `openfoam-examples`, v1912) runs the tutorial as it
ships (dt = 2e-5 s) to ``--window`` seconds; its cost is the ExecutionTime between its
first and last step (its set-up, the injection of the beads, excluded) over the simulated
time between them. fdcoupling runs the full level for the same window in a fresh process
(its set-up excluded the same way). Prints a markdown table.

    .venv/bin/python docs/benchmarks/goldschmidt_vs_dpmfoam.py --window 0.01 --start packed
"""

import argparse
import csv
import gzip
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TUTORIAL = Path("/usr/share/doc/openfoam-examples/examples/lagrangian/DPMFoam/Goldschmidt")
ENV = {"FOAM_ETC": "/usr/share/openfoam/etc", "WM_PROJECT_DIR": "/usr/share/openfoam"}
DT = 2e-5


def dpmfoam(window: float, positions: Path | None = None) -> dict:
    """DPMFoam's cost over ``window`` from the tutorial's lattice, or from the beds'
    ``positions`` (a CSV x,y,z) if given."""
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "Goldschmidt"
        shutil.copytree(TUTORIAL, case)
        shipped = case / "constant/kinematicCloudPositions.gz"
        target = case / "constant/kinematicCloudPositions"
        if shipped.exists():
            target.write_bytes(gzip.decompress(shipped.read_bytes()))
            shipped.unlink()
        if positions is not None:  # the same header, the list replaced
            header = target.read_text().split("\n(\n")[0]
            with positions.open() as f:
                rows = [f"({r['x']} {r['y']} {r['z']})" for r in csv.DictReader(f)]
            target.write_text(header + "\n(\n" + "\n".join(rows) + "\n)\n")
        control = case / "system/controlDict"
        control.write_text(re.sub(r"endTime\s+[^;]+;", f"endTime {window};",
                                  control.read_text()))
        env = {**os.environ, **ENV}
        subprocess.run(["blockMesh"], cwd=case, env=env, check=True, capture_output=True)
        start = time.perf_counter()
        run = subprocess.run(["DPMFoam"], cwd=case, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if run.returncode:
            raise RuntimeError(run.stdout[-3000:] + run.stderr[-2000:])
        times = [float(t) for t in re.findall(r"ExecutionTime = ([0-9.e+-]+) s", run.stdout)]
        parcels = int(re.findall(r"Current number of parcels\s+=\s+(\d+)", run.stdout)[-1])
    steps = len(times)
    per_step = (times[-1] - times[0]) / (steps - 1)
    return {"steps": steps, "parcels": parcels, "wall_s": wall, "setup_s": times[0] - per_step,
            "s_per_step": per_step, "core_s_per_simulated_s": per_step / DT}


def fdcoupling(window: float, start: str, out: Path) -> dict:
    run = subprocess.run([sys.executable, "-m", "fdcoupling.cli", "bench", "goldschmidt",
                          "--level", "full", "--duration", str(window), "--start", start,
                          "--out", str(out), "--json"],
                         capture_output=True, text=True, check=True)
    record = json.loads(run.stdout.strip().splitlines()[-1])
    return {name: metric["value"] for name, metric in record["metrics"].items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--window", type=float, default=0.01, help="simulated seconds")
    parser.add_argument("--start", choices=("lattice", "packed"), default="lattice",
                        help="the bed both start on")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as out:
        ours = fdcoupling(args.window, args.start, Path(out))
        packed = Path(out) / "goldschmidt_start.csv" if args.start == "packed" else None
        foam = dpmfoam(args.window, packed)
    ratio = foam["core_s_per_simulated_s"] / ours["core_s_per_simulated_s"]
    print(f"| code | core-s per simulated s (0 to {args.window:g} s, {args.start} start) "
          "| notes |")
    print("|---|---|---|")
    print(f"| DPMFoam (v1912) | {foam['core_s_per_simulated_s']:.0f} | {foam['steps']} steps "
          f"of 2e-5 s, {foam['s_per_step']:.3f} s each, set-up {foam['setup_s']:.1f} s, "
          f"{foam['parcels']} parcels at the end |")
    print(f"| fdcoupling | {ours['core_s_per_simulated_s']:.0f} | DEM "
          f"{ours['share_dem']:.0%}, fluid {ours['share_fluid']:.0%}, coarse graining "
          f"{ours['share_forcing']:.0%}; {ours['particle_steps_per_s'] / 1e6:.2f} M "
          "particle-steps/s |")
    print(f"\nDPMFoam / fdcoupling: {ratio:.1f}")


if __name__ == "__main__":
    main()
