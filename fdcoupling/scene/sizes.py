# SPDX-License-Identifier: MIT
"""How big a scene is, estimated before anything is allocated, and the limits it must fit.

A scene's cells (from the domain's volume, its size ``h`` and the refinement balls and
paths), particles (lattices, random fills, pours) and fluid and DEM steps (from ``t_end``
and the steps chosen) are compared with a sane maximum each (the ``[limits]`` section of a
scene raises them) and the memory they need with the memory of the machines the ranks run
on. Over a limit, the scene is refused with the estimate and what to change, so that no
meshing, packing or time loop starts that cannot finish.
"""

from __future__ import annotations

import math
import os
import resource
import socket

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["JAMMING", "LIMITS", "check_particles", "check_sizes", "check_steps",
           "count_particles", "estimate_cells", "machine_memory", "peak_memory_mb"]

#: the default limits (scene section ``[limits]``): beyond them a run takes more than days
#: on a workstation or is a typing error (h = 1e-5 for 1e-3)
LIMITS = {"cells": 5e7, "particles": 5e7, "fluid_steps": 1e7, "dem_steps": 1e9,
          "memory": 0.8}

#: peak memory measured on 2026-12-16 (docs/scenes.md, "Bad input and size limits"): a
#: process's base (250-300 MB), per cell of a P2/P1 fluid mesh (11 kB in 2D, 15 kB in 3D
#: on boxes), per particle of the DEM (4 kB on a lattice without contacts; the DEM is
#: replicated on every rank)
BASE_BYTES = 300e6
BYTES_PER_CELL = {2: 12e3, 3: 16e3}
BYTES_PER_PARTICLE = 5e3



def _fail(scene, key: str, message: str):
    raise InputError(f"{scene.source}: key {key!r}: {message}")


def _refinements(domain: dict):
    """The scene's refinement balls and path tube as :mod:`fdcoupling.meshing` sees them."""
    from fdcoupling.meshing import Refinement

    balls = [Refinement(r["center"], r["radius"], r["h"], r["transition"] or 0.0)
             for r in domain["refine"]]
    tubes = []
    rp = domain["refine_path"]
    if rp is not None:
        ring = Refinement(rp["start"], rp["radius"], rp["h"], rp["transition"] or rp["radius"])
        with np.errstate(all="ignore"):
            length = float(np.linalg.norm(np.subtract(rp["end"], rp["start"])))
        tubes.append((ring, length))
        balls += [ring, ring._replace(center=rp["end"])]  # its two rounded ends
    return balls, tubes


#: cells of a bisected ball per cell of a gmsh ball of the same size (refine_locally's mean
#: edges against gmsh's h, a base of 8 h: measured 1.13 for triangles, 2.9 for tetrahedra)
BISECTED_CELLS = {2: 1.2, 3: 3.0}


def _followed_cells(scene, dim: int, h: float) -> float:
    """The cells domain.adapt adds: a refined ball around every particle (overlaps counted
    twice: an upper estimate), bisected or meshed by gmsh; in the hybrid modes not around
    those small enough for the base cells h to take unresolved."""
    from fdcoupling.coupling.base import MAX_DIAMETER_PER_CELL
    from fdcoupling.meshing import Refinement
    from fdcoupling.meshing import estimate_cells as cells_of

    a = scene.data["domain"]["adapt"]
    if a is None:
        return 0.0
    hybrid = scene.data["coupling"]["mode"] in ("hybrid", "auto")
    per_gmsh_cell = BISECTED_CELLS[dim] if scene.remesh == "bisect" else 1.0
    total = 0.0
    with np.errstate(all="ignore"):
        for group in scene.data["particles"]:
            d = 2 * np.float64(group["radius"])
            if hybrid and d <= MAX_DIAMETER_PER_CELL * h:
                continue
            ball = Refinement((0.0,) * dim, d / 2 + a["shell"] * d, d / a["cells_per_diameter"],
                              a["transition"] * d)
            count = _group_count(group)
            total += count * per_gmsh_cell * cells_of(dim, 0.0, h, balls=[ball])
    return total


def estimate_cells(scene) -> tuple[float, int] | None:
    """(cells, dimension) of the scene's mesh before meshing; None for a mesh file (its
    size is the file's)."""
    from fdcoupling.meshing import estimate_cells as cells_of

    d = scene.data["domain"]
    builder = d["builder"]
    if builder == "file":
        return None
    balls, tubes = _refinements(d)
    with np.errstate(all="ignore"):  # an absurd size gives an infinite estimate
        if builder == "box":
            dim = len(d["lower"])
            volume = np.prod(np.subtract(d["upper"], d["lower"]))
            cells = cells_of(dim, volume, d["h"], n=d["n"], balls=balls, tubes=tubes)
            h = d["h"] if d["h"] is not None else float(np.min(
                np.subtract(d["upper"], d["lower"]) / np.asarray(d["n"], float)))
            return cells + _followed_cells(scene, dim, h), dim
        radius = np.float64(d["radius"]) if d["radius"] is not None else None
        if builder == "disk":
            return (cells_of(2, np.pi * radius**2, d["h"], balls=balls, tubes=tubes)
                    + _followed_cells(scene, 2, d["h"])), 2
        if builder == "tube":
            volume = np.pi * radius**2 * d["length"]
            return (cells_of(3, volume, d["h"], balls=balls, tubes=tubes)
                    + _followed_cells(scene, 3, d["h"])), 3
    return _dfg_cells(builder, d["h"], d["h_cylinder"])


def _dfg_cells(builder: str, h: float | None, h_cylinder: float | None) -> tuple[float, int]:
    """The DFG channel's cells: its builder's geometry and sizes, a fine ring of four
    radii around the cylinder."""
    import inspect

    from fdcoupling import meshing

    dim = 2 if builder == "dfg_channel_2d" else 3
    given = inspect.signature(getattr(meshing, builder)).parameters
    length, height, radius, center = (given[k].default
                                      for k in ("length", "height", "radius", "center"))
    h = h if h is not None else given["h"].default
    fine = h_cylinder if h_cylinder is not None else h / meshing.DFG_CYLINDER_REFINEMENT[dim]
    ring = meshing.Refinement(center, radius, fine, 4 * radius)
    area = length * height - math.pi * radius**2
    if dim == 2:
        return meshing.estimate_cells(2, area, h, balls=[ring]), 2
    return meshing.estimate_cells(3, area * height, h, tubes=[(ring, height)]), 3


def machine_memory() -> float:
    """Bytes of memory this process may use: the machine's, or its container's limit."""
    total = float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            limit = f.read().strip()
        if limit != "max":
            total = min(total, float(limit))
    except (OSError, ValueError):
        pass
    return total


def peak_memory_mb(comm) -> float:
    """The largest peak resident size among the ranks of ``comm``, in MB: what a run
    needed of a machine per rank (Linux reports it in kB)."""
    return max(comm.allgather(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0))


def _check_memory(scene, comm, cells: float, dim: int | None, particles: float) -> None:
    """Each machine's ranks together within ``limits.memory`` of its memory."""
    hosts = comm.allgather((socket.gethostname(), machine_memory()))
    names = [h for h, _ in hosts]
    fraction = scene.data["limits"]["memory"]
    for host, memory in dict(hosts).items():
        ranks = names.count(host)
        need = ranks * (BASE_BYTES + BYTES_PER_PARTICLE * particles)
        if dim is not None:
            need += BYTES_PER_CELL[dim] * cells * ranks / comm.size
        if need > fraction * memory:
            _fail(scene, "limits.memory",
                  f"the run needs about {need / 1e9:.3g} GB on {host} ({ranks} rank(s): "
                  f"{cells:.3g} cells, {particles:.3g} particles), more than "
                  f"{fraction:g} of its {memory / 1e9:.3g} GB; coarsen the mesh or use fewer "
                  "particles, spread the run over more machines (mpiexec), or raise "
                  "limits.memory")


def check_sizes(scene, comm) -> None:
    """Refuse a scene whose particles, mesh or memory exceed the limits, before any
    particle is placed or a cell meshed."""
    check_particles(scene)
    estimate = estimate_cells(scene) if scene.has_fluid else None
    cells, dim = estimate if estimate is not None else (0.0, None)
    limit = scene.data["limits"]["cells"]
    if estimate is not None and cells < 1.0:
        _fail(scene, "domain.h", f"the mesh would have about {cells:.3g} cells: the domain is "
              "smaller than its cell size h; refine domain.h or enlarge the domain")
    if cells > limit:
        structured = scene.data["domain"]["n"] is not None
        change = ("use fewer cells per direction in domain.n" if structured else
                  f"coarsen domain.h (cells grow as 1/h^{dim}) or the refinement "
                  "(domain.refine, domain.refine_path, domain.adapt)")
        _fail(scene, "domain.n" if structured else "domain.h", f"the mesh would have about "
              f"{cells:.3g} cells, over limits.cells = {limit:.3g}; {change}, or raise "
              "limits.cells")
    _check_memory(scene, comm, cells, dim, count_particles(scene))


def _lattice_count(group: dict) -> float:
    s = group["spacing"]
    with np.errstate(all="ignore"):
        axes = [np.ceil((np.float64(b) - s / 2 + 1e-12 - (a + s / 2)) / s)
                for a, b in zip(group["lower"], group["upper"], strict=True)]
        return float(np.prod(np.maximum(axes, 0.0)))


#: random sequential addition jams near these solid fractions (Feder 1980; Widom 1966)
JAMMING = {2: 0.547, 3: 0.38}


def count_particles(scene) -> float:
    """The particles of all groups, before any is placed (a particle file: 0, it is read
    as it is)."""
    return sum(_group_count(group) for group in scene.data["particles"])


def _group_count(group: dict) -> float:
    """The particles of one group before any is placed (a particle file: 0)."""
    if group["positions"] is not None:
        return float(len(group["positions"]))
    if group["generate"] == "lattice":
        return _lattice_count(group)
    if group["generate"] in ("random", "poured"):
        return float(group["count"])
    return 0.0


def check_particles(scene) -> None:
    """Refuse more particles than ``limits.particles``, and a random fill the region cannot
    take (beyond random addition's jamming fraction), before any is placed."""
    count = count_particles(scene)
    limit = scene.data["limits"]["particles"]
    if count > limit:
        _fail(scene, "particles", f"the scene has about {count:.3g} particles, over "
              f"limits.particles = {limit:.3g}; use fewer (count, spacing) or raise "
              "limits.particles")
    for i, group in enumerate(scene.data["particles"]):
        if group["generate"] != "random":
            continue
        dim = len(group["lower"])
        reach = np.float64(group["radius"] + group["gap"] / 2)
        with np.errstate(all="ignore"):
            ball = np.pi * reach**2 if dim == 2 else 4 / 3 * np.pi * reach**3
            region = np.prod(np.subtract(group["upper"], group["lower"]))
            fits = JAMMING[dim] * region / ball
        fits = int(fits) if np.isfinite(fits) else group["count"]
        if group["count"] > fits:
            _fail(scene, f"particles[{i}].count", f"{group['count']} particles of radius "
                  f"{group['radius']:g} m (gap {group['gap']:g}) do not fit at random in the "
                  f"region: random addition jams near a solid fraction of {JAMMING[dim]:g} in "
                  f"{dim}D, about {fits} particles there; enlarge lower/upper or use fewer, or "
                  "generate = \"lattice\" for a dense packing")


def check_steps(scene, steps) -> None:
    """Refuse more fluid or DEM steps to ``t_end`` than the limits allow."""
    limits, t_end = scene.data["limits"], scene.data["numerics"]["t_end"]
    for kind, dt, key, change in (
            ("fluid", steps.dt if steps.h_min is not None else None, "numerics.t_end",
             "coarsen the mesh (the CFL step grows with h)"),
            ("DEM", steps.dt_dem, "numerics.dem_dt", "soften the particles (materials "
             "young: the step grows with the Rayleigh time)")):
        count, limit = t_end / dt if dt else 0.0, limits[f"{kind.lower()}_steps"]
        if count > limit:
            _fail(scene, key, f"{t_end:g} s at a {kind} step of {dt:.4g} s is {count:.3g} "
                  f"{kind} steps, over limits.{kind.lower()}_steps = {limit:.3g}; shorten "
                  f"t_end, {change} or raise limits.{kind.lower()}_steps")
