# SPDX-License-Identifier: MIT
"""Small scenes for the tests (dicts with the layout of the TOML files)."""

import copy

import pytest

from fdcoupling.dem.lammps_engine import lammps_available

#: for the scenes on the LAMMPS engine (numerics.dem_engine = "lammps")
NEEDS_LAMMPS = pytest.mark.skipif(not lammps_available(), reason="LAMMPS is not installed: "
                                  'pip install "fdcoupling[lammps]"')

#: a disk falling onto the floor of a small closed box: coupling, contact, free flight
BOUNCING_DISK = {
    "gravity": [0.0, -10.0],
    "domain": {"builder": "box", "lower": [0.0, 0.0], "upper": [1.5, 1.5], "h": 0.25,
               "refine_path": {"start": [0.75, 0.25], "end": [0.75, 0.8], "radius": 0.4,
                               "h": 0.1, "transition": 0.2}},
    "fluid": {"density": 1.0, "viscosity": 0.05},
    "materials": {"disk": {"young": 1e4, "restitution": 0.5, "friction": 0.3}},
    "particles": [{"radius": 0.25, "density": 3.0, "positions": [[0.78, 0.38]]}],
    "numerics": {"t_end": 0.5, "dt": 0.01},
    "output": {"fields_every": 0.1, "checkpoint_every": 0.25},
}


#: the same disk on a coarse base mesh refined around it as it falls (domain.adapt): one
#: bisection of the base's cells (largest edges 0.2 to 0.22) brings them under d / 4.5,
#: about the static path's h; remeshed every 0.05 of motion
FOLLOWED_DISK = copy.deepcopy(BOUNCING_DISK)
FOLLOWED_DISK["domain"] = {"builder": "box", "lower": [0.0, 0.0], "upper": [1.5, 1.5],
                           "h": 0.2, "adapt": {"cells_per_diameter": 4.5, "shell": 0.5,
                                               "trigger": 0.2, "remesh": "bisect"}}
#: ... its mesh made anew by gmsh at each remesh (the default for a box: remesh = "auto")
FOLLOWED_DISK_GMSH = copy.deepcopy(FOLLOWED_DISK)
del FOLLOWED_DISK_GMSH["domain"]["adapt"]["remesh"]


def scene(base: dict = BOUNCING_DISK, **changes) -> dict:
    """A copy of ``base`` with ``section.key=value`` changes (``numerics__t_end=1``)."""
    doc = copy.deepcopy(base)
    for key, value in changes.items():
        section, name = key.split("__")
        doc.setdefault(section, {})[name] = value
    return doc


#: spheres smaller than the cells settling through a liquid, unresolved (Lethe's
#: sedimentation particles, d = 2 mm, rho_p = 1200 in rho = 1115.6, mu = 1.975e-3)
UNRESOLVED_SETTLING = {
    "gravity": [0.0, 0.0, -9.81],
    "domain": {"builder": "box", "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.04],
               "n": [5, 5, 10]},
    "fluid": {"density": 1115.6, "viscosity": 1.975e-3},
    "materials": {"glass": {"young": 1e6}},
    "particles": [{"radius": 1e-3, "density": 1200.0, "generate": "lattice",
                   "lower": [0.005, 0.005, 0.026], "upper": [0.015, 0.015, 0.036],
                   "spacing": 0.0033}],
    "coupling": {"mode": "unresolved"},
    "numerics": {"t_end": 0.2, "dt": 0.01, "elements": "P1/P1"},
    "output": {"fields_every": 0.1, "checkpoint_every": 0.1},
}
