# SPDX-License-Identifier: MIT
"""Build the parts of a scene: its mesh, boundary conditions, forcing, fluid solver, DEM
and the coupled step, each from the scene's tables and only when the scene has it."""

from __future__ import annotations

import ast
from collections.abc import Sequence

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["build_coupling", "build_dem", "build_fluid", "build_mesh", "velocity_profile"]

_SAFE_NAMES = ("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh", "arctan", "pi",
               "minimum", "maximum", "where", "ones_like", "zeros_like")
#: the longest expression a scene may give, in characters and in syntax-tree nodes
MAX_EXPRESSION = 1000
_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Call, ast.Name, ast.Load, ast.Constant,
          ast.Compare, ast.BoolOp, ast.IfExp, ast.operator, ast.unaryop, ast.cmpop, ast.boolop)


class _Floats(ast.NodeTransformer):
    """Integer literals become floats: ``10**10**10`` overflows at once instead of building
    a ten-billion-digit integer."""

    def visit_Constant(self, node: ast.Constant) -> ast.Constant:
        if isinstance(node.value, int) and not isinstance(node.value, bool):
            return ast.copy_location(ast.Constant(float(node.value)), node)
        return node


def _compile(source: str, key: str, expression) -> object:
    """An expression of the allowed names and arithmetic only, compiled."""
    where = f"{source}: key {key!r}"
    if not isinstance(expression, str) or len(expression) > MAX_EXPRESSION:
        raise InputError(f"{where}: an expression must be a string of at most "
                         f"{MAX_EXPRESSION} characters")
    try:
        tree = ast.parse(expression, mode="eval")
    except SyntaxError as err:
        raise InputError(f"{where}: not a valid expression: {err.text!r}") from None
    nodes = list(ast.walk(tree))
    allowed = {"x", "y", "z", "t", *_SAFE_NAMES}
    for node in nodes:
        bad = (not isinstance(node, _NODES)
               or (isinstance(node, ast.Name) and node.id not in allowed)
               or (isinstance(node, ast.Call) and not isinstance(node.func, ast.Name))
               or (isinstance(node, ast.Constant) and not isinstance(node.value, int | float)))
        if bad:
            what = node.id if isinstance(node, ast.Name) else type(node).__name__
            raise InputError(f"{where}: {expression!r} uses {what!r}; expressions may use "
                             f"numbers, arithmetic and x, y, z, t, {', '.join(_SAFE_NAMES)}")
    if len(nodes) > MAX_EXPRESSION:
        raise InputError(f"{where}: the expression is too long ({len(nodes)} terms)")
    return compile(ast.fix_missing_locations(_Floats().visit(tree)), f"{source}:{key}", "eval")


def velocity_profile(source: str, key: str, expressions: list[str], dim: int):
    """A profile(x, t) -> (dim, n) from expression strings in x, y, z, t: arithmetic and
    the numpy functions of ``_SAFE_NAMES`` only, numbers as floats."""
    namespace = {name: getattr(np, name) for name in _SAFE_NAMES}
    codes = [_compile(source, key, e) for e in expressions]

    def profile(x, t):
        env = {**namespace, "x": x[0], "y": x[1], "z": x[2], "t": t, "__builtins__": {}}
        out = np.zeros((dim, x.shape[1]))
        with np.errstate(all="ignore"):  # no warnings from a frame without builtins
            for k, code in enumerate(codes):
                out[k] = eval(code, env)  # noqa: S307 (checked syntax tree, no builtins)
        return out

    try:
        profile(np.zeros((3, 2)), 0.0)
    except Exception as err:  # a user's expression: any error is bad input
        raise InputError(f"{source}: key {key!r}: cannot evaluate {expressions}: {err} "
                         f"(names allowed: x, y, z, t, {', '.join(_SAFE_NAMES)})") from None
    return profile


def build_mesh(scene, comm, balls: Sequence = ()):
    """The fluid mesh of the scene's ``[domain]`` (refinement balls and path included), and
    ``balls`` (:class:`~fdcoupling.meshing.Refinement`: dynamic refinement's zones) for the
    domains gmsh generates."""
    from fdcoupling import meshing

    d = scene.data["domain"]
    refinements = [meshing.Refinement(r["center"], r["radius"], r["h"], r["transition"] or 0.0)
                   for r in d["refine"]] + list(balls)
    if d["refine_path"] is not None:
        rp = d["refine_path"]
        a, b = np.asarray(rp["start"], float), np.asarray(rp["end"], float)
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / (0.8 * rp["radius"]))))
        refinements += [meshing.Refinement(a + (b - a) * s, rp["radius"], rp["h"],
                                           rp["transition"] or rp["radius"])
                        for s in np.linspace(0.0, 1.0, n + 1)]
    try:
        if d["builder"] == "box":
            return meshing.box(comm, d["lower"], d["upper"], d["n"], h=d["h"],
                               refinements=refinements)
        if d["builder"] == "disk":
            return meshing.disk(comm, d["radius"], d["h"], center=d["center"] or (0.0, 0.0),
                                refinements=refinements)
        if d["builder"] == "tube":
            return meshing.tube(comm, d["radius"], d["length"], d["h"], refinements=refinements)
        if d["builder"] in ("dfg_channel_2d", "dfg_channel_3d"):
            kwargs = {k: d[k] for k in ("h", "h_cylinder") if d[k] is not None}
            return getattr(meshing, d["builder"])(comm, **kwargs)
        return meshing.load_msh(comm, scene.path(d["file"]),
                                required=list(scene.data["boundary"]))
    except InputError as err:
        raise InputError(f"{scene.source}: [domain] {err}") from None


def _boundary_conditions(scene, domain, dim: int) -> list:
    from fdcoupling.fluid import MovingWall, NoSlip, Outflow, Slip, Velocity

    bcs = []
    for name in domain.boundary_names:
        bc = scene.data["boundary"].get(name, {"type": "no_slip"})
        if bc["type"] == "no_slip":
            bcs.append(NoSlip(name))
        elif bc["type"] == "outflow":
            bcs.append(Outflow(name, bc["backflow"]))
        elif bc["type"] == "slip":
            bcs.append(Slip(name))
        elif bc["type"] == "moving_wall":
            bcs.append(MovingWall(name, tuple(bc["value"])))
        elif bc["value"] is not None:
            value = np.asarray(bc["value"], float)
            bcs.append(Velocity(name, lambda x, t, v=value: np.tile(v[:, None], (1, x.shape[1])),
                                time_dependent=False))
        else:
            prof = velocity_profile(scene.source, f"boundary.{name}.expression",
                                    bc["expression"], dim)
            bcs.append(Velocity(name, prof, time_dependent=any(
                "t" in _compile(scene.source, f"boundary.{name}.expression", e).co_names
                for e in bc["expression"])))
    return bcs


def build_fluid(scene, comm, domain, dim: int, dt: float, velocity_scale: float,
                mode: str = "resolved", diameter: float | None = None):
    """The forcing (resolved and hybrid), the phase fields (unresolved and hybrid; made for
    particles up to ``diameter``, default the scene's largest) and the fluid solver, for the
    coupling ``mode`` (the plan's; None for what a mode or a scene without particles does
    not have): the penalty forcing and the phase fields are made first (they add terms to
    the momentum equation), the direct forcing after (it corrects the solver's tentative
    velocity)."""
    from fdcoupling.coupling import DirectForcing, PenaltyForcing
    from fdcoupling.fluid import ProjectionSolver, SolverOptions

    numerics, fluid, coupling = (scene.data[k] for k in ("numerics", "fluid", "coupling"))
    forcing = fields = averaging = None
    unresolved = scene.has_particles and mode == "unresolved"
    if scene.has_particles and mode in ("unresolved", "hybrid"):
        from fdcoupling.coupling import PhaseFields

        fields = PhaseFields(domain.mesh, diameter or scene.largest_diameter(),
                             coarse_graining=coupling["coarse_graining"],
                             bandwidth=coupling["bandwidth"],
                             fraction_rate=coupling["fraction_rate"],
                             min_fluid_fraction=coupling["min_fluid_fraction"],
                             model=coupling["model"],
                             distributed=unresolved and not numerics["dem_gather"])
        averaging = fields.volume_averaging
    if scene.has_particles and not unresolved and numerics["forcing"] == "penalty":
        forcing = PenaltyForcing(domain.mesh, indicator=numerics["indicator"],
                                 width=numerics["smoothing_width"],
                                 quadrature_degree=numerics["quadrature_degree"],
                                 penalty=numerics["penalty"])
    # gravity acts on the particles (net of buoyancy, in the DEM); in the fluid it would
    # only add the hydrostatic pressure, so it is left out
    options = SolverOptions.default(dim, parallel=comm.size > 1).with_tolerance(
        numerics["solver_rtol"])
    solver = ProjectionSolver(
        domain, _boundary_conditions(scene, domain, dim), density=fluid["density"],
        viscosity=fluid["viscosity"], dt=dt, elements=numerics["elements"], options=options,
        extra_terms=forcing.terms if forcing is not None else None,
        max_velocity=100.0 * velocity_scale, volume_averaging=averaging,
        grad_div=numerics["grad_div"])
    if scene.has_particles and not unresolved and numerics["forcing"] == "direct":
        forcing = DirectForcing(solver, indicator=numerics["indicator"],
                                width=numerics["smoothing_width"],
                                iterations=numerics["direct_iterations"])
    if fluid["initial_velocity"] is not None:
        u0 = np.asarray(fluid["initial_velocity"], float)
        solver.set_initial(lambda x: np.tile(u0[:, None], (1, x.shape[1])))
    return forcing, fields, solver


def build_dem(comm, scene, particles, dim: int, dt_dem: float):
    """The DEM of the scene's free particles, walls, materials and laws, on the scene's
    engine (LAMMPS spreads them over the ranks of ``comm``)."""
    from fdcoupling.dem import Interactions, Models
    from fdcoupling.dem.engine import make_dem

    data, numerics = scene.data, scene.data["numerics"]
    fluid_density = data["fluid"]["density"] if scene.has_fluid else None
    common = dict(walls=scene.walls(dim), gravity=scene.gravity(dim),
                  models=Models(**data["models"]), dt=dt_dem,
                  allow_large_dt=numerics["force_dt"], skin=numerics["dem_skin"],
                  fluid_density=fluid_density)
    if numerics["dem_engine"] == "lammps":
        return make_dem(comm, "lammps", particles, scene.materials(), **common,
                        gather=numerics["dem_gather"])
    return make_dem(comm, "builtin", particles, scene.materials(), **common,
                    interactions=Interactions(**data["interactions"]),
                    free_flight=numerics["free_flight"], threads=numerics["dem_threads"],
                    sort_interval=numerics["dem_sort_interval"])


def build_coupling(scene, solver, dem, forcing, fields, virtual_mass: float, *,
                   mode: str = "resolved", resolved=None, particles=None):
    """The coupled step of fluid and DEM for the plan's ``mode``: through the forcing
    (resolved), the phase fields (unresolved; with fixed particles, ``dem`` None, the step
    with ``particles`` held) or both (hybrid, ``resolved`` saying which particle is, the
    ``particles``' registry ``fixed`` which are held)."""
    from fdcoupling.coupling import CoupledStep, UnresolvedStep

    numerics, coupling = scene.data["numerics"], scene.data["coupling"]
    if mode == "unresolved":
        return UnresolvedStep(solver, dem, fields, drag=coupling["drag"],
                              forces=coupling["forces"],
                              particles=particles if dem is None else None)
    if mode == "hybrid":
        from fdcoupling.coupling.hybrid import HybridStep

        held = particles["fixed"] if dem is not None else None
        return HybridStep(solver, dem, forcing, fields, resolved=resolved, held=held,
                          drag=coupling["drag"], forces=coupling["forces"],
                          virtual_mass=virtual_mass, implicit_drag=numerics["implicit_drag"],
                          lubrication_range=numerics["lubrication_range"],
                          lubrication_min_gap=numerics["lubrication_min_gap"],
                          particles=particles if dem is None else None)
    return CoupledStep(solver, dem, forcing, virtual_mass=virtual_mass,
                       implicit_drag=numerics["implicit_drag"],
                       lubrication_range=numerics["lubrication_range"],
                       lubrication_min_gap=numerics["lubrication_min_gap"],
                       coupling_iterations=numerics["coupling_iterations"],
                       coupling_tolerance=numerics["coupling_tolerance"])
