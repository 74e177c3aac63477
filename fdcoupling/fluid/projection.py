# SPDX-License-Identifier: MIT
"""Incompressible Navier–Stokes by incremental pressure correction (Guermond, Minev &
Shen 2006; docs/method.md, "Fluid").

Per time step, with BDF2 coefficients (a0, a1, a2) = (3/2, -2, 1/2) (BDF1 on a first step
without history) and the extrapolated velocity u_e = 2 u^n - u^{n-1}:

1. tentative velocity u* (semi-implicit, skew-symmetric convection, old pressure):
   rho (a0 u* + a1 u^n + a2 u^{n-1}) / dt + rho (u_e . grad) u* + rho/2 (div u_e) u*
   - mu lap u* = -grad p^n + f, with the velocity boundary conditions (on an outflow
   where u_e . n < 0 the backflow term -beta rho (u_e . n)_- u*, fluid.boundary);
2. the *pre-projection hooks* run: this is where a fictitious-domain correction of u*
   (forcing by particles) plugs in; the solver itself knows nothing about particles;
3. pressure increment: lap phi = (a0 rho / dt) div u*, phi = 0 on outflow boundaries
   (a constant null space when there is none);
4. velocity correction u^{n+1} = u* - dt / (a0 rho) grad phi (an L2 projection with the
   mass matrix) and p^{n+1} = p^n + phi.

With volume averaging and an implicit drag beta, steps 3 and 4 use the mobility
eps / (a0 rho eps / dt + beta) in place of dt / (a0 rho) (model B: 1 / (a0 rho eps / dt +
beta), its pressure acts on the fluid whole): the increment then carries the drag as the
tentative solve did (as PISO's 1/A does in the peers' solvers).

The mass, viscous and Poisson matrices are assembled once (again only when dt or the BDF
order changes); only the convection matrix is assembled every step (with volume
averaging the whole momentum matrix, and the Poisson matrix when the fraction changes).
The Poisson solver (CG + GAMG) keeps its preconditioner for the whole run.
"""

from __future__ import annotations

import typing
from collections.abc import Callable, Sequence

import numpy as np

from fdcoupling._dolfinx import MPI, PETSc, dolfinx, ufl
from fdcoupling.errors import InputError, SimulationError
from fdcoupling.fluid.boundary import (
    SLIP_PENALTY,
    BoundaryCondition,
    MovingWall,
    NoSlip,
    Outflow,
    Slip,
    Velocity,
)
from fdcoupling.fluid.components import ComponentSystems
from fdcoupling.fluid.options import (
    ELEMENT_PAIRS,
    ELEMENTS,
    GRAD_DIV,
    VANS_MODEL,
    VANS_MODELS,
    SolverOptions,
)
from fdcoupling.fluid.spd import solve
from fdcoupling.fluid.transfer import interpolate_onto
from fdcoupling.meshing import TaggedMesh, cell_sizes

__all__ = ["ELEMENT_PAIRS", "ProjectionSolver", "SolverOptions", "VolumeAveraging",
           "count_dofs"]


_fem = dolfinx.fem
_petsc = dolfinx.fem.petsc
#: the PETSc type of the velocity matrices
_BLOCKED = "baij"
#: iterations of one momentum solve (per component where split) above which ILU(0) is
#: taken to stall and the run goes on with ILU(1) (ten Cate's sphere: about 22)
STALL_ITERATIONS = 100
#: the fields of the state (checkpoints)
_STATE = ("u", "u_n", "u_nm1", "p")


class VolumeAveraging(typing.NamedTuple):
    """The volume-averaged Navier–Stokes terms (VANS; Zhou, Kuang, Chu & Yu 2010, J. Fluid
    Mech. 661:482): the fluid occupies the fraction ``fraction`` (eps, in (0, 1]) of space,

        model A: rho eps (du/dt + u . grad u) = -eps grad p + div(eps mu grad u) - beta u + m + f,
        model B: rho eps (du/dt + u . grad u) = -grad p + div(mu grad u) - beta u + m + f,
        d eps / dt + div(eps u) = 0,

    with the exchange coefficient ``exchange`` (beta, drag per slip velocity and volume,
    taken implicitly; in model B the coupling's, which holds its 1 / eps), the
    ``exchange_momentum`` m = beta v_s the particles' motion gives (v_s their velocity;
    None: particles at rest) and ``rate`` the d eps / dt of the continuity constraint
    (None: left out). Each is a DOLFINx Function (or UFL expression) the coupling updates;
    after changing ``fraction``, call :meth:`ProjectionSolver.update_fluid_fraction`.
    ``model`` is ``"A"`` or ``"B"`` (:data:`~fdcoupling.fluid.options.VANS_MODELS`).
    """

    fraction: typing.Any
    rate: typing.Any = None
    exchange: typing.Any = None
    exchange_momentum: typing.Any = None
    model: str = VANS_MODEL


def _normal_axis(mesh, facets: np.ndarray) -> int | None:
    """The axis a boundary's facets are all normal to (all ranks), else None."""
    gdim, fdim = mesh.geometry.dim, mesh.topology.dim - 1
    aligned = np.ones(gdim)  # per axis: the smallest |n_k| over the facets (1: all normal)
    if len(facets):
        vertices = dolfinx.mesh.entities_to_geometry(mesh, fdim, facets)
        x = mesh.geometry.x[vertices][:, :, :gdim]
        if gdim == 3:
            normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        else:
            edge = x[:, 1] - x[:, 0]
            normal = np.column_stack([-edge[:, 1], edge[:, 0]])
        aligned = np.ascontiguousarray(
            np.abs(normal / np.linalg.norm(normal, axis=1)[:, None]).min(axis=0))
    mesh.comm.Allreduce(MPI.IN_PLACE, aligned, op=MPI.MIN)
    axis = int(np.argmax(aligned))
    return axis if aligned[axis] >= 1.0 - 1e-8 else None


def _wall_normals(V: _fem.FunctionSpace, ds, tags: Sequence[int]) -> _fem.Function:
    """The unit normal of the walls ``tags`` at their nodes, continuous along them, in the
    velocity space ``V``: at each vertex the mean of its facets' normals, weighted by P1's
    share of their area (Engelman, Sani & Gresho 1982), then interpolated to ``V``'s
    nodes and normalised again. The facets' own normals jump from facet to facet of a
    faceted curved wall, and a velocity asked to be tangent to all of them at a node
    where they meet has to stop there (a plug flow through a tube would lock)."""
    mesh = V.mesh
    gdim = mesh.geometry.dim
    n = ufl.FacetNormal(mesh)
    V1 = _fem.functionspace(mesh, ("Lagrange", 1, (gdim,)))
    w = ufl.TestFunction(V1)
    b = _fem.assemble_vector(_fem.form(sum(ufl.dot(n, w) * ds(tag) for tag in tags)))
    b.scatter_reverse(dolfinx.la.InsertMode.add)
    b.scatter_forward()
    normal = _fem.Function(V1)
    normal.x.array[:] = b.array
    normal_V = _fem.Function(V)
    normal_V.interpolate(normal)
    values = normal_V.x.array.reshape(-1, gdim)
    length = np.linalg.norm(values, axis=1)
    on_wall = length > 0.0
    values[on_wall] /= length[on_wall, None]
    return normal_V


def count_dofs(mesh: dolfinx.mesh.Mesh, elements: str = ELEMENTS) -> int:
    """Global number of velocity plus pressure dofs of the pair ``elements`` on ``mesh``
    (without building a solver)."""
    k_u, k_p = ELEMENT_PAIRS[elements]
    gdim = mesh.geometry.dim
    spaces = (_fem.functionspace(mesh, ("Lagrange", k_u, (gdim,))),
              _fem.functionspace(mesh, ("Lagrange", k_p)))
    return sum(S.dofmap.index_map.size_global * S.dofmap.index_map_bs for S in spaces)


def _ksp(comm: MPI.Comm, A: PETSc.Mat, prefix: str, options: dict) -> PETSc.KSP:
    ksp = PETSc.KSP().create(comm)
    ksp.setOperators(A)
    ksp.setOptionsPrefix(prefix)
    opts = PETSc.Options()
    for key, value in options.items():
        opts[f"{prefix}{key}"] = value
    ksp.setFromOptions()
    return ksp


def _forget_options(prefix: str, options: dict) -> None:
    """Remove a solver's options from PETSc's database (after its first solve: the
    preconditioner reads its sub-options, e.g. block Jacobi's sub-PC or GAMG's levels,
    only when it is set up)."""
    opts = PETSc.Options()
    for key in options:
        if opts.hasName(f"{prefix}{key}"):
            del opts[f"{prefix}{key}"]


#: A pre-projection hook: called with the solver after u* is computed, may change u*.
Hook = Callable[["ProjectionSolver"], None]
#: Extra momentum terms: ``extra(u, v) -> (a, L)`` with UFL forms (either may be None);
#: marked with :func:`~fdcoupling.fluid.components.componentwise` when ``a`` acts on each
#: velocity component alike (then solved per component).
ExtraTerms = Callable[[ufl.Argument, ufl.Argument], tuple[typing.Any, typing.Any]]


class ProjectionSolver:
    """Incremental pressure-correction Navier–Stokes solver on a tagged mesh.

    Args:
        domain: mesh with named boundaries.
        bcs: boundary conditions by boundary name.
        density: fluid density rho (> 0).
        viscosity: dynamic viscosity mu (> 0).
        dt: time step (> 0).
        elements: ``"P2/P1"`` (Taylor–Hood, default) or ``"P1/P1"``.
        body_force: a constant force density (per volume) or a UFL expression.
        extra_terms: optional additional momentum terms ``extra(u, v) -> (a, L)``, e.g. an
            implicit penalty; ``a`` is re-assembled every step with the convection, so its
            coefficients may change between steps (:data:`ExtraTerms`: mark them
            componentwise where they are, else the momentum system is solved whole).
        options: PETSc options of the three solves (default: :meth:`SolverOptions.default`).
        petsc_options_prefix: unique prefix of this solver's PETSc objects.
        max_velocity: stop with an error when max ``|u|`` exceeds this (blow-up detection).
        volume_averaging: the volume-averaged equations (unresolved particles); None: the
            plain incompressible equations.
        grad_div: the grad-div stabilisation gamma (Pa s): gamma (div(eps u*), div(eps v))
            in the tentative solve pulls u* toward the continuity constraint (with volume
            averaging its d eps / dt too), so the projection has less to remove.
    """

    def __init__(
        self,
        domain: TaggedMesh,
        bcs: Sequence[BoundaryCondition],
        *,
        density: float,
        viscosity: float,
        dt: float,
        elements: str = ELEMENTS,
        body_force: Sequence[float] | typing.Any | None = None,
        extra_terms: ExtraTerms | None = None,
        options: SolverOptions | None = None,
        petsc_options_prefix: str = "fdc_ns_",
        max_velocity: float | None = None,
        volume_averaging: VolumeAveraging | None = None,
        grad_div: float = GRAD_DIV,
    ) -> None:
        for name, value in (("density", density), ("viscosity", viscosity), ("dt", dt)):
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"fluid: {name} must be a positive number, got {value}")
        if not (np.isfinite(grad_div) and grad_div >= 0):
            raise InputError(f"fluid: grad_div must be a number >= 0, got {grad_div}")
        if volume_averaging is not None and volume_averaging.model not in VANS_MODELS:
            raise InputError(f"fluid: the volume-averaging model must be one of "
                             f"{list(VANS_MODELS)}, got {volume_averaging.model!r}")
        if elements not in ELEMENT_PAIRS:
            raise InputError(f"fluid: elements must be one of {list(ELEMENT_PAIRS)}, "
                             f"got {elements!r}")
        self.domain = domain
        mesh = self.mesh = domain.mesh
        self.comm = mesh.comm
        gdim = self.gdim = mesh.geometry.dim
        fdim = mesh.topology.dim - 1
        mesh.topology.create_connectivity(fdim, mesh.topology.dim)
        domain.require([bc.boundary for bc in bcs])
        self.elements = elements
        k_u, k_p = ELEMENT_PAIRS[elements]
        self.V = _fem.functionspace(mesh, ("Lagrange", k_u, (gdim,)))
        self.Q = _fem.functionspace(mesh, ("Lagrange", k_p))
        self.density, self.viscosity = float(density), float(viscosity)
        self.max_velocity = max_velocity
        self.t = 0.0
        self.step_count = 0
        self.pre_projection_hooks: list[Hook] = []
        self._history = False  # True once u^{n-1} is meaningful (BDF2 possible)

        V, Q = self.V, self.Q
        self.u = _fem.Function(V, name="velocity")  # u^{n+1} after a step
        self.u_n = _fem.Function(V)
        self.u_nm1 = _fem.Function(V)
        self.u_star = _fem.Function(V, name="tentative_velocity")
        #: what :meth:`repeat_tentative` adds to the tentative velocity as a source
        self.tentative_increment = _fem.Function(V)
        self.u_ext = _fem.Function(V)
        self.p = _fem.Function(Q, name="pressure")
        self.phi = _fem.Function(Q)

        self._dt = _fem.Constant(mesh, PETSc.ScalarType(dt))
        self._a = [_fem.Constant(mesh, PETSc.ScalarType(c)) for c in (1.0, -1.0, 0.0)]
        rho = _fem.Constant(mesh, PETSc.ScalarType(density))
        mu = _fem.Constant(mesh, PETSc.ScalarType(viscosity))
        if body_force is None:
            f = _fem.Constant(mesh, np.zeros(gdim, dtype=PETSc.ScalarType))
        elif isinstance(body_force, (list, tuple, np.ndarray)):
            f = _fem.Constant(mesh, np.asarray(body_force, dtype=PETSc.ScalarType))
        else:
            f = body_force
        self.body_force = f

        # Boundary conditions
        self._velocity_bcs: list = []
        self._profiles: list[tuple[_fem.Function, Callable]] = []
        lifted: list[np.ndarray] = []  # the dofs of conditions that may be nonzero
        pressure_bcs = []
        backflow: list[tuple[int, float]] = []  # (facet tag, beta) of the outflows
        weak_slips: list[int] = []  # facet tags of the slip walls not normal to an axis
        #: boundaries with weak terms of their own (boundary_force's residual lacks them)
        self._weak_boundaries: set[str] = set()
        for bc in bcs:
            facets = domain.facets(bc.boundary)
            if isinstance(bc, Outflow):
                if not (np.isfinite(bc.backflow) and bc.backflow >= 0):
                    raise InputError(f"fluid: Outflow {bc.boundary!r}: backflow must be a "
                                     f"number >= 0, got {bc.backflow}")
                dofs = _fem.locate_dofs_topological(Q, fdim, facets)
                pressure_bcs.append(_fem.dirichletbc(PETSc.ScalarType(0), dofs, Q))
                if bc.backflow > 0:
                    backflow.append((domain.facet_tag(bc.boundary), float(bc.backflow)))
                    self._weak_boundaries.add(bc.boundary)
                continue
            if isinstance(bc, Slip):
                axis = _normal_axis(mesh, facets)
                if axis is None:  # curved or oblique: weakly (Nitsche)
                    weak_slips.append(domain.facet_tag(bc.boundary))
                    self._weak_boundaries.add(bc.boundary)
                    continue
                dofs = _fem.locate_dofs_topological(V.sub(axis), fdim, facets)
                self._velocity_bcs.append(_fem.dirichletbc(PETSc.ScalarType(0), dofs,
                                                           V.sub(axis)))
                continue
            dofs = _fem.locate_dofs_topological(V, fdim, facets)
            g = _fem.Function(V)
            if isinstance(bc, MovingWall):
                value = np.asarray(bc.velocity, dtype=float)
                if value.shape != (gdim,):
                    raise InputError(f"fluid: MovingWall {bc.boundary!r} needs {gdim} components")
                g.interpolate(lambda x, v=value: np.tile(v[:, None], (1, x.shape[1])))
            elif isinstance(bc, Velocity):
                g.interpolate(lambda x, prof=bc.profile: prof(x, 0.0))
                if bc.time_dependent:
                    self._profiles.append((g, bc.profile))
            elif not isinstance(bc, NoSlip):
                raise InputError(f"fluid: unknown boundary condition {bc!r}")
            if not isinstance(bc, NoSlip):
                lifted.append(dofs)
            self._velocity_bcs.append(_fem.dirichletbc(g, dofs))
        self._pressure_bcs = pressure_bcs  # all zero: no lifting
        # The lifting b -= A g needs only the dofs whose value may be nonzero (inflow,
        # moving walls): the others add A_ij 0. One condition on those dofs, holding the
        # values all conditions give them in order (the last wins, as in set_bc), keeps the
        # lifting off the cells that touch only no-slip or slip walls (most cells of a thin
        # column).
        self._lift_values = _fem.Function(V)
        self._lifting = ([_fem.dirichletbc(self._lift_values, np.unique(np.concatenate(lifted)))]
                         if lifted else [])

        # Forms
        u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
        phi, q = ufl.TrialFunction(Q), ufl.TestFunction(Q)
        a0, a1, a2 = self._a
        dt_ = self._dt
        dx = ufl.dx
        extra_a, extra_L = extra_terms(u, v) if extra_terms is not None else (None, None)
        ue = self.u_ext
        self.volume_averaging = va = volume_averaging
        n = ufl.FacetNormal(mesh)
        ds = ufl.Measure("ds", domain=mesh, subdomain_data=domain.facet_tags)
        eps_b = va.fraction if va is not None else 1.0

        def backflow_operator(u, v):
            """-beta rho eps (u_e . n)_- u . v on the outflows: the skew-symmetric
            convection's boundary flux rho/2 eps (u_e . n) |u|^2, where it brings energy
            in, taken out again (beta = 1/2: exactly; fluid.boundary.BACKFLOW)."""
            inflow = ufl.min_value(ufl.dot(ue, n), 0.0)
            return sum(-beta * rho * eps_b * inflow * ufl.inner(u, v) * ds(tag)
                       for tag, beta in backflow)
        # model A: eps grad p and div(eps tau) in the fluid; model B: grad p and div tau
        weight = eps_b if va is not None and va.model == "A" else 1.0
        h = ufl.CellDiameter(mesh)

        wall_normal = _wall_normals(V, ds, weak_slips) if weak_slips else None

        def slip_operator(u, v):
            """u . n = 0 on the slip walls not normal to an axis, weakly (Nitsche 1971):
            the viscous flux's normal part and its symmetric twin, and a penalty that
            outweighs both the viscous and the mass term of a wall cell
            (fluid.boundary.SLIP_PENALTY); n the continuous wall normal of the nodes."""
            nw = wall_normal

            def normal_flux(w):
                return weight * mu * ufl.dot(ufl.dot(ufl.grad(w), nw), nw)
            penalty = SLIP_PENALTY * (weight * mu * k_u**2 / h + rho * eps_b * h / dt_)
            return sum((penalty * ufl.dot(u, nw) * ufl.dot(v, nw)
                        - normal_flux(u) * ufl.dot(v, nw) - normal_flux(v) * ufl.dot(u, nw))
                       * ds(tag) for tag in weak_slips)
        if va is None:
            def constant_operator(u, v):
                """The momentum operator's constant part: time derivative, viscous term,
                the weak slip walls."""
                a = (a0 * rho / dt_ * ufl.inner(u, v) * dx
                     + mu * ufl.inner(ufl.grad(u), ufl.grad(v)) * dx)
                return a + slip_operator(u, v) if weak_slips else a

            def step_operator(u, v):
                """The skew-symmetric convection rho (u_e . grad) u + rho/2 div(u_e) u and
                the outflows' backflow stabilisation."""
                a = (rho * ufl.inner(ufl.dot(ufl.grad(u), ue), v) * dx
                     + 0.5 * rho * ufl.div(ue) * ufl.inner(u, v) * dx)
                return a + backflow_operator(u, v) if backflow else a

            a_const, a_conv = constant_operator(u, v), step_operator(u, v)
            L_mom = (rho / dt_ * ufl.inner(-a1 * self.u_n - a2 * self.u_nm1, v) * dx
                     + self.p * ufl.div(v) * dx + ufl.inner(f, v) * dx)
            a_p = ufl.inner(ufl.grad(phi), ufl.grad(q)) * dx
            L_p = -a0 * rho / dt_ * ufl.div(self.u_star) * q * dx
        else:
            eps = va.fraction
            constant_operator = None

            def step_operator(u, v):
                """The whole momentum operator: time derivative, viscous term, the
                skew-symmetric convection rho eps (u_e . grad) u + rho/2 div(eps u_e) u,
                the drag, the outflows' backflow stabilisation."""
                a = (a0 * rho / dt_ * eps * ufl.inner(u, v) * dx
                     + weight * mu * ufl.inner(ufl.grad(u), ufl.grad(v)) * dx
                     + rho * eps * ufl.inner(ufl.dot(ufl.grad(u), ue), v) * dx
                     + 0.5 * rho * ufl.div(eps * ue) * ufl.inner(u, v) * dx)
                if va.exchange is not None:  # the drag, implicit in u, assembled every step
                    a += va.exchange * ufl.inner(u, v) * dx
                if weak_slips:
                    a += slip_operator(u, v)
                return a + backflow_operator(u, v) if backflow else a

            a_const, a_conv = step_operator(u, v), None
            L_mom = (rho / dt_ * eps * ufl.inner(-a1 * self.u_n - a2 * self.u_nm1, v) * dx
                     + self.p * ufl.div(weight * v) * dx + ufl.inner(f, v) * dx)
            if va.exchange_momentum is not None:
                L_mom += ufl.inner(va.exchange_momentum, v) * dx
            source = ufl.div(eps * self.u_star) + (va.rate if va.rate is not None else 0)
            if va.exchange is None and va.model == "A":
                a_p = eps * ufl.inner(ufl.grad(phi), ufl.grad(q)) * dx
                L_p = -a0 * rho / dt_ * source * q * dx
            else:
                # the correction feels the drag as the tentative solve did,
                # (a0 rho eps / dt + beta) (u - u*) = -weight grad phi: with the drag left
                # out, a drag-dominated bed would gain only rho eps / (beta dt) of its
                # pressure drop per step
                beta = va.exchange if va.exchange is not None else 0.0
                mobility = weight / (a0 * rho * eps / dt_ + beta)
                a_p = eps * mobility * ufl.inner(ufl.grad(phi), ufl.grad(q)) * dx
                L_p = -source * q * dx
                correction = mobility
        if weak_slips:  # the pressure's wall term, which v . n = 0 removes on strong walls
            L_mom -= sum(weight * self.p * ufl.dot(v, n) * ds(tag) for tag in weak_slips)
        if grad_div > 0.0:  # gamma (div(eps u) + d eps/dt, div(eps v)), constant in time
            gamma = _fem.Constant(mesh, PETSc.ScalarType(grad_div))
            eps = va.fraction if va is not None else 1.0
            a_const += gamma * ufl.div(eps * u) * ufl.div(eps * v) * dx
            if va is not None and va.rate is not None:
                L_mom -= gamma * va.rate * ufl.div(eps * v) * dx
        if extra_a is not None:  # assembled with the convection, every step
            a_conv = extra_a if a_conv is None else a_conv + extra_a
        if extra_L is not None:
            L_mom += extra_L
        self._a_full = _fem.form(a_const if a_conv is None else a_const + a_conv)
        self._L_mom = _fem.form(L_mom)
        # repeat_tentative's source, compiled at its first use
        self._L_increment = (a0 * rho / dt_ * eps_b
                             * ufl.inner(self.tentative_increment, v) * dx)
        self._a_p = _fem.form(a_p)
        self._L_p = _fem.form(L_p)
        self._a_m = _fem.form(ufl.inner(u, v) * dx)
        if va is None or (va.exchange is None and va.model == "A"):
            correction = dt_ / (a0 * rho)
        self._L_c = _fem.form(ufl.inner(self.u_star, v) * dx
                              - correction * ufl.inner(ufl.grad(self.phi), v) * dx)

        # Matrices and solvers (constant ones assembled once). The velocity systems are
        # solved one component at a time where their operator acts on each alike
        # (fluid.components; always the mass matrix, the momentum matrix without grad-div
        # and with extra terms only if marked componentwise); else whole, in blocks of
        # gdim x gdim (BAIJ: the assembly inserts a block per node pair instead of gdim^2
        # values, 4x faster for P2 in 3D)
        bcu = self._velocity_bcs
        prefix = petsc_options_prefix
        options = options or SolverOptions.default(gdim, parallel=self.comm.size > 1)
        scalar = _fem.functionspace(mesh, ("Lagrange", k_u))
        fixed = self._fixed_rows(scalar)
        us, vs = ufl.TrialFunction(scalar), ufl.TestFunction(scalar)

        self._options, self._prefix = options, prefix
        self._momentum_fill = False  # True once a stalled momentum solve raised ILU(0)'s fill
        self._freed = False  # True once free_linear_algebra destroyed the matrices

        self._components = fixed is not None and grad_div == 0.0 and not weak_slips and (
            extra_a is None or getattr(extra_terms, "componentwise", False))
        if self._components:
            step = step_operator(us, vs)
            if extra_a is not None:  # its scalar form: the terms on the first component
                e0 = ufl.unit_vector(0, gdim)
                step += extra_terms(us * e0, vs * e0)[0]
            self._a_step = _fem.form(step)
            self._a_const = (None if constant_operator is None
                             else _fem.form(constant_operator(us, vs)))
            self.A = _petsc.create_matrix(self._a_step)
            self.A_const = (None if self._a_const is None
                            else _petsc.create_matrix(self._a_const))
            self._momentum = ComponentSystems(self.comm, self.A, fixed, self._momentum_ksp)
        else:
            self.A = _petsc.create_matrix(self._a_full, _BLOCKED)
            # the parts only without volume averaging (with it nothing is constant)
            self._a_step = _fem.form(a_conv) if va is None else None
            self._a_const = _fem.form(a_const) if va is None else None
            self.A_const = (None if self._a_const is None
                            else _petsc.create_matrix(self._a_const, _BLOCKED))
            self._momentum = self._momentum_ksp(self.A)
        self._assemble_constant_part()
        self.b_mom = _petsc.create_vector(V)
        self.b_p = _petsc.create_vector(Q)
        self.b_c = _petsc.create_vector(V)
        A_p = self.A_p = _petsc.assemble_matrix(self._a_p, bcs=pressure_bcs)
        A_p.assemble()
        self._nullspace = None
        if not pressure_bcs:
            self._nullspace = PETSc.NullSpace().create(constant=True, comm=self.comm)
            A_p.setNullSpace(self._nullspace)
        if fixed is not None:  # the mass matrix: once
            M = self.M = _petsc.assemble_matrix(_fem.form(ufl.inner(us, vs) * dx))
            M.assemble()
            self._correction = ComponentSystems(self.comm, M, fixed, self._correction_ksp)
            self._correction.set_values()
        else:
            M = self.M = _petsc.assemble_matrix(self._a_m, bcs=bcu)  # once (AIJ: Cholesky)
            M.assemble()
            self._correction = self._correction_ksp(M)
        self.ksp_pressure = _ksp(self.comm, A_p, f"{prefix}pressure_", options.pressure)
        self._pending_options = {name: (f"{prefix}{name}_", getattr(options, name))
                                 for name in ("momentum", "pressure", "correction")}
        self.iterations = {"momentum": 0, "pressure": 0, "correction": 0}
        #: solves whose iterative method stalled (ran out of iterations) and that LU did
        self.direct_solves = dict.fromkeys(self.iterations, 0)
        self._force_forms: dict = {}
        # what the residual of boundary_force does not hold: why it would not be the
        # consistent force (None: it is, on every boundary but those in _weak_boundaries)
        self._inconsistent_force = (
            "volume averaging" if va is not None
            else "grad-div stabilisation" if grad_div > 0.0 else None)

    # -- set-up -------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """The time step."""
        return float(self._dt.value)

    @dt.setter
    def dt(self, value: float) -> None:
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"fluid: dt must be a positive number, got {value}")
        self._dt.value = value
        self._assemble_constant_part()

    @property
    def time_coefficient(self) -> float:
        """a0 of this step's BDF formula (3/2, or 1 on a first step): a change du of
        ``u_star`` after the momentum solve is the momentum rho a0 du / dt per unit volume
        and time."""
        return float(self._a[0].value)

    @property
    def num_dofs(self) -> int:
        """Global number of velocity plus pressure degrees of freedom."""
        return sum(S.dofmap.index_map.size_global * S.dofmap.index_map_bs for S in (self.V, self.Q))

    def prescribed_velocity_dofs(self) -> np.ndarray:
        """Local velocity nodes (blocked dofs, owned and ghost) fixed by a boundary
        condition (no-slip, moving wall, inflow), as a boolean array."""
        imap = self.V.dofmap.index_map
        fixed = np.zeros(imap.size_local + imap.num_ghosts, dtype=bool)
        for bc in self._velocity_bcs:
            dofs, _ = bc.dof_indices()
            fixed[np.asarray(dofs) // self.V.dofmap.index_map_bs] = True
        return fixed

    def prescribed_velocity_cells(self) -> np.ndarray:
        """Local cells (owned and ghost) holding a velocity dof fixed by a boundary
        condition, as a boolean array."""
        return self.prescribed_velocity_dofs()[self.V.dofmap.list].any(axis=1)

    def update_fluid_fraction(self) -> None:
        """Re-assemble the pressure Poisson matrix (and its preconditioner) once the fluid
        fraction has changed (the momentum matrix is assembled whole every step)."""
        if self.volume_averaging is None:
            raise InputError("fluid: the solver has no volume averaging")
        self.A_p.zeroEntries()
        _petsc.assemble_matrix(self.A_p, self._a_p, bcs=self._pressure_bcs)
        self.A_p.assemble()
        # built afresh, as at the start: GAMG set up again over its old hierarchy gave
        # solutions that differed in the last bits between processes (same matrix and
        # right-hand side, one thread; up to 12 runs in 30), which a granular bed amplifies
        self.ksp_pressure.reset()
        self.ksp_pressure.setOperators(self.A_p)

    def _momentum_ksp(self, A: PETSc.Mat) -> PETSc.KSP:
        """A solver of (one component's) momentum matrix with the current options."""
        return _ksp(self.comm, A, f"{self._prefix}momentum_", self._options.momentum)

    def _correction_ksp(self, M: PETSc.Mat) -> PETSc.KSP:
        """A solver of (one component's) mass matrix."""
        return _ksp(self.comm, M, f"{self._prefix}correction_", self._options.correction)

    def _fixed_rows(self, scalar: _fem.FunctionSpace) -> list[np.ndarray] | None:
        """Per velocity component, this rank's owned rows (global, in the numbering of the
        scalar space ``scalar``) that the velocity conditions fix; None where the velocity
        space does not number its nodes as ``scalar`` does (all ranks)."""
        V = self.V
        index_map, bs = V.dofmap.index_map, V.dofmap.index_map_bs
        same = (np.array_equal(V.dofmap.list, scalar.dofmap.list)
                and index_map.size_local == scalar.dofmap.index_map.size_local
                and np.array_equal(index_map.ghosts, scalar.dofmap.index_map.ghosts))
        if not self.comm.allreduce(same, op=MPI.LAND):
            return None
        owned = np.concatenate([dofs[:first_ghost] for dofs, first_ghost in
                                (bc.dof_indices() for bc in self._velocity_bcs)]
                               + [np.empty(0, np.int32)])
        return [index_map.local_to_global(np.unique(owned[owned % bs == k] // bs))
                for k in range(bs)]

    def _assemble_constant_part(self) -> None:
        if self.A_const is None:  # volume averaging: assembled with the rest, every step
            return
        self.A_const.zeroEntries()
        if self._components:  # conditions applied to the sum, per component
            _petsc.assemble_matrix(self.A_const, self._a_const)
        else:
            _petsc.assemble_matrix(self.A_const, self._a_const, bcs=self._velocity_bcs,
                                   diag=1.0)
        self.A_const.assemble()

    def set_initial(self, u0=None, p0=None, u_prev=None) -> None:
        """Set the initial velocity/pressure (callables of x, or Functions).

        With ``u_prev`` (the velocity one step before t = 0) the first step is BDF2 as well.
        """
        for func, value in ((self.u, u0), (self.p, p0), (self.u_n, u_prev)):
            if value is None:
                continue
            if isinstance(value, _fem.Function):
                func.x.array[:] = value.x.array
            else:
                func.interpolate(value)
            func.x.scatter_forward()
        if u_prev is None:
            self.u_n.x.array[:] = self.u.x.array
        self._history = u_prev is not None
        self._tentative_from_flow()

    # -- the time step ------------------------------------------------------------------
    def _set_bdf(self, order: int) -> None:
        coeffs = (1.5, -2.0, 0.5) if order == 2 else (1.0, -1.0, 0.0)
        if float(self._a[0].value) != coeffs[0]:
            for c, value in zip(self._a, coeffs, strict=True):
                c.value = value
            self._assemble_constant_part()
            va = self.volume_averaging
            if va is not None and (va.exchange is not None or va.model != "A"):
                self.update_fluid_fraction()  # the mobility holds a0

    def _solve(self, name: str, b: PETSc.Vec, x: _fem.Function) -> None:
        """Solve the system ``name`` (whole or per component) into ``x``."""
        system = {"momentum": self._momentum, "pressure": self.ksp_pressure,
                  "correction": self._correction}[name]
        direct = []  # per scalar solve: done by LU
        before = self.iterations[name]
        if isinstance(system, ComponentSystems):
            system.solve(b, x.x.petsc_vec,
                         lambda ksp, bk, xk: direct.append(self._solve_one(ksp, bk, xk, name)))
        else:
            direct.append(self._solve_one(system, b, x.x.petsc_vec, name))
        self.direct_solves[name] += any(direct)
        if name in self._pending_options:  # every preconditioner of the system is set up
            _forget_options(*self._pending_options.pop(name))
        x.x.scatter_forward()
        per_solve = (self.iterations[name] - before) / len(direct)
        if name == "momentum" and per_solve > STALL_ITERATIONS:
            self._raise_momentum_fill()

    def _raise_momentum_fill(self) -> None:
        """ILU(1) instead of ILU(0) for the momentum solves from the next one on (with the
        default block-Jacobi/ILU only): many resolved particles at a few cells per
        diameter make ILU(0) stall (18 spheres at d/h = 4.2: 587 iterations per step over
        the three components, 65 with ILU(1) and 1.8x faster), while one well resolved
        sphere solves faster with ILU(0) (docs/performance.md)."""
        options = self._options.momentum
        if (self._momentum_fill or options.get("pc_type") != "bjacobi"
                or options.get("sub_pc_type") != "ilu"
                or options.get("sub_pc_factor_levels", 0) != 0):
            return
        options = {**options, "sub_pc_factor_levels": 1}
        self._options = self._options._replace(momentum=options)
        self._momentum_fill = True
        system = self._momentum
        if isinstance(system, ComponentSystems):
            system.ksps = [self._momentum_ksp(M) for M in system.matrices]
        else:
            self._momentum = self._momentum_ksp(self.A)
        self._pending_options["momentum"] = (f"{self._prefix}momentum_", options)

    def _solve_one(self, ksp: PETSc.KSP, b: PETSc.Vec, x: PETSc.Vec, name: str) -> bool:
        """One linear solve (its iterations counted); True where LU had to do it."""
        solve(ksp, b, x)  # x may have been written through numpy (fluid.spd)
        reason = ksp.getConvergedReason()
        direct = (reason == PETSc.KSP.ConvergedReason.DIVERGED_MAX_IT
                  and ksp.getType() != "preonly")
        if direct:
            # a restarted Krylov method can stall on a system it solves in a few dozen
            # iterations a step before or after (a moving resolved particle in a dense bed:
            # 50-500 iterations, once 10 000): that one solve is done by LU instead
            reason = self._solve_directly(ksp, b, x)
        if reason < 0:
            raise SimulationError(
                f"fluid: the {name} solve diverged (PETSc reason {reason}) at step "
                f"{self.step_count}, t = {self.t:.6g}; reduce dt or refine the mesh"
            )
        self.iterations[name] += ksp.getIterationNumber()
        return direct

    def _solve_directly(self, ksp: PETSc.KSP, b: PETSc.Vec, x: PETSc.Vec) -> int:
        """Solve ``ksp``'s system by MUMPS' LU (from scratch); PETSc's converged reason."""
        direct = PETSc.KSP().create(self.comm)
        direct.setOperators(*ksp.getOperators())
        direct.setType("preonly")
        direct.getPC().setType("lu")
        direct.getPC().setFactorSolverType("mumps")
        solve(direct, b, x)
        reason = direct.getConvergedReason()
        direct.destroy()
        return reason

    def step(self) -> None:
        """Advance the flow by one time step (u, p at t + dt): :meth:`tentative`, the
        pre-projection hooks, :meth:`project`."""
        self.tentative()
        for hook in self.pre_projection_hooks:
            hook(self)
        self.project()

    def tentative(self) -> None:
        """Steps 1 of the scheme: move the history on, t += dt, and solve the momentum
        equation for the tentative velocity ``u_star`` (with ``extra_terms``)."""
        if self._freed:
            raise RuntimeError("fluid: this solver's linear algebra was freed (a remeshed "
                               "run's replaced solver); step the solver that replaced it")
        # history: u^{n-1} <- u^n, u^n <- u^{n+1} (skipped on a first step set by set_initial)
        if self.step_count > 0:
            self.u_nm1.x.array[:] = self.u_n.x.array
            self.u_n.x.array[:] = self.u.x.array
            self._history = True
        elif not self._history:
            self.u_nm1.x.array[:] = self.u.x.array
        else:
            self.u_nm1.x.array[:] = self.u_n.x.array
            self.u_n.x.array[:] = self.u.x.array
        order = 2 if self._history else 1
        self._set_bdf(order)
        self.t += self.dt
        self._update_profiles()
        if order == 2:
            self.u_ext.x.array[:] = 2.0 * self.u_n.x.array - self.u_nm1.x.array
        else:
            self.u_ext.x.array[:] = self.u_n.x.array
        self._set_lift_values()
        self._assemble_momentum()
        b, bcu = self.b_mom, self._velocity_bcs
        with b.localForm() as loc:
            loc.set(0.0)
        _petsc.assemble_vector(b, self._L_mom)
        if self._lifting:
            _petsc.apply_lifting(b, [self._a_full], [self._lifting])
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        _petsc.set_bc(b, bcu)
        self._solve("momentum", b, self.u_star)

    def repeat_tentative(self) -> None:
        """Solve this step's momentum equation again with the source rho eps a0 / dt du
        added, du = :attr:`tentative_increment`: a change of ``u_star`` made after the
        momentum solve (a forcing's) then acts inside the implicit solve, where viscosity
        and drag spread it over the step as they spread every other force. The matrix and
        the right-hand side of :meth:`tentative` are kept (one more solve, one vector
        assembly)."""
        if not isinstance(self._L_increment, _fem.Form):
            self._L_increment = _fem.form(self._L_increment)
            self._b_increment = self.b_mom.duplicate()
        b = self._b_increment
        with b.localForm() as loc:
            loc.set(0.0)
        _petsc.assemble_vector(b, self._L_increment)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        b.axpy(1.0, self.b_mom)
        _petsc.set_bc(b, self._velocity_bcs)
        self._solve("momentum", b, self.u_star)

    def _assemble_momentum(self) -> None:
        """The momentum matrix of this step: the step part (all of it with volume
        averaging) assembled, the constant part added, the conditions' rows and columns
        zeroed with 1 on their diagonal."""
        A = self.A
        A.zeroEntries()
        if self._components:
            _petsc.assemble_matrix(A, self._a_step)
            A.assemble()
            if self.A_const is not None:
                A.axpy(1.0, self.A_const, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
            self._momentum.set_values()
        elif self.A_const is not None:
            _petsc.assemble_matrix(A, self._a_step, bcs=self._velocity_bcs, diag=0.0)
            A.assemble()
            A.axpy(1.0, self.A_const, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
        else:  # the fluid fraction changes every coupled step: nothing is constant
            _petsc.assemble_matrix(A, self._a_full, bcs=self._velocity_bcs, diag=1.0)
            A.assemble()

    def _update_profiles(self) -> None:
        """The time-dependent boundary values at t."""
        for g, profile in self._profiles:
            g.interpolate(lambda x, prof=profile: prof(x, self.t))

    def _set_lift_values(self) -> None:
        """The values all velocity conditions give the lifted dofs now (the last wins)."""
        if self._lifting:
            values = self._lift_values.x.array
            values[:] = 0.0
            for bc in self._velocity_bcs:
                bc.set(values)

    def _pressure_increment(self) -> None:
        """phi from div ``u_star`` (step 3)."""
        b = self.b_p
        with b.localForm() as loc:
            loc.set(0.0)
        _petsc.assemble_vector(b, self._L_p)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        if self._pressure_bcs:
            _petsc.set_bc(b, self._pressure_bcs)
        else:
            self._nullspace.remove(b)
        self._solve("pressure", b, self.phi)

    def _correct(self, target: _fem.Function) -> None:
        """``target`` = u* corrected by grad phi (step 4, a mass-matrix solve)."""
        b = self.b_c
        with b.localForm() as loc:
            loc.set(0.0)
        _petsc.assemble_vector(b, self._L_c)
        if self._lifting:
            _petsc.apply_lifting(b, [self._a_m], [self._lifting])
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        _petsc.set_bc(b, self._velocity_bcs)
        self._solve("correction", b, target)

    def project(self) -> None:
        """Steps 3 and 4: the pressure increment from div ``u_star`` (as it is now: a
        forcing may have changed it), the velocity correction and the pressure update."""
        self._pressure_increment()
        self._correct(self.u)
        self.p.x.array[:] += self.phi.x.array
        if self._nullspace is not None:  # keep the pressure mean at zero
            self._remove_mean(self.p)
        self.step_count += 1
        self._check()

    # -- state (checkpoints) ------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        """This rank's state: the velocity history and pressure (local dof arrays, ghosts
        included), the dof coordinates (to check the partition on loading), t, step, BDF."""
        state = {k: getattr(self, k).x.array.copy() for k in _STATE}
        state["V_coords"] = self.V.tabulate_dof_coordinates()
        state["Q_coords"] = self.Q.tabulate_dof_coordinates()
        state["scalars"] = np.array([self.t, self.step_count, self._history,
                                     self._momentum_fill], float)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` (same mesh and partition, else InputError)."""
        same = (state["V_coords"].shape == self.V.tabulate_dof_coordinates().shape
                and np.allclose(state["V_coords"], self.V.tabulate_dof_coordinates())
                and np.allclose(state["Q_coords"], self.Q.tabulate_dof_coordinates()))
        if not self.comm.allreduce(same, op=MPI.LAND):
            raise InputError("the mesh differs from the one of the saved state (other mesh "
                             "settings or ranks)")
        for k in _STATE:
            getattr(self, k).x.array[:] = state[k]
        t, steps, history, *fill = state["scalars"]  # fill: absent in older checkpoints
        if fill and fill[0]:
            self._raise_momentum_fill()
        self.t, self.step_count, self._history = float(t), int(steps), bool(history)
        self._tentative_from_flow()

    def take_state(self, source: ProjectionSolver) -> None:
        """Continue the flow of ``source``, a solver of the same problem on another mesh of
        the same domain (a remeshed one): the velocity history and the pressure interpolated
        onto this mesh (:func:`~fdcoupling.fluid.transfer.interpolate_onto`), t, step count
        and BDF order taken over, and the interpolated velocities made discretely
        divergence-free again by this mesh's projection (:meth:`remove_divergence`):
        otherwise the next step's pressure would first absorb the interpolation's
        divergence."""
        for names in (("u", "u_n", "u_nm1"), ("p",)):
            interpolate_onto([getattr(self, n) for n in names],
                             [getattr(source, n) for n in names])
        self.t, self.step_count, self._history = source.t, source.step_count, source._history
        self.iterations = dict(source.iterations)
        if source._momentum_fill:
            self._raise_momentum_fill()
        self.direct_solves = dict(source.direct_solves)
        t = self.t
        if self._history or self.step_count > 0:  # u^n at the boundary values of t - dt
            self.t = t - self.dt
            self._update_profiles()
            self.remove_divergence(self.u_n)
        self.t = t
        self._update_profiles()
        self.remove_divergence(self.u)
        self._tentative_from_flow()

    def snapshot(self) -> dict:
        """The flow between two steps (this rank's velocity history and pressure, t, step
        count, BDF order), kept in memory: :meth:`rewind` to it takes a step again, as a
        strongly coupled step does while its particles' load converges."""
        state: dict = {k: getattr(self, k).x.array.copy() for k in _STATE}
        state["scalars"] = (self.t, self.step_count, self._history)
        return state

    def rewind(self, snapshot: dict) -> None:
        """Go back to a :meth:`snapshot` of this solver (the solves' iteration counts keep
        the work done since)."""
        for k in _STATE:
            getattr(self, k).x.array[:] = snapshot[k]
        self.t, self.step_count, self._history = snapshot["scalars"]
        self._tentative_from_flow()

    def free_linear_algebra(self) -> None:
        """Destroy the matrices, preconditioners and Krylov solvers now; the flow, time
        and counters stay for :meth:`take_state`, but the solver cannot step again. A
        remesh frees the solver it replaces before the new one is built: otherwise both
        hold their matrices and factorisations at once, and the process keeps that peak
        (docs/performance.md)."""
        for obj in (self._momentum, self._correction, self.ksp_pressure, self.A, self.A_const,
                    self.A_p, self.M, self.b_mom, self.b_p, self.b_c, self._nullspace):
            if obj is not None:
                obj.destroy()
        for prefix, options in self._pending_options.values():  # never set up
            _forget_options(prefix, options)
        self._pending_options = {}
        self._freed = True

    def remove_divergence(self, func: _fem.Function) -> None:
        """Replace the velocity ``func`` by its projection (the increment solve and the
        correction of a step, at the boundary values of t); the pressure is left as it is."""
        self.u_star.x.array[:] = func.x.array
        last = self.phi.x.array.copy()
        self._set_lift_values()
        self._pressure_increment()
        self._correct(func)
        self.phi.x.array[:] = last

    def _remove_mean(self, func: _fem.Function) -> None:
        dx = ufl.dx(domain=self.mesh)
        if not hasattr(self, "_mean_forms"):
            one = _fem.Constant(self.mesh, PETSc.ScalarType(1.0))
            self._mean_forms = (_fem.form(func * dx), _fem.form(one * dx))
        total, vol = (self.comm.allreduce(_fem.assemble_scalar(f), op=MPI.SUM)
                      for f in self._mean_forms)
        func.x.array[:] -= total / vol

    def _check(self) -> None:
        umax = self.comm.allreduce(float(np.max(np.abs(self.u.x.array), initial=0.0)), op=MPI.MAX)
        if not np.isfinite(umax) or (self.max_velocity is not None and umax > self.max_velocity):
            raise SimulationError(
                f"fluid: the solution blew up at step {self.step_count}, t = {self.t:.6g} "
                f"(max |u| = {umax:.3g}); reduce dt (CFL) or refine the mesh"
            )

    # -- outputs ------------------------------------------------------------------------
    def cfl(self) -> float:
        """The largest cell CFL number ``dt |u| / h_cell`` of the current velocity (vertex
        values)."""
        mesh = self.mesh
        tdim = mesh.topology.dim
        if not hasattr(self, "_h_cells"):
            ncells = mesh.topology.index_map(tdim).size_local
            self._h_cells = cell_sizes(mesh)[:ncells]
            self._c2dof = self.V.dofmap.list[:ncells]
        bs = self.gdim
        vals = self.u.x.array.reshape(-1, bs)
        speed = np.linalg.norm(vals, axis=1)[self._c2dof].max(axis=1)
        local = float(np.max(speed / self._h_cells, initial=0.0)) * self.dt
        return self.comm.allreduce(local, op=MPI.MAX)

    def boundary_force(self, boundary: str | Sequence[str]) -> np.ndarray:
        """Force of the fluid on the boundary called ``boundary`` (e.g. an obstacle), or on
        several boundaries together (a sequence of names: their shared edges and corners
        counted once; the sum of each one's force counts them twice).

        Computed by the consistent (variational, reaction-force) method: the last step's
        momentum residual (:meth:`_residual`) tested with a function w that is the unit
        vector e_k on that boundary and vanishes at every other degree of freedom. Exact
        for the discrete equations, and more accurate than integrating the traction over
        the boundary. The residual is assembled only over the cells that hold one of the
        boundary's degrees of freedom (w is zero on every other cell), so its cost is the
        boundary's, not the mesh's.

        Raises:
            InputError: the residual holds the plain equations' terms: not with volume
                averaging or grad-div stabilisation, nor on a weak slip wall or an
                outflow with backflow stabilisation (their boundary terms).
        """
        names = (boundary,) if isinstance(boundary, str) else tuple(boundary)
        weak = any(name in self._weak_boundaries for name in names)
        why = self._inconsistent_force or (
            "the boundary's own weak terms (Nitsche slip or backflow)" if weak else None)
        if why is not None:
            raise InputError(f"fluid: boundary_force({boundary!r}) would not be the "
                             f"consistent force: its residual does not hold {why}")
        key = names[0] if len(names) == 1 else frozenset(names)
        if key not in self._force_forms:
            tdim = self.mesh.topology.dim
            facets = np.unique(np.concatenate([self.domain.facets(name) for name in names]))
            tests = []
            for k in range(self.gdim):
                w = _fem.Function(self.V)
                dofs = _fem.locate_dofs_topological(self.V.sub(k), tdim - 1, facets)
                bc = _fem.dirichletbc(PETSc.ScalarType(1.0), dofs, self.V.sub(k))
                bc.set(w.x.array)
                w.x.scatter_forward()  # a ghost's value too: its owner may see the facet alone
                tests.append(w)
            # the owned cells where some w is not zero (an owner's value included)
            nodes = np.any([w.x.array.reshape(-1, self.gdim)[:, k] != 0.0
                            for k, w in enumerate(tests)], axis=0)
            owned = self.mesh.topology.index_map(tdim).size_local
            cells = np.flatnonzero(nodes[self.V.dofmap.list[:owned]].any(axis=1))
            dx = ufl.Measure("dx", domain=self.mesh,
                             subdomain_data=[(1, cells.astype(np.int32))], subdomain_id=1)
            forms = [(_fem.form(self._residual(w, dx)), w) for w in tests]
            self._force_forms[key] = forms
        return np.array([
            -self.comm.allreduce(_fem.assemble_scalar(form), op=MPI.SUM)
            for form, _ in self._force_forms[key]
        ])

    def _residual(self, w, dx=ufl.dx):
        """The last step's momentum residual tested with w (a UFL form, over the cells of
        dx): the equation the tentative and the correction solve together, the corrected
        velocity in the time derivative, the tentative one in the viscous and convective
        terms (as the momentum solve had it), the new pressure; so the fluid's momentum
        balance holds at every step, a transient's too (tested)."""
        a0, a1, a2 = self._a
        rho = self.density
        u, us, ue, p = self.u, self.u_star, self.u_ext, self.p
        dudt = (a0 * u + a1 * self.u_n + a2 * self.u_nm1) / self._dt
        return (rho * ufl.inner(dudt + ufl.dot(ufl.grad(us), ue), w)
                + 0.5 * rho * ufl.div(ue) * ufl.inner(us, w)
                + self.viscosity * ufl.inner(ufl.grad(us), ufl.grad(w))
                - p * ufl.div(w) - ufl.inner(self.body_force, w)) * dx

    def _tentative_from_flow(self) -> None:
        """A flow set, loaded or taken over, with no step of its own yet: its tentative and
        extrapolated velocities are the velocity (what :meth:`boundary_force` reads; the
        next step overwrites both)."""
        self.u_star.x.array[:] = self.u.x.array
        self.u_ext.x.array[:] = self.u.x.array
