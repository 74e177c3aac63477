# # Scenes from Python: `Scene` and `Simulation`
#
# Everything `fdcoupling run` does is a short script away. A scene is a TOML file (the
# schema is in the docs, "Scenes"); `Scene.from_toml` reads and validates it, and
# `Simulation(scene).plan()` shows what will be built and with which time steps, before
# anything runs. Here the 2D settling-disk scene is loaded, changed in Python (a coarser
# mesh and a shorter run) and run; the summary is the dictionary `summary.json` holds.
#
# `python demos/scene_api.py`, or `mpiexec -n 2 python demos/scene_api.py`.

# +
import argparse
import tomllib
from pathlib import Path

from mpi4py import MPI

from fdcoupling.scene import Scene, Simulation

parser = argparse.ArgumentParser()
parser.add_argument("--t-end", type=float, default=0.5)
parser.add_argument("--out", type=Path, default=Path("results/scene_api"))
args = parser.parse_args()
path = Path(__file__).parent / "scenes" / "sedimenting_disk_2d.toml"
# -

# A scene is also a dictionary with the layout of the file: change it, then validate it
# again with `Scene.from_dict` (errors name the key, as for a file).

# +
document = tomllib.loads(path.read_text())
document["numerics"]["t_end"] = args.t_end
document["domain"]["refine_path"]["h"] = 0.125  # 8 cells per diameter on the path
scene = Scene.from_dict(document, source=str(path), base=path.parent)
simulation = Simulation(scene, MPI.COMM_WORLD, out=args.out)
plan = simulation.plan()  # validates against the mesh; builds no solver yet
if MPI.COMM_WORLD.rank == 0:
    print(f"{plan.dofs} dofs, dt = {plan.steps.dt:.3g} s ({plan.steps.source}), "
          f"{plan.steps.substeps} DEM sub-step(s) per step")
# -

# Run it: progress on the terminal, fields and particles for ParaView, the track CSV,
# plots and `summary.json` in the output folder.

# +
summary = simulation.run()
if MPI.COMM_WORLD.rank == 0:
    print(f"{summary['status']} in {summary['wall_s']:.1f} s: the disk is at "
          f"{summary['results']['final_position'][0][:2]}, moving at "
          f"{summary['results']['final_velocity'][0][:2]}; time shares {summary['time_shares']}")
# -
