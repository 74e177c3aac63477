# SPDX-License-Identifier: MIT
"""The discrete-element method. Stands on its own: numpy and numba only, never dolfinx.

Names are imported on first use, so ``fdcoupling.dem.materials`` loads without numba.
"""

from __future__ import annotations

from fdcoupling._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    "Models": "fdcoupling.dem.contact.kernels",
    "Material": "fdcoupling.dem.materials",
    "PairTable": "fdcoupling.dem.materials",
    "Particles": "fdcoupling.dem.particles",
    "DEM": "fdcoupling.dem.system",
    "Interactions": "fdcoupling.dem.system",
    "NeighbourStats": "fdcoupling.dem.system",
    "hertz_time": "fdcoupling.dem.timestep",
    "rayleigh_time": "fdcoupling.dem.timestep",
    "TriangleMesh": "fdcoupling.dem.trimesh",
    "Cylinder": "fdcoupling.dem.walls",
    "Plane": "fdcoupling.dem.walls",
    "Walls": "fdcoupling.dem.walls",
    "box_walls": "fdcoupling.dem.walls",
})
