# SPDX-License-Identifier: MIT
"""gmsh mesh builders and ``.msh`` loading, with named boundary tags.

Every builder creates the gmsh model on rank 0 only and distributes it with
:func:`dolfinx.io.gmsh.model_to_mesh`. Every boundary carries a named physical group, so
boundary conditions are set by name (``"inlet"``, ``"cylinder"``, ...), never by number.
Local refinement near a region (where a particle will be) is a :class:`Refinement`.
"""

from __future__ import annotations

import contextlib
import math
import typing
import weakref
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx
from fdcoupling.errors import InputError

__all__ = [
    "cell_sizes",
    "finest_cell_size",
    "Refinement",
    "TaggedMesh",
    "ball",
    "box",
    "estimate_cells",
    "dfg_channel_2d",
    "dfg_channel_3d",
    "disk",
    "load_msh",
    "mean_edges",
    "refine_locally",
    "tube",
]


class Refinement(typing.NamedTuple):
    """A ball in which the mesh size is ``size``, growing to the far size over ``transition``.

    Args:
        center: centre of the region (2 or 3 coordinates).
        radius: radius of the ball where the fine size holds.
        size: mesh size inside the ball.
        transition: distance over which the size grows to the background size.
    """

    center: Sequence[float]
    radius: float
    size: float
    transition: float = 0.0


class TaggedMesh(typing.NamedTuple):
    """A DOLFINx mesh with its cell and facet tags and the names of its physical groups.

    Args:
        mesh: the distributed mesh.
        cell_tags: cell markers (physical groups of the top dimension).
        facet_tags: facet markers (physical groups of dimension tdim - 1).
        names: physical group name -> (dim, tag), identical on every rank.
        source: where the mesh came from (a builder name or a file path), for messages.
    """

    mesh: dolfinx.mesh.Mesh
    cell_tags: dolfinx.mesh.MeshTags | None
    facet_tags: dolfinx.mesh.MeshTags | None
    names: dict[str, tuple[int, int]]
    source: str

    @property
    def boundary_names(self) -> list[str]:
        """Names of the facet (boundary) physical groups."""
        fdim = self.mesh.topology.dim - 1
        return sorted(n for n, (d, _) in self.names.items() if d == fdim)

    def facet_tag(self, name: str) -> int:
        """The integer tag of the boundary called ``name``.

        Raises:
            InputError: if the mesh has no boundary of that name; the message lists those it has.
        """
        fdim = self.mesh.topology.dim - 1
        entry = self.names.get(name)
        if entry is None or entry[0] != fdim:
            raise InputError(
                f"{self.source}: no boundary tag named {name!r}; "
                f"the mesh has: {', '.join(self.boundary_names) or '(none)'}"
            )
        return entry[1]

    def facets(self, name: str) -> np.ndarray:
        """Local indices of the facets on the boundary called ``name``."""
        tag = self.facet_tag(name)
        if self.facet_tags is None:
            raise InputError(f"{self.source}: the mesh carries no facet tags")
        return self.facet_tags.find(tag)

    def require(self, names: Sequence[str]) -> None:
        """Check that every boundary in ``names`` exists (one message for all that are missing)."""
        missing = [n for n in names if n not in self.boundary_names]
        if missing:
            raise InputError(
                f"{self.source}: no boundary tag named {', '.join(map(repr, missing))}; "
                f"the mesh has: {', '.join(self.boundary_names) or '(none)'}"
            )


_CELL_SIZES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


#: the DFG channels' default cell size on the cylinder: h / this (2D, 3D)
DFG_CYLINDER_REFINEMENT = {2: 4, 3: 3}

#: simplices per h^dim of an unstructured gmsh mesh of size h (measured: 2.33-2.36 for
#: triangles, 4.6-4.9 for tetrahedra, on boxes, disks and tubes)
CELLS_PER_VOLUME = {2: 2.35, 3: 4.9}


def _refined_cells(dim: int, ball_dim: int, r: Refinement, h: float, extent: float) -> float:
    """Cells a refinement adds to a mesh of size ``h``: a ball (``ball_dim = dim``) or a tube
    along a path of length ``extent`` (``ball_dim = dim - 1``), the size growing linearly
    from ``r.size`` at its radius to ``h`` over ``r.transition``."""
    if r.size >= h:
        return 0.0
    radius = np.linspace(0.0, np.float64(r.radius) + r.transition, 400)
    size = np.where(radius <= r.radius, r.size,
                    r.size + (h - r.size) * (radius - r.radius) / max(r.transition, 1e-300))
    sphere = {1: 2.0 + 0.0 * radius, 2: 2 * np.pi * radius, 3: 4 * np.pi * radius**2}[ball_dim]
    density = sphere * (1.0 / np.minimum(size, h) ** dim - 1.0 / h**dim)
    measure = float(np.sum(0.5 * (density[1:] + density[:-1]) * np.diff(radius)))
    return CELLS_PER_VOLUME[dim] * measure * extent ** (dim - ball_dim)


def estimate_cells(dim: int, volume: float, h: float | None = None, *,
                   n: Sequence[int] | None = None, balls: Sequence[Refinement] = (),
                   tubes: Sequence[tuple[Refinement, float]] = ()) -> float:
    """The number of cells :func:`box` and its siblings will make, before meshing.

    Args:
        dim: 2 or 3.
        volume: the domain's area (2D) or volume.
        h: the background size of an unstructured mesh, or
        n: cells per direction of a structured box (2 triangles or 6 tetrahedra each).
        balls: refinement balls (their overlap counted twice: an upper estimate).
        tubes: (cross-section, length) of refined tubes along paths.
    """
    with np.errstate(all="ignore"):  # absurd sizes give inf, not an exception
        if n is not None:
            return float(np.prod(np.asarray(n, float))) * (2.0 if dim == 2 else 6.0)
        h = np.float64(h)
        cells = CELLS_PER_VOLUME[dim] * np.float64(volume) / h**dim
        cells += sum(_refined_cells(dim, dim, r, h, 1.0) for r in balls)
        cells += sum(_refined_cells(dim, dim - 1, r, h, length) for r, length in tubes)
    return float(cells) if np.isfinite(cells) else math.inf


def cell_sizes(mesh: dolfinx.mesh.Mesh) -> np.ndarray:
    """The size (``mesh.h``, the largest edge) of every local cell, owned then ghosts,
    computed once per mesh."""
    sizes = _CELL_SIZES.get(mesh)
    if sizes is None:
        tdim = mesh.topology.dim
        imap = mesh.topology.index_map(tdim)
        cells = np.arange(imap.size_local + imap.num_ghosts, dtype=np.int32)
        sizes = _CELL_SIZES[mesh] = mesh.h(tdim, cells)
        sizes.flags.writeable = False
    return sizes


def finest_cell_size(mesh: dolfinx.mesh.Mesh) -> float:
    """The smallest cell size of the mesh over all ranks (collective)."""
    sizes = cell_sizes(mesh)
    return mesh.comm.allreduce(float(sizes.min()) if len(sizes) else np.inf, op=MPI.MIN)


@contextlib.contextmanager
def _gmsh_model(comm: MPI.Comm, name: str, rank: int = 0) -> Iterator[typing.Any]:
    """Yield a fresh gmsh model on ``rank`` (``None`` elsewhere) and finalize gmsh afterwards."""
    import gmsh

    model = None
    if comm.rank == rank:
        if not gmsh.isInitialized():
            gmsh.initialize(interruptible=False)
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        model = gmsh.model
    try:
        yield model
    finally:
        if comm.rank == rank:
            gmsh.model.remove()
            gmsh.finalize()


@contextlib.contextmanager
def _root_errors(failure: list[str]) -> Iterator[None]:
    """On the rank that builds the gmsh model: record what goes wrong instead of raising,
    so that the others, already waiting in the collective distribution, hear of it."""
    try:
        yield
    except InputError as exc:
        failure.append(str(exc))
    except Exception as exc:  # gmsh raises bare Exceptions
        failure.append(f"gmsh failed: {exc}")


def _agree(comm: MPI.Comm, failure: list[str], rank: int = 0) -> None:
    """Raise the meshing rank's failure on every rank (collective)."""
    error = comm.bcast(failure[0] if failure else None, root=rank)
    if error:
        raise InputError(error)


def _to_mesh(comm: MPI.Comm, model, gdim: int, source: str, rank: int = 0) -> TaggedMesh:
    cells = 0
    if comm.rank == rank:
        _, tags, _ = model.mesh.getElements(gdim)
        cells = sum(len(t) for t in tags)
    if not comm.bcast(cells, root=rank):
        raise InputError(f"{source}: gmsh made no {gdim}D cells (is the domain thinner than "
                         "the mesh size h?)")
    data = dolfinx.io.gmsh.model_to_mesh(model, comm, rank, gdim=gdim)
    names = {k: (int(v.dim), int(v.tag)) for k, v in data.physical_groups.items()}
    return TaggedMesh(data.mesh, data.cell_tags, data.facet_tags, names, source)


def _size_field(model, h: float, refinements: Sequence[Refinement], distance_to=None) -> None:
    """Background size ``h``; finer balls from ``refinements``; optional fine curves/surfaces.

    ``distance_to`` is ``(dim, tags, h_min, d_min, d_max)``: size ``h_min`` within ``d_min`` of
    those entities, growing linearly to ``h`` at ``d_max``.
    """
    fields = []
    if distance_to is not None:
        dim, tags, h_min, d_min, d_max = distance_to
        dist = model.mesh.field.add("Distance")
        key = {1: "CurvesList", 2: "SurfacesList"}[dim]
        model.mesh.field.setNumbers(dist, key, list(tags))
        model.mesh.field.setNumber(dist, "Sampling", 200)
        thr = model.mesh.field.add("Threshold")
        model.mesh.field.setNumber(thr, "InField", dist)
        model.mesh.field.setNumber(thr, "SizeMin", h_min)
        model.mesh.field.setNumber(thr, "SizeMax", h)
        model.mesh.field.setNumber(thr, "DistMin", d_min)
        model.mesh.field.setNumber(thr, "DistMax", d_max)
        fields.append(thr)
    for r in refinements:
        c = list(r.center) + [0.0] * (3 - len(r.center))
        ball = model.mesh.field.add("Ball")
        model.mesh.field.setNumber(ball, "Radius", r.radius)
        model.mesh.field.setNumber(ball, "Thickness", r.transition)
        model.mesh.field.setNumber(ball, "VIn", r.size)
        model.mesh.field.setNumber(ball, "VOut", h)
        for axis, value in zip("XYZ", c, strict=True):
            model.mesh.field.setNumber(ball, f"{axis}Center", value)
        fields.append(ball)
    import gmsh

    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    if fields:
        fmin = model.mesh.field.add("Min")
        model.mesh.field.setNumbers(fmin, "FieldsList", fields)
        model.mesh.field.setAsBackgroundMesh(fmin)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)


def _classify(model, dim: int, rules: dict[str, typing.Callable[[np.ndarray], bool]]) -> dict:
    """Group the boundary entities of dimension ``dim`` by the first rule their centre satisfies."""
    groups: dict[str, list[int]] = {name: [] for name in rules}
    for _, tag in model.getEntities(dim):
        com = np.asarray(model.occ.getCenterOfMass(dim, tag))
        for name, rule in rules.items():
            if rule(com):
                groups[name].append(tag)
                break
    return groups


def _add_groups(model, dim: int, groups: dict[str, list[int]]) -> None:
    for i, (name, tags) in enumerate(groups.items(), start=1):
        if tags:
            model.addPhysicalGroup(dim, tags, i, name=name)


def box(
    comm: MPI.Comm,
    lower: Sequence[float],
    upper: Sequence[float],
    n: Sequence[int] | None = None,
    *,
    h: float | None = None,
    refinements: Sequence[Refinement] = (),
    order: int = 1,
) -> TaggedMesh:
    """A 2D rectangle or 3D box of triangles/tetrahedra.

    With ``n`` (cells per direction) the mesh is structured (transfinite); with ``h`` it is
    unstructured with background size ``h`` and optional :class:`Refinement` balls.

    Boundary names: ``left``/``right`` (x), ``bottom``/``top`` (y) in 2D;
    ``left``/``right`` (x), ``front``/``back`` (y), ``bottom``/``top`` (z) in 3D. The domain is
    ``fluid``.
    """
    gdim = len(lower)
    if gdim not in (2, 3) or len(upper) != gdim:
        raise InputError(f"box: lower and upper need 2 or 3 coordinates each, got {lower}, {upper}")
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if np.any(hi <= lo):
        raise InputError(f"box: upper {list(hi)} must exceed lower {list(lo)} in every direction")
    if (n is None) == (h is None):
        raise InputError("box: give exactly one of n (structured) or h (unstructured)")
    failure: list[str] = []  # what went wrong on the rank that meshes
    with _gmsh_model(comm, "box") as model:
        if model is not None:
            with _root_errors(failure):
                ext = hi - lo
                if gdim == 2:
                    model.occ.addRectangle(lo[0], lo[1], 0.0, ext[0], ext[1])
                else:
                    model.occ.addBox(*lo, *ext)
                model.occ.synchronize()
                tol = 1e-8 * float(ext.max())
                if gdim == 2:
                    names = {"left": (0, lo[0]), "right": (0, hi[0]), "bottom": (1, lo[1]),
                             "top": (1, hi[1])}
                else:
                    names = {"left": (0, lo[0]), "right": (0, hi[0]), "front": (1, lo[1]),
                             "back": (1, hi[1]), "bottom": (2, lo[2]), "top": (2, hi[2])}
                rules = {k: (lambda c, a=a, v=v: abs(c[a] - v) < tol)
                         for k, (a, v) in names.items()}
                groups = _classify(model, gdim - 1, rules)
                _add_groups(model, gdim - 1, groups)
                model.addPhysicalGroup(gdim, [t for _, t in model.getEntities(gdim)], 1,
                                       name="fluid")
                if n is not None:
                    if len(n) != gdim:
                        raise InputError(f"box: n needs {gdim} entries, got {list(n)}")
                    for _, tag in model.getEntities(1):
                        xmin, ymin, zmin, xmax, ymax, zmax = model.getBoundingBox(1, tag)
                        span = np.array([xmax - xmin, ymax - ymin, zmax - zmin])
                        axis = int(np.argmax(span))
                        model.mesh.setTransfiniteCurve(tag, int(n[axis]) + 1)
                    for _, tag in model.getEntities(2):
                        model.mesh.setTransfiniteSurface(tag)
                    if gdim == 3:
                        for _, tag in model.getEntities(3):
                            model.mesh.setTransfiniteVolume(tag)
                else:
                    _size_field(model, float(h), refinements)
                model.mesh.generate(gdim)
                model.mesh.setOrder(order)
        _agree(comm, failure)
        return _to_mesh(comm, model, gdim, "box")


def dfg_channel_2d(
    comm: MPI.Comm,
    h: float = 0.02,
    h_cylinder: float | None = None,
    *,
    length: float = 2.2,
    height: float = 0.41,
    center: Sequence[float] = (0.2, 0.2),
    radius: float = 0.05,
    order: int = 1,
) -> TaggedMesh:
    """The DFG 2D benchmark channel with a cylinder (Schäfer & Turek 1996).

    Boundary names: ``inlet`` (x = 0), ``outlet`` (x = length), ``walls`` (y = 0 and
    y = height), ``cylinder``. The mesh size is ``h_cylinder`` on the cylinder (default
    ``h / 4``), growing to ``h`` four radii away.
    """
    h_cyl = h / DFG_CYLINDER_REFINEMENT[2] if h_cylinder is None else h_cylinder
    failure: list[str] = []  # what went wrong on the rank that meshes
    with _gmsh_model(comm, "dfg2d") as model:
        if model is not None:
            with _root_errors(failure):
                rect = model.occ.addRectangle(0.0, 0.0, 0.0, length, height)
                disk = model.occ.addDisk(center[0], center[1], 0.0, radius, radius)
                model.occ.cut([(2, rect)], [(2, disk)])
                model.occ.synchronize()
                tol = 1e-6
                rules = {
                    "inlet": lambda c: abs(c[0]) < tol,
                    "outlet": lambda c: abs(c[0] - length) < tol,
                    "walls": lambda c: abs(c[1]) < tol or abs(c[1] - height) < tol,
                    "cylinder": lambda c: True,
                }
                groups = _classify(model, 1, rules)
                _add_groups(model, 1, groups)
                model.addPhysicalGroup(2, [t for _, t in model.getEntities(2)], 1, name="fluid")
                _size_field(model, h, (),
                            distance_to=(1, groups["cylinder"], h_cyl, 0.0, 4 * radius))
                model.mesh.generate(2)
                model.mesh.setOrder(order)
        _agree(comm, failure)
        return _to_mesh(comm, model, 2, "dfg_channel_2d")


def dfg_channel_3d(
    comm: MPI.Comm,
    h: float = 0.05,
    h_cylinder: float | None = None,
    *,
    length: float = 2.5,
    height: float = 0.41,
    center: Sequence[float] = (0.5, 0.2),
    radius: float = 0.05,
    order: int = 1,
) -> TaggedMesh:
    """The DFG 3D benchmark channel (3D-1Z) with a cylinder along z.

    Boundary names: ``inlet`` (x = 0), ``outlet`` (x = length), ``walls`` (the four channel
    walls), ``cylinder``.
    """
    h_cyl = h / DFG_CYLINDER_REFINEMENT[3] if h_cylinder is None else h_cylinder
    failure: list[str] = []  # what went wrong on the rank that meshes
    with _gmsh_model(comm, "dfg3d") as model:
        if model is not None:
            with _root_errors(failure):
                channel = model.occ.addBox(0.0, 0.0, 0.0, length, height, height)
                cyl = model.occ.addCylinder(center[0], center[1], 0.0, 0.0, 0.0, height, radius)
                model.occ.cut([(3, channel)], [(3, cyl)])
                model.occ.synchronize()
                tol = 1e-6
                rules = {
                    "inlet": lambda c: abs(c[0]) < tol,
                    "outlet": lambda c: abs(c[0] - length) < tol,
                    "cylinder": lambda c: (np.hypot(c[0] - center[0], c[1] - center[1])
                                           < radius + tol and abs(c[2] - height / 2) < tol),
                    "walls": lambda c: True,
                }
                groups = _classify(model, 2, rules)
                _add_groups(model, 2, groups)
                model.addPhysicalGroup(3, [t for _, t in model.getEntities(3)], 1, name="fluid")
                _size_field(model, h, (),
                            distance_to=(2, groups["cylinder"], h_cyl, 0.0, 4 * radius))
                model.mesh.generate(3)
                model.mesh.setOrder(order)
        _agree(comm, failure)
        return _to_mesh(comm, model, 3, "dfg_channel_3d")


def disk(
    comm: MPI.Comm,
    radius: float,
    h: float,
    *,
    center: Sequence[float] = (0.0, 0.0),
    refinements: Sequence[Refinement] = (),
    order: int = 1,
) -> TaggedMesh:
    """A 2D disk of ``radius``. Boundary name: ``wall``."""
    return _round(comm, 2, radius, h, (*center, 0.0)[:3], refinements, order)


def ball(
    comm: MPI.Comm,
    radius: float,
    h: float,
    *,
    center: Sequence[float] = (0.0, 0.0, 0.0),
    refinements: Sequence[Refinement] = (),
    order: int = 1,
) -> TaggedMesh:
    """A 3D ball of ``radius``. Boundary name: ``wall``."""
    return _round(comm, 3, radius, h, center, refinements, order)


def _round(comm, dim, radius, h, center, refinements, order) -> TaggedMesh:
    """A disk (``dim`` 2) or a ball (3), its boundary tagged ``wall``."""
    name = "disk" if dim == 2 else "ball"
    failure: list[str] = []  # what went wrong on the rank that meshes
    with _gmsh_model(comm, name) as model:
        if model is not None:
            with _root_errors(failure):
                if dim == 2:
                    model.occ.addDisk(center[0], center[1], 0.0, radius, radius)
                else:
                    model.occ.addSphere(*center, radius)
                model.occ.synchronize()
                faces = [t for _, t in model.getEntities(dim - 1)]
                model.addPhysicalGroup(dim - 1, faces, 1, name="wall")
                model.addPhysicalGroup(dim, [t for _, t in model.getEntities(dim)], 1,
                                       name="fluid")
                _size_field(model, h, refinements)
                model.mesh.generate(dim)
                model.mesh.setOrder(order)
        _agree(comm, failure)
        return _to_mesh(comm, model, dim, name)


def tube(
    comm: MPI.Comm,
    radius: float,
    length: float,
    h: float,
    *,
    refinements: Sequence[Refinement] = (),
    order: int = 1,
) -> TaggedMesh:
    """A circular tube along z from 0 to ``length``.

    Boundary names: ``inlet`` (z = 0), ``outlet`` (z = length), ``wall``.
    """
    failure: list[str] = []  # what went wrong on the rank that meshes
    with _gmsh_model(comm, "tube") as model:
        if model is not None:
            with _root_errors(failure):
                model.occ.addCylinder(0.0, 0.0, 0.0, 0.0, 0.0, length, radius)
                model.occ.synchronize()
                tol = 1e-6 * length
                rules = {
                    "inlet": lambda c: abs(c[2]) < tol and np.hypot(c[0], c[1]) < tol,
                    "outlet": lambda c: abs(c[2] - length) < tol and np.hypot(c[0], c[1]) < tol,
                    "wall": lambda c: True,
                }
                groups = _classify(model, 2, rules)
                _add_groups(model, 2, groups)
                model.addPhysicalGroup(3, [t for _, t in model.getEntities(3)], 1, name="fluid")
                _size_field(model, h, refinements)
                model.mesh.generate(3)
                model.mesh.setOrder(order)
        _agree(comm, failure)
        return _to_mesh(comm, model, 3, "tube")


#: refining stops after this many bisection levels (a factor 2^8 = 256 in cell size)
MAX_REFINEMENT_LEVELS = 8


def mean_edges(mesh: dolfinx.mesh.Mesh, cells: np.ndarray) -> np.ndarray:
    """The mean edge length of each of ``cells``: the size :func:`refine_locally` aims at
    (marking gmsh's tetrahedra by their largest edge, ``mesh.h``, instead left the bisected
    ones at about half the asked size on average)."""
    tdim = mesh.topology.dim
    x = mesh.geometry.x[dolfinx.mesh.entities_to_geometry(mesh, tdim, cells)]
    i, j = np.triu_indices(x.shape[1], 1)
    return np.linalg.norm(x[:, i] - x[:, j], axis=2).mean(axis=1)


def _wanted_size(points: np.ndarray, extent: np.ndarray, balls: Sequence[Refinement],
                 background: float) -> np.ndarray:
    """The finest size the balls ask for anywhere within ``extent`` of each point (inf where
    none reaches): ``size`` inside the radius, growing linearly to ``background`` over
    ``transition`` (the rule of gmsh's Ball field)."""
    from scipy.spatial import cKDTree

    gdim = len(balls[0].center)
    centres = np.array([b.center for b in balls], float)
    radius, size, transition = (np.array([getattr(b, k) for b in balls], float)
                                for k in ("radius", "size", "transition"))
    wanted = np.full(len(points), np.inf)
    if not len(points):
        return wanted
    reach = float((radius + transition).max() + extent.max())
    near = cKDTree(points[:, :gdim]).sparse_distance_matrix(cKDTree(centres), reach,
                                                            output_type="ndarray")
    row, ball = near["i"], near["j"]
    gap = near["v"] - extent[row] - radius[ball]
    with np.errstate(divide="ignore", invalid="ignore"):
        grow = np.where(gap <= 0.0, 0.0, gap / transition[ball])
    local = np.where(grow <= 1.0, size[ball] + (background - size[ball]) * grow, np.inf)
    np.minimum.at(wanted, row, local)
    return wanted


class _Boundary:
    """The tagged boundary facets of a mesh, gathered on every rank, to tag the exterior
    facets of a mesh refined from it: a refined facet lies inside the facet it came from
    (refinement bisects edges; the boundary stays the base mesh's polygon)."""

    def __init__(self, domain: TaggedMesh) -> None:
        from scipy.spatial import cKDTree

        mesh, tags = domain.mesh, domain.facet_tags
        fdim = mesh.topology.dim - 1
        if tags is not None and len(tags.indices):
            corners = mesh.geometry.x[dolfinx.mesh.entities_to_geometry(
                mesh, fdim, tags.indices)]
            values = tags.values
        else:
            corners, values = np.zeros((0, fdim + 1, 3)), np.zeros(0, np.int32)
        self.corners = np.concatenate(mesh.comm.allgather(corners))
        self.values = np.concatenate(mesh.comm.allgather(np.asarray(values, np.int32)))
        extent = np.ptp(mesh.geometry.x, axis=0).max() if len(mesh.geometry.x) else 1.0
        self.tol = 1e-9 * mesh.comm.allreduce(float(extent), op=MPI.MAX)
        self.tree = cKDTree(self.corners.mean(axis=1)) if len(self.values) else None

    def _contains(self, facets: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Whether each point lies on its candidate facet (segment or triangle)."""
        c = self.corners[facets]
        a, e1 = c[:, 0], c[:, 1] - c[:, 0]
        w = points - a
        if c.shape[1] == 2:
            t = np.einsum("ij,ij->i", w, e1) / np.einsum("ij,ij->i", e1, e1)
            off = np.linalg.norm(w - t[:, None] * e1, axis=1)
            return (t >= -1e-9) & (t <= 1 + 1e-9) & (off <= self.tol)
        e2 = c[:, 2] - a
        normal = np.cross(e1, e2)
        area2 = np.einsum("ij,ij->i", normal, normal)
        off = np.abs(np.einsum("ij,ij->i", w, normal)) / np.sqrt(area2)
        b1 = np.einsum("ij,ij->i", np.cross(w, e2), normal) / area2
        b2 = np.einsum("ij,ij->i", np.cross(e1, w), normal) / area2
        return (b1 >= -1e-9) & (b2 >= -1e-9) & (b1 + b2 <= 1 + 1e-9) & (off <= self.tol)

    def tags(self, mesh: dolfinx.mesh.Mesh) -> dolfinx.mesh.MeshTags:
        """Facet tags of ``mesh``: each exterior facet takes the tag of the facet it lies on."""
        tdim = mesh.topology.dim
        fdim = tdim - 1
        mesh.topology.create_connectivity(fdim, tdim)
        facets = dolfinx.mesh.exterior_facet_indices(mesh.topology)
        value = np.full(len(facets), -1, np.int32)
        if self.tree is not None and len(facets):
            centre = mesh.geometry.x[dolfinx.mesh.entities_to_geometry(
                mesh, fdim, facets)].mean(axis=1)
            todo = np.arange(len(facets))
            k = 4 if fdim == 1 else 16
            while len(todo):
                k = min(k, len(self.values))
                _, cand = self.tree.query(centre[todo], k=k)
                cand = cand.reshape(len(todo), k)
                on = self._contains(cand.ravel(), np.repeat(centre[todo], k, axis=0))
                on = on.reshape(len(todo), k)
                hit = on.any(axis=1)
                value[todo[hit]] = self.values[cand[hit, np.argmax(on[hit], axis=1)]]
                if k == len(self.values):
                    break
                todo, k = todo[~hit], 4 * k
        keep = value >= 0
        return dolfinx.mesh.meshtags(mesh, fdim, facets[keep].astype(np.int32), value[keep])


#: refine_locally splits a cell while its mean edge exceeds this times the asked size: the
#: cells end within a factor sqrt(2) of it on either side
REFINE_TOLERANCE = math.sqrt(2.0)


def refine_locally(domain: TaggedMesh, refinements: Sequence[Refinement], *,
                   tolerance: float = REFINE_TOLERANCE,
                   max_levels: int = MAX_REFINEMENT_LEVELS) -> TaggedMesh:
    """The mesh refined by edge bisection (Plaza) where :class:`Refinement` balls ask for
    finer cells, graded back to the mesh's coarsest cells over each ball's transition.

    A cell is split while its mean edge (:func:`mean_edges`) exceeds ``tolerance`` times
    the size the balls ask for near it, so in a ball the mean edges end between about
    size / tolerance and tolerance x size (a little below for tetrahedra, whose children
    differ): a base mesh of mean edges 2^k x size ends at size after k bisections. With a
    tolerance of 1 every cell would end under the size, but a base's cells differ in size
    (gmsh's tetrahedra by a factor 2.4) and the bisected ones averaged 0.6 of it: twice the
    cells of sqrt(2) in a 3D ball. Gmsh aims at ``h`` as well, but its tetrahedra come out with mean
    edges of about 1.3 h (triangles: h). Boundary tags are carried over (a refined facet
    lies on the facet it came from: curved boundaries keep the base mesh's facets); cell
    tags only when the mesh has a single cell group. Under MPI every level is
    repartitioned.

    Args:
        domain: the mesh to refine (kept unchanged: refine the coarse base every time).
        refinements: the balls; an empty sequence returns ``domain``.
        tolerance: how much coarser than asked a cell may stay (>= 1).
        max_levels: the most bisection levels.
    """
    if not refinements:
        return domain
    mesh = domain.mesh
    comm, tdim = mesh.comm, mesh.topology.dim
    boundary = _Boundary(domain)
    own = np.arange(mesh.topology.index_map(tdim).size_local, dtype=np.int32)
    background = comm.allreduce(float(mean_edges(mesh, own).max(initial=0.0)), op=MPI.MAX)
    partitioner = (dolfinx.mesh.create_cell_partitioner(dolfinx.mesh.GhostMode.none, 2)
                   if comm.size > 1 else dolfinx.mesh.IdentityPartitionerPlaceholder())
    for _ in range(max_levels):
        cells = np.arange(mesh.topology.index_map(tdim).size_local, dtype=np.int32)
        size = mean_edges(mesh, cells)
        mid = dolfinx.mesh.compute_midpoints(mesh, tdim, cells)
        wanted = _wanted_size(mid, 0.5 * size, refinements, background)
        marked = cells[size > tolerance * wanted]
        if not comm.allreduce(len(marked), op=MPI.SUM):
            break
        mesh.topology.create_entities(1)
        edges = dolfinx.mesh.compute_incident_entities(mesh.topology, marked, tdim, 1)
        mesh = dolfinx.mesh.refine(mesh, edges, partitioner=partitioner,
                                   option=dolfinx.mesh.RefinementOption.parent_cell)[0]
    cell_tags = None
    groups = [(n, tag) for n, (d, tag) in domain.names.items() if d == tdim]
    if len(groups) == 1:
        n = mesh.topology.index_map(tdim)
        cells = np.arange(n.size_local + n.num_ghosts, dtype=np.int32)
        cell_tags = dolfinx.mesh.meshtags(mesh, tdim, cells, np.full(len(cells), groups[0][1],
                                                                     np.int32))
    return TaggedMesh(mesh, cell_tags, boundary.tags(mesh), domain.names, domain.source)


def load_msh(
    comm: MPI.Comm,
    path: str | Path,
    *,
    gdim: int | None = None,
    required: Sequence[str] = (),
) -> TaggedMesh:
    """Read a gmsh ``.msh`` file (on rank 0) with its physical groups.

    Args:
        comm: communicator to distribute the mesh over.
        path: the ``.msh`` file.
        gdim: geometric dimension; default: the model's dimension.
        required: boundary names the caller needs; all missing ones are reported at once.

    Raises:
        InputError: the file does not exist, cannot be read, or lacks a required tag.
    """
    import gmsh

    path = Path(path)
    error = None
    if comm.rank == 0 and not path.is_file():
        error = f"{path}: mesh file not found"
    error = comm.bcast(error, root=0)
    if error:
        raise InputError(error)
    with _gmsh_model(comm, "loaded") as model:
        dim = None
        if model is not None:
            try:
                gmsh.merge(str(path))
                dim = model.getDimension()
                if dim < 2 or not model.getPhysicalGroups(dim):
                    error = (f"{path}: gmsh read no {'2D or 3D cells' if dim < 2 else 'cells'} "
                             "in a physical group (a fluid mesh needs its cells in a physical "
                             "surface or volume, and its boundaries named)")
            except Exception as exc:  # gmsh raises bare Exceptions
                error = f"{path}: gmsh cannot read it ({exc})"
        error, dim = comm.bcast((error, dim), root=0)
        if error:
            raise InputError(error)
        mesh = _to_mesh(comm, model, gdim or dim, str(path))
    mesh.require(required)
    return mesh
