# SPDX-License-Identifier: MIT
"""The Eulerian side of unresolved coupling: the fluid fraction, its rate, the exchange
coefficient and the exchange momentum on the fluid mesh, made by one coarse graining from
the particles, and the fluid's velocity, pressure gradient and fraction read back at the
particles by that coarse graining's adjoint.

The fluid solver takes :attr:`PhaseFields.volume_averaging` (model A of Zhou et al. 2010:
-eps grad p in the fluid, -V_p grad p on each particle). Whatever the method, the fluid
sees a continuous (P1) fluid fraction: the diffusion method gives it directly, the cellwise
ones by a lumped projection of their cell values (conservative and bounded by them). The
exchange terms stay in the method's own space, so that the momentum the fluid loses,
int beta (u - v_s) dx, is what the particles gain, sum_i K_i (u_i - v_i), to round-off
(:meth:`PhaseFields.fluid_at` reads u_i as the adjoint of the deposit).
"""

from __future__ import annotations

import typing

import numpy as np

from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.base import (
    BANDWIDTH_DIAMETERS,
    COARSE_GRAINING,
    FRACTION_RATE,
    MIN_FLUID_FRACTION,
    SMOOTH_COARSE_GRAININGS,
)
from fdcoupling.coupling.routing import Route
from fdcoupling.coupling.unresolved.coarse_graining import make
from fdcoupling.coupling.unresolved.exclusion import Exclusion
from fdcoupling.errors import InputError
from fdcoupling.fluid.options import VANS_MODEL, VANS_MODELS
from fdcoupling.fluid.projection import VolumeAveraging

__all__ = ["Extremes", "FluidAtParticles", "PhaseFields", "equivalent_cell_size"]


class FluidAtParticles(typing.NamedTuple):
    """The fluid read at the particles (:meth:`PhaseFields.fluid_at`)."""

    #: the fluid velocity u_i (n x 3)
    velocity: np.ndarray
    #: the fluid fraction eps_i (n)
    fraction: np.ndarray
    #: the attached quantities by name (n x 3 each)
    values: dict[str, np.ndarray]


class Extremes(typing.NamedTuple):
    """The fluid fraction's range at the last deposit, before bounding, and how many values
    were bounded (all ranks), over the fluid's P1 field and the method's own field (the
    one the particles read)."""

    minimum: float
    maximum: float
    bounded: int


def equivalent_cell_size(mesh) -> float:
    """The smallest cell's size (6 V)^(1/3), the edge of a cube that splits into six such
    tetrahedra (all ranks): the h that unresolved particles are measured against."""
    v = ufl.TestFunction(dolfinx.fem.functionspace(mesh, ("DG", 0)))
    volume = dolfinx.fem.assemble_vector(dolfinx.fem.form(v * ufl.dx)).array
    owned = volume[: mesh.topology.index_map(mesh.topology.dim).size_local]
    local = float((6.0 * owned.min()) ** (1.0 / 3.0)) if len(owned) else np.inf
    return mesh.comm.allreduce(local, op=MPI.MIN)


class PhaseFields:
    """The coarse-grained fields of the particles on ``mesh``.

    Args:
        mesh: the fluid mesh (3D).
        diameter: the largest particle diameter (the default bandwidth's unit).
        coarse_graining: ``"diffusion"``, ``"kernel"``, ``"divided-volume"`` or
            ``"centroid"``
            (:mod:`fdcoupling.coupling.unresolved.coarse_graining`).
        bandwidth: b of the smooth methods (m); default ``BANDWIDTH_DIAMETERS`` x
            ``diameter``; refused below one diameter.
        steps: pseudo-time steps of the diffusion method (its own default when None).
        fraction_rate: put d eps / dt in the continuity constraint.
        min_fluid_fraction: the fluid fraction the fluid sees is bounded below by this.
        model: the volume-averaged equations' form, ``"A"`` or ``"B"``
            (:class:`~fdcoupling.fluid.projection.VolumeAveraging`).
        distributed: each rank gives :meth:`deposit` and :meth:`fluid_at` only the
            particles it owns (a distributed DEM's); they go to the ranks whose cells hold
            them and the answers come back (:class:`~fdcoupling.coupling.routing.Route`),
            so no rank sees every particle. The centroid and diffusion methods take them
            (:data:`~fdcoupling.coupling.base.DISTRIBUTED_COARSE_GRAININGS`).
    """

    def __init__(self, mesh, diameter: float, *, coarse_graining: str = COARSE_GRAINING,
                 bandwidth: float | None = None, steps: int | None = None,
                 fraction_rate: bool = FRACTION_RATE,
                 min_fluid_fraction: float = MIN_FLUID_FRACTION,
                 model: str = VANS_MODEL, distributed: bool = False) -> None:
        if model not in VANS_MODELS:
            raise InputError(f"coupling: the volume-averaging model must be one of "
                             f"{list(VANS_MODELS)}, got {model!r}")
        if not 0.0 < min_fluid_fraction < 1.0:
            raise InputError(f"coupling: min_fluid_fraction must be in (0, 1), got "
                             f"{min_fluid_fraction}")
        self.mesh = mesh
        self.min_fluid_fraction = float(min_fluid_fraction)
        parameters: dict = {}
        if coarse_graining in SMOOTH_COARSE_GRAININGS:
            b = BANDWIDTH_DIAMETERS * diameter if bandwidth is None else float(bandwidth)
            if not b >= diameter:
                raise InputError(f"coupling: the bandwidth {b:.3g} m is smaller than the "
                                 f"particles' diameter {diameter:.3g} m; give at least one "
                                 f"diameter ({BANDWIDTH_DIAMETERS:g} is the usual choice)")
            parameters["bandwidth"] = b
            if steps is not None and coarse_graining == "diffusion":
                parameters["steps"] = steps
        self.bandwidth = parameters.get("bandwidth")
        self.method = make(coarse_graining, mesh, distributed, **parameters)
        self.distributed = bool(distributed)
        #: the last route (its centres, the route) of distributed particles
        self._route: tuple[np.ndarray, Route] | None = None
        gdim = mesh.geometry.dim
        space = self.method.space
        family, degree = self.method.ELEMENT
        vector = dolfinx.fem.functionspace(mesh, (family, degree, (gdim,)))
        self._continuous = self.method.ELEMENT == ("Lagrange", 1)
        P1 = self._p1 = (space if self._continuous
                         else dolfinx.fem.functionspace(mesh, ("Lagrange", 1)))
        #: the fluid fraction eps (P1) the fluid sees, and its value one deposit before
        self.fraction = dolfinx.fem.Function(P1, name="fluid_fraction")
        self.fraction.x.array[:] = 1.0
        self._previous = self.fraction.x.array.copy()
        #: d eps / dt (P1), or None
        self.rate = dolfinx.fem.Function(P1, name="fluid_fraction_rate") if fraction_rate \
            else None
        #: beta (drag per slip velocity and volume) and m = beta v_s, in the method's space
        self.exchange = dolfinx.fem.Function(space, name="exchange_coefficient")
        self.exchange_momentum = dolfinx.fem.Function(vector, name="exchange_momentum")
        #: the solid fraction 1 - eps in the method's space (eps_i is its value at X_i)
        self.solid = dolfinx.fem.Function(space, name="solid_fraction")
        self.volume_averaging = VolumeAveraging(self.fraction, self.rate, self.exchange,
                                                self.exchange_momentum, model)
        self.extremes = Extremes(1.0, 1.0, 0)
        if not self._continuous:  # the lumped projection onto P1: int phi_j over its support
            v = ufl.TestFunction(P1)
            self._lumped = dolfinx.fem.form(self.solid * v * ufl.dx)
            weight = dolfinx.fem.Function(P1)
            dolfinx.fem.assemble_vector(weight.x.array, dolfinx.fem.form(v * ufl.dx))
            weight.x.scatter_reverse(dolfinx.la.InsertMode.add)
            weight.x.scatter_forward()
            self._weight = weight.x.array.copy()
        self._read: typing.Callable[[], np.ndarray] | None = None
        self._names: tuple[str, ...] = ()
        #: the radii of the last deposit's particles (the divided-volume method's)
        self._radii = np.zeros(0)
        #: the smallest cell's size (:func:`equivalent_cell_size`)
        self.cell_size = equivalent_cell_size(mesh)
        #: the solid regions the fields are kept out of (:meth:`exclude`), or None
        self.exclusion: Exclusion | None = None

    def exclude(self, centres: np.ndarray, radii: np.ndarray) -> None:
        """Keep the fields out of these balls (the resolved particles of a hybrid scene),
        from the next deposit on: what the coarse graining puts inside one goes to a shell
        around it of the bandwidth (the smooth methods) or two cells (the cellwise ones),
        conservatively, and the fluid read back stays the deposit's adjoint
        (:mod:`~fdcoupling.coupling.unresolved.exclusion`)."""
        if self.exclusion is None:
            shell = max(self.bandwidth or 0.0, 2.0 * self.cell_size)
            self.exclusion = Exclusion(self.method.space, shell)
        self.exclusion.set_regions(centres, radii)

    # -- the fluid's fields at the particles --------------------------------------------
    def attach(self, solver, quantities: dict | None = None) -> None:
        """Read the velocity of ``solver`` at the particles, and ``quantities`` (name -> a
        UFL vector expression of its fields, such as ``ufl.grad(solver.p)``)."""
        if solver.volume_averaging is not self.volume_averaging:
            raise InputError("coupling: the fluid solver was not made with these fields' "
                             "volume_averaging")
        gdim = self.mesh.geometry.dim
        quantities = dict(quantities or {})
        for name, expression in quantities.items():
            if expression.ufl_shape != (gdim,):
                raise InputError(f"coupling: the fluid quantity {name!r} must be a vector")
        self._names = tuple(quantities)
        reads = [self.method.projection(e) for e in (solver.u, *quantities.values())]

        def read() -> np.ndarray:
            values = np.column_stack([r() for r in reads])
            return values if self.exclusion is None else self.exclusion.adjoint(values)

        self._read = read

    def fluid_at(self, centres: np.ndarray) -> FluidAtParticles:
        """The fluid velocity u_i and the attached quantities at the particles by the
        adjoint of the deposit (what the fluid loses, the particles gain), and the fluid
        fraction eps_i (bounded as the fluid's): the deposited field's value at each centre
        (smoothing it once more would thin a bed's edges further)."""
        if self._read is None:
            raise InputError("coupling: attach the fluid solver first")
        route, here = self._routed(centres)
        radii = self._radii if len(self._radii) == len(here) else None
        values = self.method.interpolate(here, self._read(), radii)
        solid = self.method.evaluate(here, self.solid.x.array, radii)
        if route is not None:
            values, solid = route.backward(values), route.backward(solid)
        eps = np.clip(1.0 - solid, self.min_fluid_fraction, 1.0)
        gdim = self.mesh.geometry.dim
        extra = {name: values[:, gdim * (k + 1):gdim * (k + 2)]
                 for k, name in enumerate(self._names)}
        return FluidAtParticles(values[:, :gdim], eps, extra)

    # -- the particles' fields on the mesh ----------------------------------------------
    def deposit(self, centres: np.ndarray, volume: np.ndarray, drag: np.ndarray,
                velocity: np.ndarray, dt: float | None = None) -> None:
        """Coarse-grain the particles' ``volume`` (solid fraction), drag per slip velocity
        ``drag`` (beta) and drag times ``velocity`` (beta v_s) in one pass; ``dt``: the time
        since the last deposit (for d eps / dt; None: the rate is zero)."""
        q = np.column_stack([volume, drag, drag[:, None] * velocity])
        route, here = self._routed(centres)
        if route is not None:
            q = route.forward(q)
        self._radii = np.cbrt(0.75 / np.pi * q[:, 0])
        values = self.method.deposit(here, q, self._radii)
        if self.exclusion is not None:
            values = self.exclusion.apply(values)
        self.solid.x.array[:] = values[:, 0]
        self.exchange.x.array[:] = values[:, 1]
        gdim = self.mesh.geometry.dim
        self.exchange_momentum.x.array[:] = values[:, 2:2 + gdim].reshape(-1)
        self._previous[:] = self.fraction.x.array
        self.fraction.x.array[:] = 1.0 - self._solid_on_p1()
        # the range over both the fluid's field and the method's own (what the drag sees)
        eps = np.concatenate([
            self.fraction.x.array[: self._p1.dofmap.index_map.size_local],
            1.0 - self.solid.x.array[: self.method.space.dofmap.index_map.size_local]])
        comm = self.mesh.comm
        low = comm.allreduce(float(eps.min(initial=1.0)), op=MPI.MIN)
        high = comm.allreduce(float(eps.max(initial=0.0)), op=MPI.MAX)
        bounded = comm.allreduce(int(np.count_nonzero((eps < self.min_fluid_fraction)
                                                      | (eps > 1.0 + 1e-12))), op=MPI.SUM)
        self.extremes = Extremes(low, high, bounded)
        np.clip(self.fraction.x.array, self.min_fluid_fraction, 1.0,
                out=self.fraction.x.array)
        if self.rate is not None:
            self.rate.x.array[:] = (0.0 if dt is None else
                                    (self.fraction.x.array - self._previous) / dt)

    def _routed(self, centres: np.ndarray) -> tuple[Route | None, np.ndarray]:
        """The route of distributed particles at ``centres`` (the last one while no
        rank's particles move) and the centres the coarse graining takes here: the
        arrived ones, or ``centres`` themselves where every rank has every particle (route
        None)."""
        if not self.distributed:
            return None, centres
        moved = self._route is None or not np.array_equal(self._route[0], centres)
        if self.mesh.comm.allreduce(moved, op=MPI.LOR):  # a new route is made by all
            route = Route(self.method.locate, centres,
                          None if self._route is None else self._route[1])
            self.method.locate.seed(route.points, route.cells)
            self._route = (np.array(centres, dtype=float), route)
        route = self._route[1]
        return route, route.points

    def _solid_on_p1(self) -> np.ndarray:
        if self._continuous:
            return self.solid.x.array
        out = np.zeros_like(self._weight)
        dolfinx.fem.assemble_vector(out, self._lumped)
        func = dolfinx.fem.Function(self._p1)
        func.x.array[:] = out
        func.x.scatter_reverse(dolfinx.la.InsertMode.add)
        func.x.scatter_forward()
        return func.x.array / self._weight

    def solid_volume(self) -> float:
        """int (1 - eps) dx as deposited (before bounding), all ranks."""
        return float(self.method.integral(self.solid.x.array))
