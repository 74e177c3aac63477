"""The DKT of ``fdcoupling verify dkt-2d`` on the mesh that follows the disks: what its kiss,
tumble and final positions depend on.

    python docs/benchmarks/dkt_study.py VARIANT [VARIANT ...]

Each VARIANT is ``NAME[+NAME...][@D_OVER_H]`` (names applied in turn, default d/h 8) and
runs to t = 3 s, by default with the ``[domain.adapt]`` defaults on a base of 4 h, as in
``verify dkt-2d-adaptive``, but re-made by bisection (``remesh = "bisect"``: the method the
study's tables in docs/verification.md were measured with, the default before "auto"):

- ``cfl``: the runner's CFL time step for that d/h (the resolution study's runs);
- ``dt``: the time step of d/h = 16's CFL step (0.0053 s) at any d/h, so that a resolution
  series at a fixed step separates the mesh from the time step;
- ``dt-half``: half the CFL step;
- ``no-lubrication``: the squeeze-film force below a cell off;
- ``restitution-0.1``, ``restitution-0.9``: the disks' restitution (default 0.5);
- ``young-1e4``, ``young-1e6``: the Hertz stiffness (default 1e5 in cgs units);
- ``repulsion-1h``, ``repulsion-2h``: Glowinski et al.'s short-range repulsion on top of the
  Hertz contact, range 1 or 2 cells, stiffness such that it equals the disk's buoyant
  weight when the gap has closed by half the range (against the walls eps / 2);
- ``repulsion-only-2h``: the same repulsion with the Hertz contact made a hundred times
  softer (the repulsion alone keeps the disks apart, as in the papers that use it);
- ``offset-F``: the upper disk released F diameters left of the lower one's axis (the
  case's 0.001 cm is F = 0.005): what seeds the tumble;
- ``static``: the static path-refined mesh of ``verify dkt-2d`` instead of the following one;
- ``gmsh``: the following mesh meshed anew by gmsh at each remesh (the default remesh);
- ``uhlmann``: the pair of Uhlmann (2005, J. Comput. Phys. 209:448, after Glowinski et
  al.): density ratio 1.5 in a channel 8 d wide (48 d long, twice his), released 4 d and
  6 d below the top, d / 250 either side of the axis, to t = 0.45 s (u_ref =
  sqrt(pi d (r - 1) g / 2) = 12.4 cm/s, Re = u_ref d / nu = 248 with this case's d, nu).

Prints one JSON line per run: the kiss and tumble times, both disks' positions at the end,
the closest approach, dofs, remeshes and core-seconds.
"""

import copy
import json
import math
import sys
import time

from fdcoupling._dolfinx import MPI
from fdcoupling.scene import Scene, Simulation
from fdcoupling.verify.dkt import D, adaptive_scene, analyse, dkt_scene, run_scene

T_END = 3.0
#: the CFL step the runner chooses at d/h = 16 on this case (docs/verification.md)
FINE_DT = 0.0053
#: Uhlmann's channel is 24 d long; in it the pair reaches the bottom as it tumbles, so
#: here it is twice that; the lower disk at the end has fallen 25-31 d (d/h 8-24)
UHLMANN_LENGTH, UHLMANN_T_END = 48, 0.45


def repulsion(doc: dict, cells: float, d_over_h: float) -> None:
    """Glowinski's repulsion F = (X_i - X_j) (R_i + R_j + rho - d_ij)^2 / eps, eps set so
    that F is the disk's buoyant weight (rho_p - rho) g pi r^2 (per unit length) at half
    the range closed (|X_i - X_j| ~ D there)."""
    weight = ((doc["particles"][0]["density"] - doc["fluid"]["density"])
              * abs(doc["gravity"][1]) * math.pi * (D / 2) ** 2)
    rho = cells * D / d_over_h
    eps = D * (rho / 2) ** 2 / weight
    doc["models"] = {**doc.get("models", {}), "repulsion": True}
    doc["interactions"] = {**doc.get("interactions", {}), "repulsion_range": rho,
                           "eps_particles": eps, "eps_walls": eps / 2}


def scene(variant: str, d_over_h: float) -> dict:
    """The scene of ``variant``: names joined by ``+`` apply in turn."""
    doc = adaptive_scene(d_over_h, T_END, None)  # the CFL step unless a variant sets one
    doc["domain"]["adapt"]["remesh"] = "bisect"
    for name in variant.split("+"):
        change(doc, name, d_over_h)
    return doc


def change(doc: dict, name: str, d_over_h: float) -> None:
    material = doc["materials"]["disk"]
    if name == "dt":
        doc["numerics"]["dt"] = FINE_DT
    elif name == "no-lubrication":
        doc["numerics"]["lubrication_range"] = 0.0
    elif name.startswith("restitution-"):
        material["restitution"] = float(name.removeprefix("restitution-"))
    elif name.startswith("young-"):
        material["young"] = float(name.removeprefix("young-"))
    elif name.startswith("repulsion-only-"):
        repulsion(doc, float(name.removeprefix("repulsion-only-").removesuffix("h")), d_over_h)
        material["young"] /= 100
    elif name.startswith("repulsion-"):
        repulsion(doc, float(name.removeprefix("repulsion-").removesuffix("h")), d_over_h)
    elif name == "uhlmann":  # Uhlmann 2005's pair: density ratio 1.5 in an 8 d channel
        width, length = 8 * D, UHLMANN_LENGTH * D
        doc["domain"].update(upper=[width, length])
        doc["particles"][0].update(density=1.5 * doc["fluid"]["density"], positions=[
            [width / 2 - D / 250, length - 4 * D], [width / 2 + D / 250, length - 6 * D]])
        doc["numerics"]["t_end"] = UHLMANN_T_END
    elif name == "static":
        doc["domain"] = dkt_scene(d_over_h)["domain"]
    elif name == "gmsh":
        doc["domain"]["adapt"]["remesh"] = "gmsh"
    elif name.startswith("offset-"):
        upper, lower = doc["particles"][0]["positions"]
        upper[0] = lower[0] - float(name.removeprefix("offset-")) * D
    elif name not in ("cfl", "dt-half"):
        raise SystemExit(f"dkt_study.py: unknown variant {name!r} (see the docstring)")


comm = MPI.COMM_WORLD
for arg in sys.argv[1:]:
    name, _, ratio = arg.partition("@")
    d_over_h = float(ratio or 8)
    doc = scene(name, d_over_h)
    if "dt-half" in name.split("+"):  # the CFL step is known only from a plan of the scene
        probe = Simulation(Scene.from_dict(copy.deepcopy(doc), "dkt-probe"), comm, quiet=True)
        doc["numerics"]["dt"] = probe.plan().steps.dt / 2
    start = time.perf_counter()
    track, summary, failure = run_scene(comm, doc, f"dkt-{name}")
    result = analyse(track)
    final = track[track[:, 0] == track[-1, 0]]
    if comm.rank == 0:
        print(json.dumps({
            "variant": name, "d_over_h": d_over_h, "dt": summary["dt"],
            "t_kiss": result["t_kiss"], "t_tumble": result["t_tumble"],
            "min_gap_over_d": result["min_gap_over_d"], "t_reached": float(track[-1, 0]),
            "final_xy": final[:, 2:4].tolist(), "dofs": summary["dofs"],
            "remeshes": summary["remeshes"], "core_s": summary["core_s"],
            "wall_s": time.perf_counter() - start, "failure": failure}), flush=True)
