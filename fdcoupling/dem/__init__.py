# SPDX-License-Identifier: MIT
"""The discrete-element method. Stands on its own: numpy and numba only, never dolfinx."""

from fdcoupling.dem.contact.kernels import Models
from fdcoupling.dem.materials import Material, PairTable
from fdcoupling.dem.particles import Particles
from fdcoupling.dem.system import DEM, Interactions, NeighbourStats
from fdcoupling.dem.timestep import hertz_time, rayleigh_time
from fdcoupling.dem.trimesh import TriangleMesh
from fdcoupling.dem.walls import Cylinder, Plane, Walls, box_walls

__all__ = [
    "DEM",
    "Cylinder",
    "Interactions",
    "Material",
    "Models",
    "NeighbourStats",
    "PairTable",
    "Particles",
    "Plane",
    "TriangleMesh",
    "Walls",
    "box_walls",
    "hertz_time",
    "rayleigh_time",
]
