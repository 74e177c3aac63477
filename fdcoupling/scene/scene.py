# SPDX-License-Identifier: MIT
"""A scene: a validated TOML description of what to simulate.

``Scene.from_toml(path)`` parses and validates the file (see :mod:`.schema`) and checks
what can be checked without a mesh: dimensions of vectors, material names, particles
inside the domain and not overlapping, files that exist. Every error names the file and
the key.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from pathlib import Path

import numpy as np

from fdcoupling.errors import InputError
from fdcoupling.scene.validation import validate

__all__ = ["Scene", "pour_positions"]

_DIM = {"disk": 2, "dfg_channel_2d": 2, "tube": 3, "dfg_channel_3d": 3}
_BUILDER_KEYS = {
    "box": ({"lower", "upper"}, {"n", "h", "refine", "refine_path", "adapt"}),
    "disk": ({"radius", "h"}, {"center", "refine", "refine_path", "adapt"}),
    "tube": ({"radius", "length", "h"}, {"refine", "refine_path", "adapt"}),
    "dfg_channel_2d": (set(), {"h", "h_cylinder"}),
    "dfg_channel_3d": (set(), {"h", "h_cylinder"}),
    "file": ({"file"}, {"adapt"}),
}
#: the builders gmsh meshes with refinement balls (a remesh can make them anew)
_GENERATED = ("box", "disk", "tube")
DEFAULT_MATERIAL = {"young": 1e7, "poisson": 0.3, "restitution": 0.9, "friction": 0.3,
                    "rolling_friction": 0.0}


def pour_positions(group: dict, batch: int, k: int, x: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Up to ``k`` centres in the group's region that overlap neither each other nor the
    particles at ``x`` (radii ``r``); random with the seed (group seed, batch), from at
    most 20 k candidates."""
    from fdcoupling.dem.packing import random_positions

    dim = len(group["lower"])
    return random_positions(k, group["radius"], group["lower"], group["upper"],
                            np.random.default_rng([group["seed"], batch]), gap=group["gap"],
                            others=x[:, :dim], other_radii=r, max_tries=20)


class Scene:
    """A validated scene.

    Attributes:
        data: the scene with every default filled in (nested dicts and lists).
        source: the file it came from (for messages) and ``base``, the folder relative
            paths in it are taken from.
        group_sizes: the particles of each group, as :meth:`particles` last placed them.
    """

    def __init__(self, data: dict, source: str = "<scene>", base: Path | None = None) -> None:
        self.source = source
        self.base = Path(base) if base is not None else Path.cwd()
        self.raw = data
        self.group_sizes: list[int] = []
        self.data = validate(data, source)
        if self.data["scene"]["name"] is None:
            self.data["scene"]["name"] = Path(source).stem if source != "<scene>" else "scene"
        self._check()

    # -- construction -----------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path) -> Scene:
        """Read and validate a scene file."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: scene file not found")
        try:
            document = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
            raise InputError(f"{path}: not valid TOML: {err}") from None
        return cls(document, str(path), path.parent)

    @classmethod
    def from_dict(cls, document: dict, source: str = "<scene>", base: Path | None = None):
        """A scene from a dictionary with the layout of the TOML file."""
        return cls(document, source, base)

    # -- what the scene holds ---------------------------------------------------------
    @property
    def name(self) -> str:
        return self.data["scene"]["name"]

    @property
    def has_fluid(self) -> bool:
        return self.data["fluid"] is not None

    @property
    def has_particles(self) -> bool:
        return bool(self.data["particles"])

    @property
    def dim(self) -> int | None:
        """2 or 3 (None for a mesh file whose dimension the scene does not show)."""
        d = self.data["domain"]
        if d["builder"] == "box":
            return len(d["lower"])
        if d["builder"] in _DIM:
            return _DIM[d["builder"]]
        if self.data["gravity"] is not None:
            return len(self.data["gravity"])
        for group in self.data["particles"]:
            for key in ("positions", "lower"):
                if group[key] is not None:
                    return len(group[key][0] if key == "positions" else group[key])
        return None

    def gravity(self, dim: int) -> np.ndarray:
        g = self.data["gravity"]
        if g is None:
            g = [0.0, -9.81] if dim == 2 else [0.0, 0.0, -9.81]
        return np.asarray(g, float)

    def path(self, name: str) -> Path:
        """A path of the scene, relative to the scene file's folder."""
        p = Path(name)
        return p if p.is_absolute() else self.base / p

    @property
    def remesh(self) -> str | None:
        """How domain.adapt re-makes the mesh, "auto" resolved: "gmsh" for a domain gmsh
        generates (box, disk, tube), "bisect" for one it cannot (None: no domain.adapt)."""
        adapt = self.data["domain"]["adapt"]
        if adapt is None:
            return None
        if adapt["remesh"] != "auto":
            return adapt["remesh"]
        return "gmsh" if self.data["domain"]["builder"] in _GENERATED else "bisect"

    @property
    def hash(self) -> str:
        """SHA-256 of the validated scene (defaults filled)."""
        text = json.dumps(self.data, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def physics_hash(self) -> str:
        """Hash of everything but the output, the end time, the size limits and the
        scene's name and description (what a restart may change)."""
        data = {k: v for k, v in self.data.items() if k not in ("output", "scene", "limits")}
        data["numerics"] = {k: v for k, v in data["numerics"].items() if k != "t_end"}
        text = json.dumps(data, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    # -- checks without a mesh ----------------------------------------------------------
    def _fail(self, key: str, message: str):
        raise InputError(f"{self.source}: key {key!r}: {message}")

    def _vector(self, key: str, value, dim: int | None) -> None:
        if value is not None and dim is not None and len(value) != dim:
            self._fail(key, f"needs {dim} components for this {dim}D scene, got {value}")

    def _check(self) -> None:
        name = self.data["scene"]["name"]
        if not name or name in (".", "..") or any(c in name for c in "/\\\0"):
            self._fail("scene.name", f"must be a plain name (it names the folder results/NAME), "
                       f"got {name!r}")
        folder = self.data["output"]["folder"]
        if folder is not None and ".." in Path(folder).parts:
            self._fail("output.folder", f"must not climb out with '..', got {folder!r}; give "
                       "a folder below the working directory or an absolute path")
        d = self.data["domain"]
        builder = d["builder"]
        needed, allowed = _BUILDER_KEYS[builder]
        for key in needed:
            if d[key] is None:
                self._fail(f"domain.{key}", f"required by builder {builder!r}")
        given = {k for k, v in d.items() if v not in (None, []) and k != "builder"}
        extra = given - needed - allowed
        if extra:
            self._fail(f"domain.{sorted(extra)[0]}",
                       f"not used by builder {builder!r} (it takes {sorted(needed | allowed)})")
        if builder == "box":
            if len(d["lower"]) != len(d["upper"]):
                self._fail("domain.upper", f"needs {len(d['lower'])} components like lower")
            if (d["n"] is None) == (d["h"] is None):
                self._fail("domain.h", "a box needs exactly one of n (structured) or h")
            if np.any(np.asarray(d["upper"]) <= np.asarray(d["lower"])):
                self._fail("domain.upper", f"must exceed lower {d['lower']} in every direction")
        if builder == "file":
            path = self.path(d["file"])
            if path.suffix not in (".msh",):
                self._fail("domain.file", f"must be a gmsh .msh file, got {d['file']!r}")
            if not path.is_file():
                self._fail("domain.file", f"mesh file {str(path)!r} not found")
        dim = self.dim
        self._vector("gravity", self.data["gravity"], dim)
        for i, r in enumerate(d["refine"]):
            self._vector(f"domain.refine[{i}].center", r["center"], dim)
        if d["refine_path"] is not None:
            for k in ("start", "end"):
                self._vector(f"domain.refine_path.{k}", d["refine_path"][k], dim)
            if d["refine_path"]["radius"] < d["refine_path"]["h"]:
                self._fail("domain.refine_path.radius", f"{d['refine_path']['radius']:g} m is "
                           f"thinner than the path's own cells (h = {d['refine_path']['h']:g} "
                           "m): give a radius of a few h at least")
        if self.has_fluid:
            self._vector("fluid.initial_velocity", self.data["fluid"]["initial_velocity"], dim)
            for name, bc in self.data["boundary"].items():
                key = f"boundary.{name}"
                if bc["type"] in ("velocity", "moving_wall"):
                    if (bc["value"] is None) == (bc["expression"] is None):
                        self._fail(f"{key}.value", f"type {bc['type']!r} needs exactly one of "
                                   "value or expression")
                    if bc["type"] == "moving_wall" and bc["expression"] is not None:
                        self._fail(f"{key}.expression", "moving_wall takes a constant value")
                    self._vector(f"{key}.value", bc["value"], dim)
                    self._vector(f"{key}.expression", bc["expression"], dim)
                elif bc["value"] is not None or bc["expression"] is not None:
                    self._fail(f"{key}.value", f"type {bc['type']!r} takes no value")
        elif self.data["boundary"]:
            self._fail("boundary", "fluid boundary conditions need a [fluid] section")
        if d["adapt"] is not None:
            if not (self.has_fluid and self.has_particles):
                self._fail("domain.adapt", "refines the mesh around particles in a fluid: the "
                           "scene needs [fluid] and [[particles]]")
            if self.data["coupling"]["mode"] == "unresolved":
                self._fail("domain.adapt", "follows resolved particles (coupling.mode = "
                           "\"resolved\", or the hybrid modes' large ones); unresolved "
                           "ones need no fine cells (leave domain.adapt out)")
            if self.data["numerics"]["forcing"] != "penalty":
                self._fail("domain.adapt", "works with numerics.forcing = \"penalty\"")
            if d["adapt"]["remesh"] == "gmsh" and d["builder"] not in _GENERATED:
                self._fail("domain.adapt.remesh", f"\"gmsh\" meshes the domain anew: builder "
                           f"= {', '.join(map(repr, _GENERATED))}; a {d['builder']!r} domain "
                           "is re-made by \"bisect\"")
        if not self.has_fluid and not self.has_particles:
            raise InputError(f"{self.source}: the scene has neither [fluid] nor [[particles]]: "
                             "nothing to simulate")
        names = self.material_names()
        for i, group in enumerate(self.data["particles"]):
            key = f"particles[{i}]"
            if (group["positions"] is None) == (group["generate"] is None):
                self._fail(f"{key}.positions", "give exactly one of positions or generate")
            if group["generate"] is not None:
                needs = {"lattice": ("lower", "upper", "spacing"),
                         "random": ("lower", "upper", "count"),
                         "poured": ("lower", "upper", "count", "rate"),
                         "file": ("file",)}[group["generate"]]
                for k in needs:
                    if group[k] is None:
                        self._fail(f"{key}.{k}", f"required by generate = {group['generate']!r}")
            if group["file"] is not None and group["generate"] != "file":
                self._fail(f"{key}.file", "is read only with generate = \"file\"")
            if group["material"] is not None and group["material"] not in names:
                self._fail(f"{key}.material", f"unknown material {group['material']!r}; the "
                           f"scene defines {names}")
            if group["material"] is None and len(names) > 1:
                self._fail(f"{key}.material", f"several materials are defined ({names}): "
                           "name the one of this group")
            for k in ("lower", "upper", "velocity"):
                self._vector(f"{key}.{k}", group[k], dim)
            if group["positions"] is not None:
                for p in group["positions"]:
                    self._vector(f"{key}.positions", p, dim)
            if group["omega"] is not None and len(group["omega"]) != 3:
                self._fail(f"{key}.omega", f"needs 3 components, got {group['omega']}")
            if group["generate"] == "poured" and group["motion"] == "fixed":
                self._fail(f"{key}.motion", "poured particles are free")
        motions = {g["motion"] for g in self.data["particles"]}
        hybrid = self.data["coupling"]["mode"] in ("hybrid", "auto")
        if motions == {"free", "fixed"} and not (hybrid and self.has_fluid):
            self._fail("particles.motion", "mixing fixed and free particles in one scene is "
                       "supported in the hybrid modes only (coupling.mode = \"hybrid\" or "
                       "\"auto\": resolved particles held among free ones); make them all "
                       "free or all fixed")
        if "fixed" in motions and not self.has_fluid:
            self._fail("particles.motion", "fixed particles only make sense with a [fluid]")
        walls = self.data["walls"]
        if walls is not None:
            if walls["material"] is not None and walls["material"] not in names:
                self._fail("walls.material", f"unknown material {walls['material']!r}; the "
                           f"scene defines {names}")
            for i, plane in enumerate(walls["plane"]):
                for k in ("point", "normal", "velocity"):
                    self._vector(f"walls.plane[{i}].{k}", plane[k], dim)
            for f in walls["mesh"] or []:
                if not self.path(f).is_file():
                    self._fail("walls.mesh", f"wall mesh file {str(self.path(f))!r} not found")
                from fdcoupling.dem.trimesh import TriangleMesh

                try:  # read now: check refuses what run would
                    TriangleMesh.from_file(self.path(f))
                except InputError as err:
                    self._fail("walls.mesh", str(err))
        if self.data["reference"] is not None:
            self.reference_curve()  # read now: check refuses what run would

    # -- parts (no mesh needed) ---------------------------------------------------------
    def reference_curve(self) -> tuple[np.ndarray, np.ndarray]:
        """The ``[reference]`` curve: (time, quantity x scale)."""
        from fdcoupling.data import load_table, parse_table

        ref = self.data["reference"]
        name = ref["file"]
        packaged = name.startswith("fdcoupling:")
        if not packaged and not self.path(name).is_file():
            self._fail("reference.file", f"{str(self.path(name))!r} not found")
        try:
            data = (load_table(name.split(":", 1)[1]) if packaged
                    else parse_table(self.path(name).read_text()))
        except (OSError, UnicodeDecodeError, ValueError, IndexError) as err:
            self._fail("reference.file", f"cannot read {name!r} as a CSV table with a header "
                       f"line and numbers below it: {err}")
        for key in ("x", "y"):
            if ref[key] not in data:
                self._fail(f"reference.{key}", f"column {ref[key]!r} is not in {name} "
                           f"(columns: {list(data)})")
        x, y = data[ref["x"]], ref["scale"] * data[ref["y"]]
        if len(x) < 2 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            self._fail("reference.file", f"{name} needs two or more rows of finite numbers")
        return x, y

    def material_names(self) -> list[str]:
        return list(self.data["materials"]) or ["default"]

    def materials(self):
        """The DEM materials in the order of :meth:`material_names`."""
        from fdcoupling.dem import Material

        table = self.data["materials"] or {"default": DEFAULT_MATERIAL}
        return [Material(m["young"], m["poisson"], m["restitution"], m["friction"],
                         m["rolling_friction"]) for m in table.values()]

    def largest_diameter(self) -> float:
        """The largest particle diameter of any group (poured ones included)."""
        return 2.0 * max((g["radius"] for g in self.data["particles"] or ()), default=0.0)

    def particles(self, dim: int):
        """The particles of all groups, and a mask of the fixed ones."""
        from fdcoupling.dem import Particles
        from fdcoupling.dem.packing import lattice, random_in_box

        names = self.material_names()
        groups, fixed = [], []
        for i, g in enumerate(self.data["particles"]):
            key = f"particles[{i}]"
            if g["positions"] is not None:
                pos = np.asarray(g["positions"], float)
            elif g["generate"] == "poured":  # the first one now, the others while running
                pos = pour_positions(g, 0, 1, np.zeros((0, dim)), np.zeros(0))
                if len(pos) == 0:
                    self._fail(f"{key}.lower", "the pouring region cannot take one particle")
            elif g["generate"] == "file":
                pos, velocity, omega = self._particle_file(key, g, dim)
                g = {**g, "velocity": g["velocity"] if g["velocity"] is not None else velocity,
                     "omega": g["omega"] if g["omega"] is not None else omega}
            elif g["generate"] == "lattice":
                pos = lattice(g["lower"], g["upper"], g["spacing"])
                if len(pos) == 0:
                    self._fail(f"{key}.spacing", f"no lattice point fits between lower "
                               f"{g['lower']} and upper {g['upper']} at spacing {g['spacing']}")
            else:
                try:
                    pos = random_in_box(g["count"], g["radius"], g["lower"], g["upper"],
                                        seed=g["seed"], gap=g["gap"])
                except InputError as err:
                    self._fail(f"{key}.count", str(err))
            mat = names.index(g["material"]) if g["material"] is not None else 0
            groups.append(Particles.create(pos, g["radius"], g["density"], velocities=g["velocity"],
                                           omega=g["omega"], material=mat, dim=dim))
            fixed.append(np.full(len(pos), g["motion"] == "fixed"))
        self.group_sizes = [len(p) for p in groups]
        merged = Particles.create(
            np.concatenate([p.x for p in groups]), np.concatenate([p.radius for p in groups]),
            np.concatenate([p.density for p in groups]),
            velocities=np.concatenate([p.v for p in groups]),
            omega=np.concatenate([p.omega for p in groups]),
            material=np.concatenate([p.material for p in groups]), dim=dim)
        if dim == 2:
            merged.x[:, 2] = merged.v[:, 2] = 0.0
            merged.omega[:, :2] = 0.0
        return merged, np.concatenate(fixed)

    def particle_key(self, index: int) -> str:
        """The scene key of particle ``index`` of :meth:`particles`:
        ``particles[1].positions[3]``, or the group ``particles[1]`` of a generated one."""
        starts = np.cumsum([0, *self.group_sizes])
        group = int(np.searchsorted(starts, index, side="right")) - 1
        if self.data["particles"][group]["positions"] is not None:
            return f"particles[{group}].positions[{index - int(starts[group])}]"
        return f"particles[{group}]"

    def _particle_file(self, key: str, group: dict, dim: int):
        """Positions, velocities and spins of the particles written by an earlier run."""
        import xml.etree.ElementTree as ET

        import meshio

        path = (self.base / group["file"]).resolve()
        if path.suffix not in (".pvd", ".vtu"):
            self._fail(f"{key}.file", f"{path.name}: give a .pvd or .vtu particle file")
        try:
            if path.suffix == ".pvd":
                entries = [e.get("file") for e in ET.parse(path).getroot().iter("DataSet")]
                if not entries or entries[-1] is None:
                    self._fail(f"{key}.file", f"{path} lists no particle file")
                path = path.parent / entries[-1]
            if not path.is_file():
                raise OSError("no such file")
            # the VTU reader itself: meshio.read exits the process on a file it cannot read
            cloud = meshio.vtu.read(str(path))
        except (OSError, ET.ParseError, meshio.ReadError, ValueError, KeyError) as err:
            self._fail(f"{key}.file", f"cannot read {path}: {err}")
        x = np.asarray(cloud.points, float)
        data = cloud.point_data
        if not len(x) or "radius" not in data:
            self._fail(f"{key}.file", f"{path} has no particles with a radius (an fdcoupling "
                       "particle file has them)")
        radius = np.asarray(data["radius"], float).ravel()
        if not np.allclose(radius, group["radius"], rtol=1e-9, atol=0.0):
            self._fail(f"{key}.radius", f"{group['radius']:g} m, but the particles of "
                       f"{path.name} have radii {radius.min():g} ... {radius.max():g} m (one "
                       "group per radius)")
        if dim == 2 and np.any(x[:, 2] != 0.0):
            self._fail(f"{key}.file", f"{path.name} holds 3D particles; the scene is 2D")
        if not np.all(np.isfinite(x)):
            self._fail(f"{key}.file", f"{path.name} has positions that are not finite")
        zeros = np.zeros_like(x)
        velocity = np.asarray(data.get("velocity", zeros), float).reshape(-1, 3)
        omega = np.asarray(data.get("omega", zeros), float).reshape(-1, 3)
        return x[:, :dim], velocity[:, :dim], omega

    def walls(self, dim: int):
        """The DEM walls: the domain's boundary (box, tube, disk) and the extra ones."""
        from fdcoupling.dem import Walls, box_walls
        from fdcoupling.dem.walls import Cylinder, Plane

        spec = self.data["walls"]
        names = self.material_names()
        mat = names.index(spec["material"]) if spec["material"] is not None else 0
        planes, cylinders = [], []
        d = self.data["domain"]
        if spec["from_domain"]:
            if d["builder"] == "box":
                planes.extend(box_walls(d["lower"], d["upper"], material=mat).planes)
            elif d["builder"] == "disk":
                c = d["center"] or [0.0, 0.0]
                cylinders.append(Cylinder((c[0], c[1], 0.0), (0.0, 0.0, 1.0), d["radius"],
                                          material=mat, name="wall"))
            elif d["builder"] == "tube":
                cylinders.append(Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), d["radius"],
                                          material=mat, name="wall"))
                planes.append(Plane((0, 0, 0), (0, 0, 1), material=mat, name="inlet"))
                planes.append(Plane((0, 0, d["length"]), (0, 0, -1), material=mat,
                                    name="outlet"))
        for i, p in enumerate(spec["plane"]):
            n = np.zeros(3)
            n[:dim] = p["normal"]
            if not np.linalg.norm(n) > 0:
                self._fail(f"walls.plane[{i}].normal", "must not be zero")
            pt, vel = np.zeros(3), np.zeros(3)
            pt[:dim] = p["point"]
            if p["velocity"] is not None:
                vel[:dim] = p["velocity"]
            planes.append(Plane(pt, n / np.linalg.norm(n), velocity=vel, material=mat,
                                name=f"plane{i}"))
        meshes = []
        for f in spec["mesh"] or []:
            from fdcoupling.dem.trimesh import TriangleMesh

            meshes.append(TriangleMesh.from_file(self.path(f), material=mat))
        return Walls(planes, cylinders, meshes=meshes)
