# SPDX-License-Identifier: MIT
"""Plan a scene before running it: build its mesh and particles, check what needs them
(output folder, particles inside the fluid, resolution, overlaps), say which models it
will build and why, and choose the time steps. ``fdcoupling check`` prints the plan."""

from __future__ import annotations

import dataclasses
import os
import tempfile
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.coupling.base import (
    DENSITY_RATIOS,
    DISTRIBUTED_COARSE_GRAININGS,
    PARTICLE_FORCES,
    PENALTY,
    SMOOTH_COARSE_GRAININGS,
    VIRTUAL_MASS_RULE,
    relaxation_time,
)
from fdcoupling.coupling.unresolved.forces import FLUID_CARRIED
from fdcoupling.errors import InputError
from fdcoupling.scene.build import build_mesh, velocity_profile
from fdcoupling.scene.sizes import check_sizes, check_steps
from fdcoupling.scene.timesteps import TimeSteps, choose_time_steps, terminal_velocity

__all__ = ["Plan", "make_plan"]

#: a penalty below this leaves more than 1 % of the slip each step: warned
WEAK_PENALTY = 100.0


@dataclasses.dataclass
class Plan:
    """What a run will build and do (``fdcoupling check`` prints :meth:`lines`), and what
    planning built already: the mesh and the particles."""

    models: list[tuple[str, str]]  # (part, what and why)
    dim: int
    dofs: int
    cells: int
    particles: int
    steps: TimeSteps
    out: Path
    domain: object = None  # the TaggedMesh, None without a fluid
    bodies: object = None  # the Particles, None without particles
    fixed: np.ndarray | None = None  # per particle at the start: held in place
    pours: list = dataclasses.field(default_factory=list)  # [group, inserted so far]
    virtual_mass: float | None = None
    following: object = None  # the FollowingMesh of domain.adapt, else None
    #: the coupling mode the run uses (auto resolved to one of the others)
    mode: str = "resolved"
    #: hybrid: per particle, resolved (True) or unresolved
    resolved: np.ndarray | None = None

    def lines(self) -> list[str]:
        out = [f"{self.dim}D scene; {self.particles} particle(s); {self.dofs} fluid dofs "
               f"on {self.cells} cells" if self.dofs else
               f"{self.dim}D scene; {self.particles} particle(s); no fluid"]
        out += [f"  {part:<9s} {why}" for part, why in self.models]
        out += ["time steps:"] + [f"  {line}" for line in self.steps.lines()]
        out.append(f"output: {self.out}")
        return out


def _fail(scene, key: str, message: str):
    raise InputError(f"{scene.source}: key {key!r}: {message}")


def check_output(scene, comm, out: Path) -> None:
    """The output folder must be creatable and writable: a folder is made and removed again
    in its nearest existing parent (permission bits say yes to root on a read-only disk)."""
    ok, reason = True, ""
    if comm.rank == 0:
        probe = out.resolve()
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir():
            ok, reason = False, f"{probe} is a file"
        else:
            try:
                os.rmdir(tempfile.mkdtemp(prefix=".fdcoupling-probe-", dir=probe))
            except OSError as err:
                ok, reason = False, f"{probe} is not writable ({err.strerror})"
    ok, reason = comm.bcast((ok, reason), root=0)
    if not ok:
        raise InputError(f"{scene.source}: key 'output.folder': cannot write the output to "
                         f"{out}: {reason}; choose another folder (--out)")


def _check_inside(scene, domain, particles, dim: int) -> None:
    """Particle centres must lie in the fluid mesh (also when no DEM wall says so)."""
    from fdcoupling.coupling.resolved.locate import points_inside

    found = points_inside(domain.mesh, particles.x)
    if not found.all():
        i = int(np.argmin(found))
        _fail(scene, "particles", f"particle {i} at {particles.x[i, :dim].tolist()} lies "
              "outside the fluid domain")


def _check_resolution(scene, domain, particles) -> None:
    from fdcoupling.coupling.base import MIN_CELLS_PER_DIAMETER
    from fdcoupling.coupling.resolved.indicator import refuse_under_resolved
    from fdcoupling.coupling.resolved.locate import local_cell_size

    p = particles
    d_min = 2 * float(p.radius.min())
    try:
        refuse_under_resolved(p.radius, local_cell_size(domain.mesh, p.x, p.radius),
                              MIN_CELLS_PER_DIAMETER, scene.data["numerics"]["forcing"])
    except InputError as err:
        _fail(scene, "domain.h", f"{err}; in a scene: domain.refine or domain.refine_path "
              f"with h <= {d_min / MIN_CELLS_PER_DIAMETER:.3g} around the particles")


def _classify(scene, domain, particles, dim: int):
    """Hybrid and auto: which particles the mesh resolves and which are unresolved
    (:func:`fdcoupling.coupling.hybrid.classify`); a particle between the two refused."""
    from fdcoupling.coupling.hybrid import classify
    from fdcoupling.coupling.resolved.locate import local_cell_size
    from fdcoupling.coupling.unresolved.fields import equivalent_cell_size

    p = particles
    adapt = scene.data["domain"]["adapt"]
    local = local_cell_size(domain.mesh, p.x, p.radius)
    if dim != 3:  # no unresolved particles in 2D: every one must be resolved
        if adapt is None:
            _check_resolution(scene, domain, p)
        return np.ones(len(p), dtype=bool), [f"{len(p)} resolved (2D: no unresolved mode)"]
    try:  # with domain.adapt on its base mesh: what it does not take is refined around
        classes = classify(2 * p.radius, local, equivalent_cell_size(domain.mesh),
                           refined=None if adapt is None else adapt["cells_per_diameter"])
    except InputError as err:
        _fail(scene, "domain.h", str(err).removeprefix("coupling: "))
    return classes.resolved, classes.lines(2 * p.radius)


def _check_held(scene, plan) -> None:
    """Fixed particles among free ones: the hybrid step holds resolved ones in place in the
    DEM (the free ones collide with them); an unresolved one has no place to be held in."""
    if plan.mode != "hybrid":
        _fail(scene, "particles.motion", f"coupling.mode = \"auto\" found every particle "
              f"{plan.mode}; fixed and free particles mix only in a hybrid scene (resolved "
              "particles held among free ones): make them all free or all fixed")
    small = plan.fixed & ~plan.resolved
    if small.any():
        _fail(scene, "particles.motion", f"{np.count_nonzero(small)} fixed particles are "
              "unresolved; among free ones only resolved particles can be held in place: "
              "refine the mesh around them, or fix every particle (a fixed bed)")
    p = plan.bodies
    if np.any(p.v[plan.fixed]) or np.any(p.omega[plan.fixed]):
        _fail(scene, "particles.velocity", "fixed particles among free ones are held at rest "
              "(the DEM puts them back every step): give them no velocity or omega")


def _check_unresolved(scene, domain, particles, dim: int, d_max: float | None = None) -> None:
    """Unresolved particles (``d_max`` the largest of them, default every particle's):
    spheres no wider than the cells allow, and a bandwidth of at least one diameter."""
    from fdcoupling.coupling.base import MAX_DIAMETER_PER_CELL, MIN_CELLS_PER_DIAMETER
    from fdcoupling.coupling.unresolved.fields import equivalent_cell_size

    if dim != 3:
        _fail(scene, "coupling.mode", "unresolved coupling needs a 3D scene (its drag "
              "closures are for spheres)")
    d_max = scene.largest_diameter() if d_max is None else d_max
    h = equivalent_cell_size(domain.mesh)
    adapt = scene.data["domain"]["adapt"]
    if d_max > MAX_DIAMETER_PER_CELL * h:
        if adapt is not None:  # the smallest cells are those refined around resolved ones
            _fail(scene, "domain.adapt.cells_per_diameter", f"the cells refined around the "
                  f"resolved particles (the smallest: h = {h:.3g} m) are too fine for the "
                  f"unresolved ones (d = {d_max:.3g} m spans {d_max / h:.2f} of them; at "
                  f"most {MAX_DIAMETER_PER_CELL:g}): lower cells_per_diameter from "
                  f"{adapt['cells_per_diameter']:g} (the forcing needs at least "
                  f"{MIN_CELLS_PER_DIAMETER:g}), or refine statically with domain.refine")
        _fail(scene, "domain.h", f"the largest particle (d = {d_max:.3g} m) spans "
              f"{d_max / h:.2f} of the smallest cells (h = {h:.3g} m); unresolved coupling "
              f"takes at most {MAX_DIAMETER_PER_CELL:g}: coarsen the mesh to h >= "
              f"{d_max / MAX_DIAMETER_PER_CELL:.3g} m, or use coupling.mode = \"resolved\" "
              f"with h <= {d_max / MIN_CELLS_PER_DIAMETER:.3g} m around the particles (or "
              "coupling.mode = \"auto\" for a mix of sizes)")
    coupling = scene.data["coupling"]
    b = coupling["bandwidth"]
    if coupling["coarse_graining"] in SMOOTH_COARSE_GRAININGS and b is not None and b < d_max:
        _fail(scene, "coupling.bandwidth", f"{b:.3g} m is smaller than the largest particle "
              f"(d = {d_max:.3g} m); give at least one diameter (6 d = {6 * d_max:.3g} m is "
              "the usual choice)")
    forces = _particle_forces(coupling)
    doubled = [f for f in forces if coupling["model"] == "B" and f in FLUID_CARRIED]
    if doubled:
        _fail(scene, "coupling.forces", f"model B's fluid carries the whole pressure gradient "
              f"and viscous stress (its particles feel drag / eps): leave "
              f"{', '.join(map(repr, doubled))} out, or set coupling.model = \"A\"")
    if ("viscous-stress" in forces
            and scene.data["numerics"]["elements"].split("/")[0] == "P1"):
        _fail(scene, "coupling.forces", "the viscous-stress force needs a P2 velocity (with "
              "P1 the stress's divergence is zero in every cell): set numerics.elements = "
              "\"P2/P1\" or leave it out")


def _particle_forces(coupling: dict) -> tuple[str, ...]:
    """The scene's forces besides drag: as given, else its model's default."""
    given = coupling["forces"]
    return PARTICLE_FORCES[coupling["model"]] if given is None else tuple(given)


def _coupling_line(scene, d_max: float) -> str:
    from fdcoupling.coupling.base import BANDWIDTH_DIAMETERS

    coupling = scene.data["coupling"]
    method = coupling["coarse_graining"]
    b = coupling["bandwidth"] or BANDWIDTH_DIAMETERS * d_max
    spread = (f", b = {b:.3g} m ({b / d_max:.3g} d)" if method in SMOOTH_COARSE_GRAININGS
              else "")
    forces = ", ".join(_particle_forces(coupling)) or "none"
    return (f"unresolved: {method} coarse graining{spread}, {coupling['drag']} drag "
            f"(semi-implicit), model {coupling['model']}, forces besides drag: {forces}, "
            "d eps/dt "
            + ("on" if coupling["fraction_rate"] else "off")
            + f", fluid fraction bounded below by {coupling['min_fluid_fraction']:g}")


def _check_overlaps(scene, particles) -> None:
    from fdcoupling.dem.neighbours import build_pairs

    p = particles
    pi, pj = build_pairs(p.x, p.radius, 0.0)
    gap = np.linalg.norm(p.x[pi] - p.x[pj], axis=1) - p.radius[pi] - p.radius[pj]
    bad = gap < -0.01 * np.minimum(p.radius[pi], p.radius[pj])
    if bad.any():
        k = int(np.argmin(gap))
        _fail(scene, "particles", f"particles {pi[k]} and {pj[k]} overlap by {-gap[k]:.3g}; "
              "place their centres at least r_i + r_j apart")


def _check_density_ratio(scene, particles) -> None:
    low, high = DENSITY_RATIOS
    ratio = particles.density / scene.data["fluid"]["density"]
    bad = (ratio < low) | (ratio > high)
    if bad.any():
        i = int(np.argmax(bad))
        _fail(scene, scene.particle_key(i).split(".positions")[0] + ".density",
              f"particle {i}'s density ratio rho_p / rho_f = {ratio[i]:.3g} is outside "
              f"{low:g} ... {high:g}, where the coupling is tested (docs/accuracy.md)")


def _check_wall_overlaps(scene, particles, dim: int) -> None:
    """No particle may start inside a DEM wall (by more than 1 % of its radius): the first
    contact force would throw it out. Triangle meshes have no inside: a centre nearer to
    one than its radius."""
    p, walls = particles, scene.walls(dim)
    if not len(p) or not len(walls):
        return
    worst = (0.01, None, None, 0.0)  # depth / radius, particle, wall, depth
    if walls.num_primitives:
        depth = p.radius[:, None] - walls.distances(p.x)
        i, k = np.unravel_index(int(np.argmax(depth / p.radius[:, None])), depth.shape)
        if depth[i, k] / p.radius[i] > worst[0]:
            worst = (depth[i, k] / p.radius[i], int(i), walls.names[k], depth[i, k])
    if len(walls.triangles):
        cp, ct, dist = walls.mesh_distances(p.x, p.radius, 0.0)
        if len(cp):
            j = int(np.argmax((p.radius[cp] - dist) / p.radius[cp]))
            ratio = (p.radius[cp[j]] - dist[j]) / p.radius[cp[j]]
            if ratio > worst[0]:
                mesh = walls.num_primitives + int(walls.triangle_info[ct[j], 0])
                worst = (ratio, int(cp[j]), walls.names[mesh], p.radius[cp[j]] - dist[j])
    _, i, name, depth = worst
    if i is not None:
        _fail(scene, scene.particle_key(i),
              f"particle {i} at {p.x[i, :dim].tolist()} (radius {p.radius[i]:g}) overlaps the "
              f"wall {name!r} by {depth:.3g} m; move it at least a radius inside the walls")


def _boundary_speed(scene, comm, domain, dim: int) -> float:
    speed = 0.0
    coords = domain.mesh.geometry.x.T
    for name, bc in scene.data["boundary"].items():
        if bc["value"] is not None:
            speed = max(speed, float(np.linalg.norm(bc["value"])))
        elif bc["expression"] is not None:
            prof = velocity_profile(scene.source, f"boundary.{name}.expression",
                                    bc["expression"], dim)
            with np.errstate(all="ignore"):
                local = float(np.max(np.linalg.norm(prof(coords, 0.0), axis=0), initial=0.0))
            local = comm.allreduce(local if np.isfinite(local) else np.inf, op=MPI.MAX)
            if not np.isfinite(local):
                _fail(scene, f"boundary.{name}.expression", f"{bc['expression']} is not finite "
                      "everywhere on the mesh at t = 0")
            speed = max(speed, local)
    if scene.data["fluid"]["initial_velocity"] is not None:
        speed = max(speed, float(np.linalg.norm(scene.data["fluid"]["initial_velocity"])))
    return speed


def _virtual_mass(scene, density: np.ndarray) -> float:
    """The scene's virtual mass, or the default for its lightest resolved particle."""
    from fdcoupling.coupling.base import auto_virtual_mass

    value = scene.data["numerics"]["virtual_mass"]
    if value is not None:
        return value
    return auto_virtual_mass(density, scene.data["fluid"]["density"])


def _fluid_line(scene, domain) -> str:
    data, numerics = scene.data, scene.data["numerics"]
    named = ", ".join(f"{n}: {bc['type']}" for n, bc in data["boundary"].items())
    rest = [n for n in domain.boundary_names if n not in data["boundary"]]
    return (f"Navier–Stokes {numerics['elements']}, incremental pressure correction (BDF2); "
            f"boundaries {named or '-'}"
            + (f"; no-slip (not named): {', '.join(rest)}" if rest else ""))


def _dem_lines(scene, n: int, dim: int) -> list[tuple[str, str]]:
    from fdcoupling.dem.system import DEM, SORT_MIN_PARTICLES
    from fdcoupling.dem.threads import check_threads

    m, numerics = scene.data["models"], scene.data["numerics"]
    on = [k for k in ("rolling", "van_der_waals", "electrostatic", "capillary", "repulsion")
          if m[k]]
    flight = numerics["free_flight"] and n <= DEM.FREE_FLIGHT_MAX_PARTICLES
    law = (f"{n} {'disks' if dim == 2 else 'spheres'}, {m['normal']} normal"
           + (" + Mindlin tangential" if m["tangential"] else "")
           + (f" + {', '.join(on)}" if on else "; no cohesion, rolling or repulsion (not "
              "asked for)"))
    if numerics["dem_engine"] == "lammps":
        where = ("; every rank keeps and couples only its own, gathered to be written "
                 "(numerics.dem_gather = false)" if not numerics["dem_gather"] else
                 ", gathered onto every rank after each fluid step (numerics.dem_gather)")
        return [("DEM", law), ("DEM engine", "LAMMPS (pair_style granular, fix wall/gran): "
                 f"the particles spread over the ranks (numerics.dem_engine){where}")]
    try:
        threads = check_threads(numerics["dem_threads"])
    except InputError as err:
        _fail(scene, "numerics.dem_threads", str(err).removeprefix("dem: "))
    every = numerics["dem_sort_interval"]
    if not every:
        order = "in the scene's order: never sorted (numerics.dem_sort_interval = 0)"
    elif n < SORT_MIN_PARTICLES:
        order = f"in the scene's order (sorted in space from {SORT_MIN_PARTICLES} particles)"
    else:
        order = f"sorted in space every {every} steps (numerics.dem_sort_interval)"
    return [("DEM", law),
            ("DEM order", f"particles {order}"),
            ("contacts", "free flight (no sub-steps, no search) while out of reach of walls "
             f"and particles ({n} particle(s))" if flight
             else "neighbour list with skin, every sub-step"),
            ("DEM threads", f"{threads} (bitwise the same trajectory on any number above one; "
             + ("numerics.dem_threads)" if numerics["dem_threads"] is not None
                else "default: OMP_NUM_THREADS, else 1)"))]


def _check_lammps(scene, plan, dim: int) -> None:
    """Refuse a scene the LAMMPS engine cannot run, naming what stands in the way."""
    from fdcoupling.dem.contact.kernels import Models
    from fdcoupling.dem.engine import LAMMPS_THREADS
    from fdcoupling.dem.lammps_engine import check_mappable, lammps_available
    from fdcoupling.dem.system import SORT_INTERVAL

    key = "numerics.dem_engine"
    if not lammps_available():
        _fail(scene, key, 'LAMMPS is not installed: pip install "fdcoupling[lammps]"')
    if scene.has_fluid and plan.mode != "unresolved":
        _fail(scene, key, f"'lammps' runs DEM-only and unresolved scenes; {plan.mode} "
              "particles need the built-in engine (torques, held particles)")
    if plan.fixed.any():
        _fail(scene, key, "'lammps' holds no particles in place; use the built-in engine")
    if scene.data["numerics"]["dem_threads"] not in (None, 1):
        _fail(scene, "numerics.dem_threads", f"{LAMMPS_THREADS} (start more ranks, or "
              "numerics.dem_engine = \"builtin\")")
    if scene.data["numerics"]["dem_sort_interval"] != SORT_INTERVAL:
        _fail(scene, "numerics.dem_sort_interval", "is the built-in engine's; LAMMPS sorts "
              f"its atoms itself (every {SORT_INTERVAL} steps): leave it out, or "
              "numerics.dem_engine = \"builtin\"")
    try:
        check_mappable(dim, Models(**scene.data["models"]), scene.walls(dim))
    except InputError as err:
        _fail(scene, key, str(err).removeprefix("dem: "))
    method = scene.data["coupling"]["coarse_graining"]
    if (not scene.data["numerics"]["dem_gather"] and plan.mode == "unresolved"
            and method not in DISTRIBUTED_COARSE_GRAININGS):
        allowed = " or ".join(DISTRIBUTED_COARSE_GRAININGS)
        _fail(scene, "numerics.dem_gather", f"false needs a coarse graining that deposits a "
              f"particle from its own cell ({allowed}); the {method} one reaches the cells "
              "of other ranks (coupling.coarse_graining)")


def _forcing_line(scene, virtual_mass: float | None, hybrid: bool = False) -> str:
    numerics = scene.data["numerics"]
    vm = ""
    if virtual_mass is not None:
        vm = (f", virtual mass {virtual_mass:.3g} rho_f V"
              + (f" (auto: {VIRTUAL_MASS_RULE}" + (" resolved" if hybrid else "") + ")"
                 if numerics["virtual_mass"] is None else "")
              + f", implicit drag {numerics['implicit_drag']:g} x Stokes"
              + (f", lubrication below {numerics['lubrication_range']:g} cell(s)"
                 + (" between resolved particles and walls (the small ones' drag "
                    "closure holds their film)" if hybrid else "")
                 if numerics["lubrication_range"] > 0 else ", no lubrication")
              + (f", strongly coupled (up to {numerics['coupling_iterations']} passes per "
                 f"step, to {numerics['coupling_tolerance']:g} of the load)"
                 if numerics["coupling_iterations"] > 1 else ""))
    return (f"{numerics['forcing']}, {numerics['indicator']} indicator"
            + (f", penalty {numerics['penalty']:g}" if numerics["forcing"] == "penalty" else
               f", {numerics['direct_iterations']} iteration(s) per step")
            + vm)


def _follow(scene, base, centres: np.ndarray, radius: np.ndarray):
    """The FollowingMesh of ``domain.adapt`` and its first mesh, around the particles at
    ``centres`` (the resolved ones)."""
    from fdcoupling.coupling.resolved.adapt import FollowingMesh

    a = scene.data["domain"]["adapt"]

    def mesher(balls):  # the scene's own domain, with the zones as size fields
        return build_mesh(scene, base.mesh.comm, balls)

    following = FollowingMesh(base, cells_per_diameter=a["cells_per_diameter"],
                              shell=a["shell"], transition=a["transition"],
                              trigger=a["trigger"],
                              mesher=mesher if scene.remesh == "gmsh" else None)
    return following, following.mesh_around(centres, radius)


def _adapt_line(following, h_min: float, cells: int, per_d: float) -> str:
    f = following
    base = f.base.mesh
    made = ("meshed anew by gmsh" if f.mesher is not None else
            f"bisected from the {base.topology.index_map(base.topology.dim).size_global} "
            "cells of the base mesh")
    return (f"dynamic refinement: d/{f.cells_per_diameter:g} to {f.shell:g} d beyond each "
            f"particle, graded over {f.transition:g} d, re-made after {f.trigger * f.shell:g} d "
            f"of motion, {made} (now {cells} cells, finest {h_min:.3g} m; inside the "
            f"particles the median cell has d / mean edge {per_d:.2f})")


def make_plan(scene, comm, out: Path) -> Plan:
    """Validate what needs the mesh and the particles, and choose the time steps."""
    from fdcoupling.dem.timestep import rayleigh_time

    data, numerics = scene.data, scene.data["numerics"]
    check_output(scene, comm, out)
    check_sizes(scene, comm)
    models, domain = [], None
    h_min, cells, dofs = None, 0, 0
    if scene.has_fluid:
        from fdcoupling.fluid.projection import count_dofs
        from fdcoupling.meshing import finest_cell_size

        domain = build_mesh(scene, comm)
        dim = domain.mesh.geometry.dim
        missing = sorted(set(data["boundary"]) - set(domain.boundary_names))
        if missing:
            _fail(scene, f"boundary.{missing[0]}", f"the domain has no boundary {missing[0]!r};"
                  f" its boundaries are {domain.boundary_names}")
        mesh = domain.mesh
        h_min = finest_cell_size(mesh)
        cells = mesh.topology.index_map(mesh.topology.dim).size_global
        dofs = count_dofs(mesh, numerics["elements"])
        models.append(("fluid", _fluid_line(scene, domain)))
    else:
        dim = scene.dim
        if dim is None:
            _fail(scene, "gravity", "a DEM-only scene on a mesh file needs gravity (its length "
                  "gives the dimension)")
        models.append(("fluid", "not built: the scene has no [fluid] section (DEM only)"))
    gravity = scene.gravity(dim)
    if len(gravity) != dim:
        _fail(scene, "gravity", f"needs {dim} components for this {dim}D scene")
    plan = Plan(models, dim, dofs, cells, 0, None, out, domain=domain)
    settling = tau = rayleigh = nu = None
    settling_label = ("terminal velocity, Schiller-Naumann" if dim == 3 else
                      "terminal velocity, cylinder drag (White)")
    if scene.has_particles:
        p, fixed = scene.particles(dim)
        # held in place (a prescribed motion), in the particles' registry: poured ones are free
        p.register("fixed", dtype=bool, fill=False)[:] = fixed
        plan.fixed = p["fixed"]
        plan.bodies, plan.particles = p, len(p)
        plan.pours = [[i, 1] for i, g in enumerate(data["particles"])
                      if g["generate"] == "poured"]
        mode = data["coupling"]["mode"] if scene.has_fluid else "resolved"
        if mode in ("hybrid", "auto"):
            plan.resolved, classes = _classify(scene, domain, p, dim)
            if mode == "auto":
                n_res = int(np.count_nonzero(plan.resolved))
                mode = ("resolved" if n_res == len(p) else "unresolved" if n_res == 0
                        else "hybrid")
            models.append(("classes", f"coupling.mode = {data['coupling']['mode']!r} -> "
                           f"{mode}: " + "; ".join(classes)))
        plan.mode = mode
        unresolved, hybrid = mode == "unresolved", mode == "hybrid"
        if scene.has_fluid and numerics["coupling_iterations"] > 1 and mode != "resolved":
            _fail(scene, "numerics.coupling_iterations", f"strong coupling is the resolved "
                  f"mode's; this scene's mode is {mode} (its drag is semi-implicit already): "
                  "leave it at 1")
        if plan.fixed.any() and not plan.fixed.all():
            _check_held(scene, plan)
        if numerics["dem_engine"] == "lammps" and not plan.fixed.all():
            _check_lammps(scene, plan, dim)
        elif not numerics["dem_gather"]:
            _fail(scene, "numerics.dem_gather", "is the LAMMPS engine's: the built-in engine "
                  "keeps every particle on every rank (numerics.dem_engine = \"lammps\", or "
                  "leave it out)")
        # the unresolved particles' largest diameter (poured groups included)
        d_small = (2.0 * float(p.radius[~plan.resolved].max())
                   if hybrid and not plan.resolved.all() else scene.largest_diameter())
        if scene.has_fluid and data["domain"]["adapt"] is not None:
            if unresolved:
                _fail(scene, "domain.adapt", "follows resolved particles; coupling.mode = "
                      "\"auto\" found every particle unresolved (they need no fine cells): "
                      "leave domain.adapt out")
            rows = plan.resolved if hybrid else slice(None)  # refined around
            plan.following, domain = _follow(scene, domain, p.x[rows], p.radius[rows])
            plan.domain, mesh = domain, domain.mesh
            h_min = finest_cell_size(mesh)
            plan.cells = mesh.topology.index_map(mesh.topology.dim).size_global
            plan.dofs = count_dofs(mesh, numerics["elements"])
            from fdcoupling.coupling.resolved.locate import cells_per_diameter

            # what the bisection gave
            per_d = cells_per_diameter(mesh, p.x[rows], p.radius[rows])
            models.append(("adapt", _adapt_line(plan.following, h_min, plan.cells, per_d)))
        if scene.has_fluid:
            _check_density_ratio(scene, p)
            _check_inside(scene, domain, p, dim)
            if unresolved:
                _check_unresolved(scene, domain, p, dim)
            elif hybrid:  # the classification checked each particle's size
                _check_unresolved(scene, domain, p, dim, d_small)
            else:
                _check_resolution(scene, domain, p)
        _check_overlaps(scene, p)
        _check_wall_overlaps(scene, p, dim)
        if plan.fixed.all():
            models.append(("DEM", "not built: every particle is fixed (prescribed motion)"))
            speed = np.linalg.norm(p.v, axis=1) + np.linalg.norm(p.omega, axis=1) * p.radius
            settling, settling_label = float(speed.max()), "imposed particle motion"
        else:
            mats = scene.materials()
            shear = np.array([m.shear_modulus for m in mats])[p.material]
            poisson = np.array([m.poisson for m in mats])[p.material]
            rayleigh = rayleigh_time(p.radius, p.density, shear, poisson)
            models.extend(_dem_lines(scene, len(p), dim))
            if scene.has_fluid:
                fluid = data["fluid"]
                g = float(np.linalg.norm(gravity))
                settling = max(terminal_velocity(2 * r, rho, fluid["density"], fluid["viscosity"],
                                                 g, dim)
                               for r, rho in zip(p.radius, p.density, strict=True))
                tau = relaxation_time(p.radius, p.density, fluid["viscosity"])
                nu = fluid["viscosity"] / fluid["density"]
                if not unresolved:
                    plan.virtual_mass = _virtual_mass(
                        scene, p.density[plan.resolved] if hybrid else p.density)
        if scene.has_fluid and not unresolved:
            models.append(("forcing", _forcing_line(scene, plan.virtual_mass, hybrid)))
        if unresolved or hybrid:
            models.append(("coupling", _coupling_line(scene, d_small)))
    else:
        models.append(("DEM", "not built: the scene has no particles (fluid only)"))
    plan.steps = choose_time_steps(
        scene.source, numerics, h_min=h_min,
        boundary_speed=_boundary_speed(scene, comm, domain, dim) if scene.has_fluid else 0.0,
        settling_speed=settling or 0.0, tau=tau, rayleigh=rayleigh, nu=nu,
        settling_label=settling_label)
    steps = plan.steps
    check_steps(scene, steps)
    if (scene.has_fluid and scene.has_particles and plan.mode != "unresolved"
            and numerics["forcing"] == "penalty" and numerics["penalty"] < WEAK_PENALTY):
        models.append(("warning", f"numerics.penalty = {numerics['penalty']:g}: the implicit "
                       f"penalty leaves about 1/(1 + penalty) = {1 / (1 + numerics['penalty']):.1%}"
                       " of the slip inside a particle each step (default "
                       f"{PENALTY:g}; Verification: tradeoff)"))
    if (numerics["dt"] is not None and steps.dt_viscous is not None
            and numerics["dt"] > steps.dt_viscous):
        models.append(("warning", f"numerics.dt = {numerics['dt']:.4g} s gives nu dt / h_min^2 "
                       f"= {numerics['dt'] * nu / h_min**2:.3g} > 10: the coupled motion loses "
                       "accuracy there (Verification: density-ratio)"))
    return plan
