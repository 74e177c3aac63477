# # Drafting, kissing and tumbling of two disks
#
# Two equal disks (d = 0.2 cm, 1.01 g/cm³) are released one above the other on the axis of
# a channel of water-like fluid (Glowinski et al. 2001). The upper one falls in the wake of
# the lower one, where the drag is smaller (*drafting*), catches it up (*kissing*: the DEM
# contact keeps them apart) and the pair turns over (*tumbling*). The scene is
# `demos/scenes/dkt_2d.toml`; this script runs it through the Python API, finds the kiss
# and tumble times in the track and plots both trajectories.
#
# `python demos/dkt_2d.py` (about 8 cells per diameter: a few minutes), or
# `mpiexec -n 2 python demos/dkt_2d.py --t-end 2`.

# +
import argparse
import tomllib
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.scene import Scene, Simulation
from fdcoupling.verify.dkt import analyse, plot_tracks

parser = argparse.ArgumentParser()
parser.add_argument("--t-end", type=float, default=None, help="default: the scene's")
parser.add_argument("--d-over-h", type=float, default=8.0, help="cells per diameter on the axis")
parser.add_argument("--out", type=Path, default=Path("results/dkt_2d"))
args = parser.parse_args()
comm = MPI.COMM_WORLD
path = Path(__file__).parent / "scenes" / "dkt_2d.toml"
document = tomllib.loads(path.read_text())
if args.t_end is not None:
    document["numerics"]["t_end"] = args.t_end
document["domain"]["refine_path"]["h"] = 0.2 / args.d_over_h
# -

# Run the scene (fields, particles, tracks.csv and plots go to the output folder).

# +
summary = Simulation(Scene.from_dict(document, str(path), path.parent), comm,
                     out=args.out).run()
# -

# The kiss is the first time the gap falls below 5 % of the diameter, the tumble the first
# time the disk that started above is below the other.

# +
if comm.rank == 0:
    track = np.loadtxt(args.out / "tracks.csv", delimiter=",", skiprows=1, ndmin=2)
    result = analyse(track)
    plot_tracks(args.out, track, result)
    print(f"drafting: {result['drafting']}, kiss at t = {result['t_kiss']}, tumble at "
          f"t = {result['t_tumble']} (smallest gap {result['min_gap_over_d']:.3f} d); "
          f"{summary['dofs']} dofs, {summary['wall_s']:.0f} s")
    print(f"output: {args.out}/ (velocity.bp, particles.pvd, tracks.csv, dkt_2d_trajectories.png)")
# -
