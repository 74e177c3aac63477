"""Run the dem-settle scene in LIGGGHTS 3.8 (Debian package `liggghts`) for
docs/performance.md.

Same initial positions and box as `fdcoupling bench dem-settle`
(fdcoupling.verify.dem_settle.settle_scene), written as a LIGGGHTS data file; prints the
wall time, particle-steps per second and the final mean height. LIGGGHTS is a reference to
measure against, never a dependency.

    .venv/bin/python docs/benchmarks/liggghts_dem_settle.py [--steps 20000] [--n 5000]
"""

import argparse
import re
import subprocess
import tempfile
import time
from pathlib import Path

from fdcoupling.dem.packing import random_in_box
from fdcoupling.verify.dem_settle import DENSITY, MATERIAL, RADIUS, box

SCRIPT = """
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data data.lmp
neighbor {skin} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {young}
fix m2 all property/global poissonsRatio peratomtype {poisson}
fix m3 all property/global coefficientRestitution peratomtypepair 1 {e}
fix m4 all property/global coefficientFriction peratomtypepair 1 {mu}
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-5
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix w1 all wall/gran model hertz tangential history primitive type 1 xplane {x0}
fix w2 all wall/gran model hertz tangential history primitive type 1 xplane {x1}
fix w3 all wall/gran model hertz tangential history primitive type 1 yplane {y0}
fix w4 all wall/gran model hertz tangential history primitive type 1 yplane {y1}
fix w5 all wall/gran model hertz tangential history primitive type 1 zplane {z0}
fix w6 all wall/gran model hertz tangential history primitive type 1 zplane {z1}
fix integr all nve/sphere
compute zc all property/atom z
compute zm all reduce ave c_zc
thermo_style custom step atoms c_zm
thermo {thermo}
run {steps}
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--n", type=int, default=5000)
    args = ap.parse_args()
    lower, upper = box(args.n)  # more than 5000 widen the box, as the bench does
    x = random_in_box(args.n, RADIUS, lower, upper, seed=1)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        lines = ["LIGGGHTS data file (fdcoupling dem-settle)", "", f"{args.n} atoms",
                 "1 atom types", "",
                 f"{lower[0]} {upper[0]} xlo xhi", f"{lower[1]} {upper[1]} ylo yhi",
                 f"{lower[2]} {upper[2]} zlo zhi", "", "Atoms", ""]
        lines += [f"{i + 1} 1 {2 * RADIUS} {DENSITY} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}"
                  for i, p in enumerate(x)]
        (tmp / "data.lmp").write_text("\n".join(lines) + "\n")
        (tmp / "in.settle").write_text(SCRIPT.format(
            skin=1e-3, young=MATERIAL.young, poisson=MATERIAL.poisson, e=MATERIAL.restitution,
            mu=MATERIAL.friction, x0=lower[0], x1=upper[0], y0=lower[1], y1=upper[1],
            z0=lower[2], z1=upper[2], steps=args.steps, thermo=args.steps // 10))
        start = time.perf_counter()
        run = subprocess.run(["liggghts", "-in", "in.settle"], cwd=tmp, capture_output=True,
                             text=True, check=True)
        wall = time.perf_counter() - start
    loop = re.search(r"Loop time of ([0-9.eE+-]+)", run.stdout)
    rows = re.findall(rf"^\s*{args.steps}\s+{args.n}\s+([0-9.eE+-]+)", run.stdout, re.M)
    loop_s = float(loop.group(1))
    print(f"LIGGGHTS: {args.n} particles, {args.steps} steps: loop {loop_s:.2f} s "
          f"(process {wall:.2f} s), {args.n * args.steps / loop_s / 1e6:.2f} M particle-steps/s, "
          f"final mean height {float(rows[-1]):.5f} m")


if __name__ == "__main__":
    main()
