# SPDX-License-Identifier: MIT
"""The scene schema: every key a scene file may hold, with its type, default and unit.

The schema is data: :func:`fdcoupling.scene.validation.validate` checks a parsed TOML
document against it (unknown keys are refused with the nearest valid key suggested) and
fills in the defaults, and :func:`~fdcoupling.scene.validation.schema_markdown` renders the
reference table of the documentation from it.
"""

from __future__ import annotations

import dataclasses
import typing

from fdcoupling.coupling import base as coupling
from fdcoupling.coupling.resolved import adapt
from fdcoupling.coupling.unresolved.drag import CLOSURES
from fdcoupling.coupling.unresolved.forces import FORCES
from fdcoupling.dem.contact.kernels import Models
from fdcoupling.dem.engine import DEFAULT_ENGINE, ENGINES
from fdcoupling.dem.lammps_engine import GATHER
from fdcoupling.dem.materials import Material
from fdcoupling.dem.system import (
    FREE_FLIGHT,
    SKIN_FRACTION,
    SORT_INTERVAL,
    SORT_MIN_PARTICLES,
    Interactions,
)
from fdcoupling.dem.timestep import DEM_STEP_FRACTION
from fdcoupling.fluid import options as fluid
from fdcoupling.fluid.boundary import BACKFLOW
from fdcoupling.scene.sizes import LIMITS

__all__ = ["REQUIRED", "SCHEMA", "Key", "Section"]


class _Required:
    def __repr__(self) -> str:
        return "required"


REQUIRED = _Required()


class Key(typing.NamedTuple):
    """One key: ``kind`` is float, int, bool, str, vector, vectors, ints or strs."""

    kind: str
    default: typing.Any = REQUIRED
    unit: str = ""
    doc: str = ""
    choices: tuple = ()
    low: float | None = None  # inclusive lower bound
    positive: bool = False  # > 0 (exclusive)
    high: float | None = None  # inclusive upper bound
    above: float | None = None  # exclusive lower bound


class Section(typing.NamedTuple):
    """A table of keys; ``many``: a table of named sub-tables (``[boundary.left]``) or,
    with ``array``, an array of tables (``[[particles]]``)."""

    keys: dict[str, Key | Section]
    doc: str = ""
    many: bool = False
    array: bool = False
    optional: bool = True
    switch: bool = False  # absent: off (None), even when every key has a default


def _pos(unit: str, doc: str, default=REQUIRED) -> Key:
    return Key("float", default, unit, doc, positive=True)


_MATERIAL = Material._field_defaults
_MODELS = Models._field_defaults
_INTERACTIONS = {f.name: f.default for f in dataclasses.fields(Interactions)}


_REFINE = Section({
    "center": Key("vector", doc="centre of the refined ball", unit="m"),
    "radius": _pos("m", "radius of the ball of size h"),
    "h": _pos("m", "cell size inside the ball"),
    "transition": _pos("m", "distance over which the size grows back to the domain's h",
                       None),
}, "a ball of finer cells", array=True)

_REFINE_PATH = Section({
    "start": Key("vector", unit="m", doc="one end of the refined path (e.g. the release point)"),
    "end": Key("vector", unit="m", doc="the other end"),
    "radius": _pos("m", "radius of the refined tube around the path"),
    "h": _pos("m", "cell size inside it"),
    "transition": _pos("m", "distance over which the size grows back", None),
}, "a tube of finer cells along a straight path (balls every 0.8 radius)")

_ADAPT = Section({
    "cells_per_diameter": Key("float", adapt.CELLS_PER_DIAMETER, doc="refined cells' mean edge "
                              "around a particle: its diameter over this", above=1.0),
    "shell": _pos("diameters", "the refined zone's reach beyond a particle's surface",
                  adapt.SHELL),
    "transition": _pos("diameters", "grading back to the domain's h beyond the zone",
                       adapt.TRANSITION),
    "trigger": Key("float", adapt.TRIGGER, doc="remesh once a particle has moved this fraction "
                   "of its shell", positive=True, high=1.0),
    "remesh": Key("str", adapt.REMESH, choices=adapt.REMESH_METHODS,
                  doc="how the mesh is re-made: bisect the base mesh in each zone, or mesh the "
                  "domain anew with gmsh, the zones as size fields (fewer cells for the same "
                  "size near the particles; not for builder = \"file\"); auto: gmsh for a "
                  "box, disk or tube, bisect for a mesh file"),
}, "dynamic refinement: the mesh (domain.h the coarse base) refined around every resolved "
   "particle and re-made as they move; absent: off", switch=True)

SCHEMA = Section({
    "gravity": Key("vector", None, "m/s^2",
                   "gravity; default (0, -9.81) in 2D, (0, 0, -9.81) in 3D"),
    "scene": Section({
        "name": Key("str", None, doc="name of the run (default: the file name)"),
        "description": Key("str", "", doc="free text, copied to summary.json"),
    }, "what the scene is"),
    "domain": Section({
        "builder": Key("str", REQUIRED, doc="mesh builder, or a gmsh file",
                       choices=("box", "disk", "tube", "dfg_channel_2d", "dfg_channel_3d", "file")),
        "lower": Key("vector", None, "m", "box: lower corner (2 or 3 coordinates)"),
        "upper": Key("vector", None, "m", "box: upper corner"),
        "n": Key("ints", None, doc="box: cells per direction (structured mesh; else give h)",
                 low=1),
        "h": Key("float", None, "m", "background cell size", positive=True),
        "h_cylinder": Key("float", None, "m", "dfg channels: cell size on the cylinder",
                          positive=True),
        "radius": Key("float", None, "m", "disk, tube: radius", positive=True),
        "length": Key("float", None, "m", "tube: length along z", positive=True),
        "center": Key("vector", None, "m", "disk: centre (default origin)"),
        "file": Key("str", None, doc="file: path of a .msh file (relative to the scene file)"),
        "refine": _REFINE,
        "refine_path": _REFINE_PATH,
        "adapt": _ADAPT,
    }, "the fluid domain (and, for box/tube/disk, the DEM walls)", optional=False),
    "fluid": Section({
        "density": _pos("kg/m^3", "fluid density rho_f"),
        "viscosity": _pos("Pa s", "dynamic viscosity mu"),
        "initial_velocity": Key("vector", None, "m/s", "uniform initial velocity (default 0)"),
    }, "the fluid; leave the section out for a DEM-only scene"),
    "boundary": Section({
        "type": Key("str", "no_slip",
                    choices=("no_slip", "velocity", "moving_wall", "outflow", "slip"),
                    doc="kind of condition (slip: no normal velocity, no shear; held "
                        "exactly on planes normal to x, y or z, by Nitsche's method on "
                        "any other wall)"),
        "value": Key("vector", None, "m/s", "velocity, moving_wall: the constant velocity"),
        "expression": Key("strs", None, "m/s",
                          "velocity: one expression per component in x, y, z, t (numpy "
                          "functions allowed: sin, cos, exp, sqrt, pi, minimum, maximum…)"),
        "backflow": Key("float", BACKFLOW,
                        doc="outflow: weight beta of the backflow stabilisation "
                            "-beta rho (u . n)_- u where the flow comes in (1/2: the "
                            "energy it brings in taken out; 0: plain do-nothing)", low=0.0),
    }, "fluid boundary conditions by boundary name (boundaries not named are no-slip)",
        many=True),
    "materials": Section({
        "young": _pos("Pa", "Young's modulus"),
        "poisson": Key("float", _MATERIAL["poisson"],
                       doc="Poisson ratio, in (-1, 0.5)", above=-1.0, high=0.4999),
        "restitution": Key("float", _MATERIAL["restitution"],
                           doc="coefficient of restitution, in (0, 1]",
                           positive=True, high=1.0),
        "friction": Key("float", _MATERIAL["friction"], doc="Coulomb friction coefficient",
                        low=0.0),
        "rolling_friction": Key("float", _MATERIAL["rolling_friction"],
                                doc="rolling resistance coefficient", low=0.0),
    }, "particle/wall materials by name (default: one material `default`, Y = 1e7 Pa)",
        many=True),
    "particles": Section({
        "radius": _pos("m", "particle radius"),
        "density": _pos("kg/m^3", "particle density"),
        "material": Key("str", None, doc="material name (default: the only/`default` one)"),
        "motion": Key("str", "free", choices=("free", "fixed"),
                      doc="free (DEM, coupled) or fixed (held in place, moving at `velocity` "
                          "and `omega`: a drag measurement; among free ones, hybrid modes "
                          "only: resolved, at rest, the free ones colliding with them)"),
        "positions": Key("vectors", None, "m", "explicit centres (list of points)"),
        "generate": Key("str", None, choices=("lattice", "random", "poured", "file"),
                        doc="or generated centres: a lattice, a random non-overlapping packing, "
                            "poured (inserted over time at random in the region), or read "
                            "from `file`"),
        "file": Key("str", None, doc="file: the particles of an earlier run (its .pvd: the "
                    "last time written, or one .vtu; relative to the scene file), e.g. a "
                    "bed a DEM-only scene settled; positions, velocities and spins"),
        "lower": Key("vector", None, "m", "generate: lower corner of the region"),
        "upper": Key("vector", None, "m", "generate: upper corner of the region"),
        "spacing": Key("float", None, "m", "lattice: centre spacing", positive=True),
        "count": Key("int", None, doc="random, poured: number of particles", low=1),
        "rate": Key("float", None, "1/s", "poured: particles inserted per second (the first "
                    "at t = 0; a particle that does not fit is tried again later)",
                    positive=True),
        "seed": Key("int", 0, doc="random, poured: seed of the generator", low=0),
        "gap": Key("float", 0.0, "m", "random, poured: smallest surface gap", low=0.0),
        "velocity": Key("vector", None, "m/s", "initial (or, fixed: imposed) velocity"),
        "omega": Key("vector", None, "rad/s", "initial (or imposed) angular velocity "
                                              "(3 components; 2D: only z)"),
    }, "particle groups (an array of tables); leave out for a fluid-only scene", array=True),
    "walls": Section({
        "from_domain": Key("bool", True, doc="box/tube/disk domains: their boundary is a DEM wall"),
        "material": Key("str", None, doc="wall material (default: as the particles')"),
        "plane": Section({
            "point": Key("vector", unit="m", doc="a point of the plane"),
            "normal": Key("vector", doc="normal pointing to the particles' side"),
            "velocity": Key("vector", None, "m/s", "constant velocity of the plane"),
        }, "extra planes", array=True),
        "mesh": Key("strs", None, doc="triangulated walls: STL/gmsh files (relative paths)"),
    }, "DEM walls"),
    "models": Section({
        "normal": Key("str", _MODELS["normal"],
                      choices=("hertz", "linear"), doc="normal contact law"),
        "tangential": Key("bool", _MODELS["tangential"],
                          doc="Mindlin tangential spring with Coulomb cap"),
        "rolling": Key("bool", _MODELS["rolling"], doc="rolling resistance"),
        "van_der_waals": Key("bool", _MODELS["van_der_waals"], doc="van der Waals attraction"),
        "electrostatic": Key("bool", _MODELS["electrostatic"],
                             doc="Coulomb forces between charges"),
        "capillary": Key("bool", _MODELS["capillary"], doc="liquid bridges"),
        "repulsion": Key("bool", _MODELS["repulsion"], doc="Glowinski short-range repulsion"),
    }, "which contact and interaction laws are on (only those asked for are built)"),
    "interactions": Section({
        "k_n": Key("float", _INTERACTIONS["k_n"], "N/m", "linear law: spring stiffness", low=0.0),
        "hamaker": Key("float", _INTERACTIONS["hamaker"],
                       "J", "van der Waals: Hamaker constant", low=0.0),
        "vdw_cutoff": Key("float", _INTERACTIONS["vdw_cutoff"],
                          "m", "van der Waals: cut-off gap", low=0.0),
        "eps_r": Key("float", _INTERACTIONS["eps_r"],
                     doc="electrostatic: relative permittivity", positive=True),
        "elec_cutoff": Key("float", _INTERACTIONS["elec_cutoff"],
                           "m", "electrostatic: cut-off gap", low=0.0),
        "surface_tension": Key("float", _INTERACTIONS["surface_tension"],
                               "N/m", "capillary: surface tension", low=0.0),
        "contact_angle": Key("float", _INTERACTIONS["contact_angle"],
                             "rad", "capillary: contact angle", low=0.0),
        "rupture_distance": Key("float", _INTERACTIONS["rupture_distance"],
                                "m", "capillary: rupture gap", low=0.0),
        "repulsion_range": Key("float", _INTERACTIONS["repulsion_range"],
                               "m", "repulsion: range", low=0.0),
        "eps_particles": Key("float", _INTERACTIONS["eps_particles"], "m^3/N",
                             "repulsion between particles: F = (X_i - X_j) (R_i + R_j + "
                             "range - d_ij)^2 / eps_particles", positive=True),
        "eps_walls": Key("float", _INTERACTIONS["eps_walls"], "m^3/N",
                         "repulsion from walls: the same against the particle's mirror "
                         "image, over eps_walls", positive=True),
    }, "parameters of the optional laws"),
    "coupling": Section({
        "mode": Key("str", coupling.MODE, choices=coupling.MODES,
                    doc="resolved (particles larger than the cells, fictitious domain), "
                        "unresolved (smaller: volume-averaged fluid, drag closures), hybrid "
                        "(both in one fluid, each particle by its size against the mesh) or "
                        "auto (classified: one mode when all are alike, else hybrid)"),
        "coarse_graining": Key("str", coupling.COARSE_GRAINING,
                               choices=coupling.COARSE_GRAININGS,
                               doc="unresolved: particles to fields (centroid PCM, divided "
                                   "volume DPVM, Gaussian kernel, diffusion)"),
        "bandwidth": Key("float", None, "m", "unresolved, kernel and diffusion: bandwidth b "
                         f"(default {coupling.BANDWIDTH_DIAMETERS:g} largest diameters)",
                         positive=True),
        "drag": Key("str", coupling.DRAG, choices=tuple(CLOSURES),
                    doc="unresolved: drag closure"),
        "model": Key("str", fluid.VANS_MODEL, choices=fluid.VANS_MODELS,
                     doc="unresolved: the volume-averaged equations' form (Zhou et al. "
                         "2010): A, eps grad p in the fluid and -V grad p on the particles; "
                         "B, grad p in the fluid and drag / eps on the particles"),
        "forces": Key("strs", None, choices=tuple(FORCES),
                      doc="unresolved: fluid forces on the particles besides drag (default "
                          + "; ".join(f"model {m}: " + (", ".join(f) or "none")
                                      for m, f in coupling.PARTICLE_FORCES.items()) + ")"),
        "fraction_rate": Key("bool", coupling.FRACTION_RATE,
                             doc="unresolved: d eps/dt in the continuity constraint"),
        "min_fluid_fraction": Key("float", coupling.MIN_FLUID_FRACTION,
                                  doc="unresolved: the fluid fraction the fluid sees is "
                                      "bounded below by this", above=0.0, high=0.99),
    }, "how particles and fluid are coupled (with both in the scene)"),
    "numerics": Section({
        "t_end": _pos("s", "simulated time"),
        "elements": Key("str", fluid.ELEMENTS,
                        choices=tuple(fluid.ELEMENT_PAIRS), doc="velocity/pressure pair"),
        "cfl": Key("float", 0.5, doc="CFL target of the fluid step", positive=True, high=1.0),
        "dt": Key("float", None, "s", "fluid (coupling) step; default from the CFL target "
                                      "and the particle relaxation time", positive=True),
        "velocity_scale": Key("float", None, "m/s", "velocity for the CFL estimate (default: "
                              "boundary velocities and the particles' terminal velocity)",
                              positive=True),
        "solver_rtol": Key("float", fluid.SOLVER_RTOL,
                           doc="relative tolerance of the iterative fluid "
                           "solves (tighter: runs agree to more digits across ranks/restarts)",
                           positive=True, high=1e-2),
        "grad_div": Key("float", fluid.GRAD_DIV, "Pa s",
                        "grad-div stabilisation gamma of the tentative velocity (about "
                        "mu + rho U h; 0: off): less divergence for the projection to remove",
                        low=0.0),
        "force_dt": Key("bool", False, doc="run a dt that violates a constraint anyway"),
        "forcing": Key("str", "penalty", choices=("penalty", "direct"),
                       doc="implicit penalty (Brinkman) or explicit direct forcing"),
        "direct_iterations": Key("int", coupling.DIRECT_ITERATIONS,
                                 doc="direct forcing: corrections per step, all but the "
                                 "last fed back into the momentum solve (one solve each; "
                                 "the drag's error shrinks with them: docs/method.md)",
                                 low=1, high=100),
        "indicator": Key("str", coupling.INDICATOR, choices=coupling.INDICATORS,
                         doc="solid fraction at quadrature points"),
        "penalty": Key("float", coupling.PENALTY,
                       doc="penalty parameter (x rho/dt; below 1 the forcing is weaker than "
                       "the fluid's inertia and the particle hardly drives the fluid)",
                       low=1.0),
        "smoothing_width": Key("float", coupling.SMOOTHING_WIDTH,
                               doc="smoothed indicator: width in cells",
                               positive=True),
        "quadrature_degree": Key("int", None, doc="quadrature of the indicator (default "
                                 f"{coupling.QUADRATURE_DEGREE[2]} in 2D, "
                                 f"{coupling.QUADRATURE_DEGREE[3]} in 3D)", low=1, high=10),
        "virtual_mass": Key("float", None, doc="added-mass stabilisation (x rho_f V); default "
                            f"{coupling.VIRTUAL_MASS_RULE}", low=0.0),
        "implicit_drag": Key("float", coupling.IMPLICIT_DRAG,
                             doc="linearised drag taken implicitly in the particle "
                             "update (x the Stokes drag); 0: explicit", low=0.0, high=100.0),
        "coupling_iterations": Key("int", coupling.COUPLING_ITERATIONS,
                                   doc="resolved mode: the most passes of a step while the "
                                   "particles' load converges (strong coupling); 1: the "
                                   "partitioned step, the particles moved by the last step's "
                                   "load (dense packings near density ratio 1 need more)",
                                   low=1, high=100),
        "coupling_tolerance": Key("float", coupling.COUPLING_TOLERANCE,
                                  doc="strong coupling: converged when the fluid's load and "
                                  "the one the particles moved with differ by this much of "
                                  "the load and the submerged weight", positive=True,
                                  high=0.5),
        "lubrication_range": Key("float", coupling.LUBRICATION_RANGE,
                                 doc="gap (in cells of the finest mesh size) "
                                 "below which the DEM adds the squeeze-film force the mesh "
                                 "does not resolve; 0: off", low=0.0, high=10.0),
        "lubrication_min_gap": Key("float", coupling.LUBRICATION_MIN_GAP,
                                   doc="gap (x the smallest particle diameter) "
                                   "below which the squeeze-film force stops growing "
                                   "(roughness)", positive=True, high=0.1),
        "dem_dt": Key("float", None, "s", f"DEM step (default {DEM_STEP_FRACTION:g} of the "
                      "Rayleigh time)",
                      positive=True),
        "dem_skin": Key("float", None, "m", f"Verlet skin (default {SKIN_FRACTION:g} of the "
                        "smallest radius)",
                        positive=True),
        "free_flight": Key("bool", FREE_FLIGHT, doc="one DEM step per fluid step while no contact "
                                             "is within reach (few particles)"),
        "dem_threads": Key("int", None, doc="threads of the DEM's loops (default: "
                           "OMP_NUM_THREADS, else 1); the "
                           "trajectory is the same, bit for bit, on any number above one",
                           low=1),
        "dem_sort_interval": Key("int", SORT_INTERVAL, doc="steps between sorts of the "
                                 "particles in space, so that neighbours lie near in memory "
                                 f"(built-in engine, from {SORT_MIN_PARTICLES} particles; "
                                 "LAMMPS sorts its own); 0: never", low=0),
        "dem_engine": Key("str", DEFAULT_ENGINE, doc="the DEM's program: the built-in engine "
                          "(every particle on every rank) or LAMMPS (the particles spread "
                          "over the ranks; DEM-only and unresolved scenes; pip install "
                          "\"fdcoupling[lammps]\")", choices=ENGINES),
        "dem_gather": Key("bool", GATHER, doc="LAMMPS engine: every particle gathered onto "
                          "every rank after each fluid step; false: each rank keeps the "
                          "particles LAMMPS gives it and the coupling takes them to the "
                          "ranks of their cells (unresolved, centroid or diffusion coarse "
                          "graining), gathered only to be written"),
    }, "time steps and method choices", optional=False),
    "output": Section({
        "folder": Key("str", None, doc="output folder (default results/<name>; --out wins)"),
        "fields_every": Key("float", None, "s", "fields interval (default t_end / 20; 0: off)",
                            low=0.0),
        "particles_every": Key("float", None, "s",
                               "particle VTU interval (default as fields)", low=0.0),
        "tracks_every": Key("float", 0.0, "s", "track CSV interval (0: every step; DEM-only "
                            "runs and numerics.dem_gather = false: as particles)", low=0.0),
        "checkpoint_every": Key("float", None, "s",
                                "checkpoint interval (default t_end / 10; 0: off)", low=0.0),
        "plots": Key("bool", True, doc="PNG plots of particle velocity and position"),
    }, "what is written, how often, where"),
    "limits": Section({
        "cells": Key("float", LIMITS["cells"], doc="most cells of the fluid mesh (estimated "
                     "before meshing from the domain, h and the refinement)", positive=True),
        "particles": Key("float", LIMITS["particles"], doc="most particles (counted before "
                         "placing them)", positive=True),
        "fluid_steps": Key("float", LIMITS["fluid_steps"], doc="most fluid steps to t_end",
                           positive=True),
        "dem_steps": Key("float", LIMITS["dem_steps"], doc="most DEM steps to t_end",
                         positive=True),
        "memory": Key("float", LIMITS["memory"], doc="largest share of each machine's memory "
                      "the run's estimated need may take", positive=True, high=10.0),
    }, "size limits a scene must fit (refused before anything is allocated; raise them for "
       "a larger machine)"),
    "reference": Section({
        "file": Key("str", doc="CSV with a header (relative to the scene file, or "
                               "`fdcoupling:NAME` for the package's data)"),
        "x": Key("str", "t_s", doc="column of time"),
        "y": Key("str", doc="column of the quantity"),
        "quantity": Key("str", "vz", doc="particle quantity it is compared with",
                        choices=("x", "y", "z", "vx", "vy", "vz", "speed")),
        "scale": Key("float", 1.0, doc="factor applied to the reference column"),
        "label": Key("str", "reference", doc="legend text"),
    }, "reference data overlaid on the plots of particle 0"),
}, "a scene", optional=False)
