"""What "model only what the scene needs" saves: the settling-sphere scene with and
without free flight (one DEM step per fluid step while the sphere is out of reach of the
walls), and the DEM-only packing scene (no fluid mesh), timed through the runner.

    python docs/benchmarks/scene_savings.py [--t-end 0.3] [--repeat 3]

Prints a Markdown table (medians of --repeat runs) for docs/performance.md.
"""

import argparse
import statistics
import tomllib
from pathlib import Path

from fdcoupling.scene import Scene, Simulation

root = Path(__file__).parents[2] / "demos" / "scenes"
parser = argparse.ArgumentParser()
parser.add_argument("--t-end", type=float, default=0.3)
parser.add_argument("--repeat", type=int, default=3)
args = parser.parse_args()


def run(name: str, young: float | None = None, **numerics) -> dict:
    path = root / f"{name}.toml"
    doc = tomllib.loads(path.read_text())
    doc["numerics"].update(t_end=args.t_end, **numerics)
    if young is not None:
        for material in doc["materials"].values():
            material["young"] = young
    doc["output"] = {"fields_every": 0.0, "particles_every": 0.0, "checkpoint_every": 0.0,
                     "plots": False}
    sim = Simulation(Scene.from_dict(doc, str(path), path.parent), out="/tmp/scene_savings",
                     quiet=True)
    summary = sim.run()
    shares = summary.get("time_shares", {})
    return {"wall": summary["wall_s"], "dem_share": shares.get("dem", 1.0),
            "dem_steps": summary["dem"]["steps"], "final": summary["results"]["final_position"][0]}


print("| scene | Young (Pa) | free flight | DEM steps | wall (s) | DEM share | final z (m) |")
print("|---|---|---|---|---|---|---|")
for young in (None, 6e10):
    for flight in (True, False):
        runs = [run("sedimenting_sphere", young, free_flight=flight)
                for _ in range(args.repeat)]
        wall = statistics.median(r["wall"] for r in runs)
        r = runs[0]
        print(f"| sedimenting_sphere, t = {args.t_end} s | {young or 1e7:g} | "
              f"{'on' if flight else 'off'} | {r['dem_steps']} | {wall:.2f} | "
              f"{r['dem_share']:.2%} | {r['final'][2]:.12f} |", flush=True)
