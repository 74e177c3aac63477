# SPDX-License-Identifier: MIT
"""What every coupling mode shares: the particle state handed to the fluid, the
:class:`Forcing` protocol the coupled step calls, rigid-body kinematics, the neighbourhood
of the particles, and the defaults of the coupling's parameters (the scene schema reads
them from here).

No DOLFINx here: a forcing is the part that knows the mesh.
"""

from __future__ import annotations

import typing

import numpy as np
from scipy.spatial import cKDTree

__all__ = [
    "BANDWIDTH_DIAMETERS",
    "COARSE_GRAINING",
    "COARSE_GRAININGS",
    "COUPLING_ITERATIONS",
    "COUPLING_TOLERANCE",
    "DRAG",
    "FRACTION_RATE",
    "IMPLICIT_DRAG",
    "INDICATOR",
    "INDICATORS",
    "LAG_ADVICE",
    "LUBRICATION_MIN_GAP",
    "LUBRICATION_RANGE",
    "DENSITY_RATIOS",
    "DISTRIBUTED_COARSE_GRAININGS",
    "MAX_DIAMETER_PER_CELL",
    "MIN_CELLS_PER_DIAMETER",
    "MIN_FLUID_FRACTION",
    "MODE",
    "MODES",
    "PENALTY",
    "QUADRATURE_DEGREE",
    "RUNNING_RESOLUTION",
    "SMOOTHING_WIDTH",
    "VIRTUAL_MASS_RULE",
    "Forcing",
    "Neighbours",
    "RigidBodies",
    "add_moments",
    "auto_virtual_mass",
    "relaxation_time",
    "rigid_velocity",
    "scatter_add",
    "sum_over_ranks",
]

#: the solid-fraction models (:mod:`fdcoupling.coupling.resolved.indicator`)
INDICATORS = ("sharp", "smoothed")
#: default solid fraction at the quadrature points or dofs
INDICATOR = "sharp"
#: half-width of the smoothed indicator's band, in local cell sizes
SMOOTHING_WIDTH = 0.5
#: default quadrature degree carrying the penalty's indicator, by dimension
QUADRATURE_DEGREE = {2: 6, 3: 4}
#: the penalty parameter kappa, relative to max(rho / dt, mu / h_min^2)
PENALTY = 1e4
#: the direct forcing's corrections per step (1: the explicit forcing; each one more is
#: first solved again as a source of the momentum equation, at one momentum solve each)
DIRECT_ITERATIONS = 1
#: a resolved particle needs at least this many cells across its diameter
MIN_CELLS_PER_DIAMETER = 4.0
#: while running, a particle may pass cells down to this fraction of that minimum (gmsh's
#: cells vary by about 25 % along a refined path)
RUNNING_RESOLUTION = 0.75
#: the linearised drag taken implicitly in the particle update, in units of the Stokes drag
IMPLICIT_DRAG = 1.0
#: the most times a resolved step is taken per time step while its particles' load
#: converges (1: the partitioned step, the particles moved by the last step's load)
COUPLING_ITERATIONS = 1
#: a strongly coupled step has converged when the load the fluid gives differs from the one
#: the particles moved with by this much of the load and the submerged weight
COUPLING_TOLERANCE = 1e-3
#: a partitioned run whose particles moved, in the median step, with a load this far off the
#: one the fluid gave at the step's end (relative, as the tolerance) is worth taking
#: strongly coupled: measured, the single sphere lags 0.006 and the DKT pair 0.09, dense
#: near-neutral disks that oscillate 0.31-0.75 (docs/accuracy.md, "The partitioned step's
#: lag")
LAG_ADVICE = 0.2
#: the particles' registered velocity and angular velocity the held forces alone would have
#: given by the end of the last DEM advance (NaN before one): what contacts took off them is
#: the next update's (the implicit drag acts on the change a particle had)
HELD_VELOCITY, HELD_OMEGA = "velocity_held", "omega_held"
#: the gap, in cells of the finest forced mesh size, below which the DEM adds the
#: squeeze-film force the mesh does not resolve (Nguyen & Ladd 2002); 0: off
LUBRICATION_RANGE = 1.0
#: the gap below which that force stops growing (roughness), x the smallest diameter
LUBRICATION_MIN_GAP = 1e-3


#: the coupling modes a scene may ask for (hybrid: both in one fluid; auto: each particle
#: classified by its size against the mesh, :mod:`fdcoupling.coupling.hybrid`)
MODES = ("resolved", "unresolved", "hybrid", "auto")
MODE = "resolved"
#: unresolved coupling: the coarse-graining methods (each a module of
#: :mod:`fdcoupling.coupling.unresolved.coarse_graining`), the default, its bandwidth in
#: largest particle diameters (Sun & Xiao 2015 recommend 6 d_p), the default drag closure
COARSE_GRAININGS = ("centroid", "divided-volume", "kernel", "diffusion")
#: the ones with a bandwidth (the others are as fine as the cells)
SMOOTH_COARSE_GRAININGS = ("kernel", "diffusion")
#: the coarse grainings that take distributed particles: a particle's kernel starts in its
#: own cell (the centroid's cell, the diffusion's point source), so its cell's rank alone
#: deposits and reads it
DISTRIBUTED_COARSE_GRAININGS = ("centroid", "diffusion")
COARSE_GRAINING = "diffusion"
BANDWIDTH_DIAMETERS = 6.0
DRAG = "di-felice"
#: the default fluid forces on unresolved particles besides drag (names of
#: :data:`fdcoupling.coupling.unresolved.forces.FORCES`), per volume-averaging model: model
#: A needs the pressure gradient on the particles, model B's fluid carries it whole
PARTICLE_FORCES = {"A": ("pressure-gradient",), "B": ()}
#: the fluid fraction the fluid sees is bounded below by this (it happens only where the
#: particles' coarse-grained volume exceeds a dense packing: the centroid method with cells
#: near the particle size); the extremes before bounding are reported
MIN_FLUID_FRACTION = 0.2
#: d eps / dt in the continuity constraint of the volume-averaged fluid
FRACTION_RATE = True
#: an unresolved particle may be at most this many of the smallest cells across
#: (diffusion coarse graining is stable up to about two, Sun & Xiao 2015)
MAX_DIAMETER_PER_CELL = 2.0


#: the default virtual mass, in words (for plans and the scene documentation)
VIRTUAL_MASS_RULE = "max(1, 1 / density ratio^2) of the lightest particle"
#: particle-to-fluid density ratios a coupled scene may have: the stability map ran 0.1 to
#: 1000 resolved and 2000 unresolved (docs/accuracy.md); beyond these bounds (bubbles in
#: water are 1e-3, steel in air 7e3) the explicit coupling is untested
DENSITY_RATIOS = (1e-3, 1e5)


def relaxation_time(radius, density, viscosity: float) -> float:
    """The shortest Stokes relaxation time rho_p d^2 / (18 mu) of the particles (inf for
    none): the time-step choices' particle time scale; below it an explicit drag would be
    unstable, the semi-implicit one is not."""
    d = 2.0 * np.asarray(radius, dtype=float)
    return float(np.min(np.asarray(density) * d**2 / (18.0 * viscosity), initial=np.inf))


def auto_virtual_mass(particle_density, fluid_density: float) -> float:
    """The default virtual mass (x rho_f V) for particles of these densities: max(1, 1/r^2)
    at the density ratio r of the lightest, the smallest that kept the explicit coupling
    stable from r = 0.5 to 1000 (docs/verification.md: density-ratio, ten-cate)."""
    ratio = float(np.min(particle_density)) / fluid_density
    return max(1.0, 1.0 / ratio**2)


class RigidBodies(typing.NamedTuple):
    """Centres, velocities, angular velocities (n x 3) and radii (n) of the particles."""

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray


def rigid_velocity(v: np.ndarray, omega: np.ndarray, rel: np.ndarray) -> np.ndarray:
    """U + omega x r at points ``rel`` (..., gdim) from their particle's centre, with ``v``
    and ``omega`` (..., 3) broadcast against them; in 2D only omega_z turns. Written out
    by components: np.cross copies its broadcast operands, several times the cost."""
    if rel.shape[-1] == 2:
        return v[..., :2] + omega[..., 2:3] * np.stack([-rel[..., 1], rel[..., 0]], axis=-1)
    r0, r1, r2 = rel[..., 0], rel[..., 1], rel[..., 2]
    w0, w1, w2 = omega[..., 0], omega[..., 1], omega[..., 2]
    return v + np.stack([w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0], axis=-1)


def scatter_add(target: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
    """target[index] += values, repeated indices summed: np.add.at's result by bincount
    (measured 10x faster into a few particles' rows, 2x into a million dofs). ``target``
    is (N,) or (N, k); ``values`` has ``index``'s shape, followed by (k,) for a 2D target."""
    flat = np.asarray(index).ravel()
    if not len(flat):
        return
    rows = target[:, None] if target.ndim == 1 else target  # views: the sums land in target
    vals = np.asarray(values).reshape(len(flat), rows.shape[1])
    if len(target) <= len(flat):  # few targets (particles): count into all of them
        where, inverse, size = slice(None), flat, len(target)
    else:  # many targets, few touched (quadrature points near a particle)
        where, inverse = np.unique(flat, return_inverse=True)
        size = len(where)
    for k in range(rows.shape[1]):
        rows[where, k] += np.bincount(inverse, vals[:, k], minlength=size)


def add_moments(target: np.ndarray, owner: np.ndarray, rel: np.ndarray,
                field: np.ndarray) -> None:
    """target[owner] += the sum over the last-but-one axis of rel x field (in 2D the z
    component only); ``rel`` and ``field`` are (m, points, gdim), ``target`` (n, 3)."""
    if rel.shape[-1] == 2:
        moment = (rel[..., 0] * field[..., 1] - rel[..., 1] * field[..., 0]).sum(axis=1)
        scatter_add(target[:, 2], owner, moment)
        return
    # sum_q r_j f_k as one batched product (matmul: BLAS, einsum's loop is 7x slower);
    # the moment is its antisymmetric part
    outer = np.swapaxes(rel, 1, 2) @ field
    moment = np.stack([outer[:, 1, 2] - outer[:, 2, 1], outer[:, 2, 0] - outer[:, 0, 2],
                       outer[:, 0, 1] - outer[:, 1, 0]], axis=-1)
    scatter_add(target, owner, moment)


def sum_over_ranks(comm, *arrays: np.ndarray) -> list[np.ndarray]:
    """Each array summed over the ranks of ``comm``, all in one collective."""
    if not arrays:
        return []
    stacked = np.stack(arrays)
    total = np.empty_like(stacked)
    comm.Allreduce(np.ascontiguousarray(stacked), total)
    return list(total)


class Neighbours:
    """The particles' centres in one k-d tree, built once per coupled step: the gaps between
    particles (the implicit drag's growth) and which points lie too close to another
    particle to be forced (the pair rule of the forcings) both come from it.

    Args:
        centres: (n, gdim) particle centres.
        radius: (n,) radii.
    """

    def __init__(self, centres: np.ndarray, radius: np.ndarray) -> None:
        self.x = np.array(centres, dtype=float)
        self.radius = np.asarray(radius, dtype=float)
        self.tree = cKDTree(self.x) if len(self.x) else None

    def matches(self, centres: np.ndarray) -> bool:
        """Whether this was built from these centres (the particles have not moved)."""
        return self.x.shape == centres.shape and np.array_equal(self.x, centres)

    def surface_gaps(self) -> np.ndarray:
        """Per particle, the gap to the surface of the nearest other particle (by centre
        distance); inf for a single particle."""
        n = len(self.x)
        if n < 2:
            return np.full(n, np.inf)
        dist, near = self.tree.query(self.x, k=2)
        return dist[:, 1] - self.radius - self.radius[near[:, 1]]

    def apart(self, points: np.ndarray, owner: np.ndarray, distance: np.ndarray) -> np.ndarray:
        """True where point i lies farther than ``distance[i]`` from the surface of every
        particle but ``owner[i]`` (among its three nearest centres): one cell cannot carry
        two rigid velocities (penalty locking, as at walls)."""
        n = len(self.x)
        if n < 2:
            return np.ones(len(points), dtype=bool)
        dist, near = self.tree.query(points, k=min(n, 3))
        surface = np.where(near == owner[:, None], np.inf, dist - self.radius[near])
        return surface.min(axis=1) > distance


@typing.runtime_checkable
class Forcing(typing.Protocol):
    """What the coupled step asks of a fictitious-domain forcing, in the order it asks.

    Each result is this rank's share until :meth:`reduce` sums all of them at once.
    """

    #: finest cell size of the mesh (all ranks)
    h_min: float
    #: refuse particles resolved by fewer cells per diameter than this
    min_cells_per_diameter: float
    #: per particle, the smallest cell that carried its forcing at the last update (all
    #: ranks; inf: it covered none): how far the mesh resolves its gaps
    cell_size: np.ndarray
    #: per particle, its resolution at the last update: the smallest cell whose midpoint
    #: lies inside it (all ranks; inf: none), as the up-front check measures it
    #: (:func:`fdcoupling.coupling.resolved.locate.smallest_cell_inside`)
    resolution: np.ndarray
    #: force and torque (n x 3) on each particle, after :meth:`reduce`
    force: np.ndarray
    torque: np.ndarray

    def terms(self, u, v) -> tuple[typing.Any, typing.Any]:
        """The fluid solver's ``extra_terms`` (UFL forms or None)."""

    def attach(self, solver) -> None:
        """Bind to the fluid solver (its dt, fields and boundary conditions)."""

    def check_resolution(self, centres: np.ndarray, radius: np.ndarray) -> None:
        """Refuse particles resolved by fewer than ``min_cells_per_diameter`` cells where
        they are (collective)."""

    def update(self, bodies: RigidBodies, neighbours: Neighbours | None = None) -> None:
        """The particle state to force towards in the next solve."""

    def measure(self, solver) -> None:
        """After the tentative solve: force and torque (and, for a forcing that corrects
        the tentative velocity, the correction)."""

    def momentum_change(self, before: RigidBodies) -> None:
        """After the projection: the change over the step of the momentum and angular
        momentum of the fluid inside each particle (``before``: the bodies at the step's
        start)."""

    def reduce(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sum the rank shares in one collective: (force, torque, momentum change,
        angular momentum change), each (n x 3)."""
