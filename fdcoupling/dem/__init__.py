# SPDX-License-Identifier: MIT
"""The discrete-element method. Stands on its own: numpy and numba only, never dolfinx.

Names are imported on first use, so ``fdcoupling.dem.materials`` loads without numba.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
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
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
