# SPDX-License-Identifier: MIT
"""A DEM system: particles, materials, walls and the laws a scene switched on.

``DEM.advance(dt_fluid, external_force, external_torque)`` is the call the coupling makes
every fluid step: it runs ceil(dt_fluid / dt) sub-steps with the hydrodynamic force held.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from fdcoupling.dem.contact.kernels import PARAM, Bodies, Loads, Models, PairList, make_kernels
from fdcoupling.dem.materials import Material, PairTable, check_material_ids
from fdcoupling.dem.neighbours import (
    bin_grid,
    build_pairs,
    pair_blocks,
    pair_keys,
    renumber_pairs,
    transfer_history,
)
from fdcoupling.dem.packing import space_order
from fdcoupling.dem.particles import Particles, registered
from fdcoupling.dem.threads import check_threads, using_threads
from fdcoupling.dem.timestep import check_inserted, choose_step, particle_rayleigh_time
from fdcoupling.dem.walls import Walls
from fdcoupling.errors import InputError

__all__ = ["FREE_FLIGHT", "SKIN_FRACTION", "SORT_INTERVAL", "SORT_MIN_PARTICLES", "DEM",
           "Interactions", "NeighbourStats"]

#: what :meth:`DEM.state_dict` saves beyond the particles' registry: arrays, scalars
_STATE_ARRAYS = ("wall_force", "pair_history", "_keys", "mesh_history", "_mesh_keys",
                 "_x_build")
_STATE_SCALARS = ("time", "_time_build", "step_count", "contacts", "free_flight_steps")
#: the space order a run works in and the step it was made at (checkpoints without them
#: load: the next run sorts afresh)
_ORDER_STATE = ("_order", "_sorted_at")
#: the DEM's per-particle vectors, kept in the particles' registry
_PER_PARTICLE = ("force", "torque", "external_force", "external_torque")
#: the registered fields a run in space order carries (the DEM's own, and which particles
#: feel the lubrication law: 1.0 or 0.0)
_CARRIED = _PER_PARTICLE + ("wall_history", "lubricated")
#: the default Verlet skin, as a fraction of the smallest radius
SKIN_FRACTION = 0.1
#: take one DEM step per fluid step while no contact is within reach (few particles)
FREE_FLIGHT = True
#: steps between sorts of the particles in space while running (LAMMPS' ``atom_modify
#: sort``): a pair's two particles then lie near in memory; 0: never
SORT_INTERVAL = 1000
#: fewer particles are run in the caller's order (their arrays fit in the cache)
SORT_MIN_PARTICLES = 2000


@dataclasses.dataclass
class Interactions:
    """Parameters of the optional laws (only those whose model is on are used).

    Units SI. ``k_n``: linear spring stiffness (N/m). van der Waals: Hamaker constant (J),
    minimum separation and cut-off (m). Electrostatic: relative permittivity and cut-off
    (centre distance, m); charges are per particle. Capillary: surface tension (N/m),
    contact angle (rad), rupture distance (m). Repulsion: range rho (m), stiffness
    parameters eps_p, eps_w. Lubrication: the fluid's dynamic viscosity (Pa s), the gap
    from which the squeeze-film correction acts (m; about a fluid cell, where the resolved
    film ends) and the gap below which it stops growing (m; roughness).
    """

    k_n: float = 0.0
    hamaker: float = 0.0
    vdw_min_separation: float = 4e-10
    vdw_cutoff: float = 0.0
    eps_r: float = 1.0
    elec_cutoff: float = 0.0
    surface_tension: float = 0.0
    contact_angle: float = 0.0
    rupture_distance: float = 0.0
    repulsion_range: float = 0.0
    eps_particles: float = 1.0
    eps_walls: float = 1.0
    viscosity: float = 0.0
    lubrication_range: float = 0.0
    lubrication_min_gap: float = 0.0

    def reach(self, models: Models) -> float:
        """How far beyond contact any switched-on law acts."""
        ranges = [0.0]
        if models.van_der_waals:
            ranges.append(self.vdw_cutoff)
        if models.capillary:
            ranges.append(self.rupture_distance)
        if models.repulsion:
            ranges.append(self.repulsion_range)
        if models.lubrication:
            ranges.append(self.lubrication_range)
        if models.electrostatic:  # a centre distance: more than enough beyond contact
            ranges.append(self.elec_cutoff)
        return max(ranges)


@dataclasses.dataclass
class NeighbourStats:
    """How the Verlet list is doing: builds, steps per build, and the estimate s/(2 v dt)."""

    builds: int = 0
    steps: int = 0
    estimate: float = math.inf

    @property
    def mean_lifetime(self) -> float:
        return self.steps / max(self.builds, 1)


class DEM:
    """Discrete-element system of spheres (dim 3) or disks (dim 2).

    Args:
        particles: the particle state (modified in place as the system advances).
        materials: material types; ``particles.material`` and wall materials index them.
        walls: planes, cylinders and triangulated surfaces.
        gravity: acceleration vector (m/s^2).
        models: which contact laws are on.
        interactions: parameters of the optional laws.
        dt: DEM time step; default ``DEM_STEP_FRACTION`` of the smallest Rayleigh time.
        allow_large_dt: accept a dt above the Rayleigh time (otherwise an error).
        skin: Verlet skin s (m); default ``SKIN_FRACTION`` of the smallest radius.
        fluid_density: with it, buoyancy (rho_f V g) is subtracted from the weight.
        overlap_tolerance: largest initial overlap accepted, relative to the smaller radius.
        restitution, friction: optional per-pair tables overriding the materials' values.
        free_flight: let :meth:`advance` take one step instead of sub-cycling while no
            particle can reach a wall or another particle within the fluid step (few
            particles only; with no contact the held force is constant and one
            velocity-Verlet step is exact).
        threads: threads of the compiled loops (the trajectory is the same, bit for bit,
            for any count above one; one thread runs the serial kernels); default
            :func:`fdcoupling.dem.threads.default_threads`.
        sort_interval: steps between sorts of the particles in space (0: never). A run
            works on a copy of the particles in that order and gives the state back in the
            caller's rows at its end, so nobody outside sees the order (the trajectory is
            the caller's order's to round-off: another summation order); not done below
            ``SORT_MIN_PARTICLES`` particles.
    """

    #: free flight is only looked for up to this many particles (brute-force gaps)
    FREE_FLIGHT_MAX_PARTICLES = 32

    #: every rank holds every particle's current state (the LAMMPS engine's may not)
    gathers = True

    force = registered("force")
    torque = registered("torque")
    external_force = registered("external_force")
    external_torque = registered("external_torque")
    wall_history = registered("wall_history")

    def __init__(
        self,
        particles: Particles,
        materials: Sequence[Material],
        *,
        walls: Walls | None = None,
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        models: Models = Models(),  # noqa: B008 (an immutable NamedTuple)
        interactions: Interactions | None = None,
        dt: float | None = None,
        allow_large_dt: bool = False,
        skin: float | None = None,
        fluid_density: float | None = None,
        overlap_tolerance: float = 0.01,
        restitution: np.ndarray | None = None,
        friction: np.ndarray | None = None,
        free_flight: bool = FREE_FLIGHT,
        threads: int | None = None,
        sort_interval: int = SORT_INTERVAL,
    ) -> None:
        self.threads = check_threads(threads)
        if not (isinstance(sort_interval, int | np.integer) and sort_interval >= 0):
            raise InputError(f"dem: sort_interval must be an integer >= 0 (0: never sort), "
                             f"got {sort_interval!r}")
        self.sort_interval = int(sort_interval)
        self.particles = p = particles
        self.materials = list(materials)
        self.table = PairTable.from_materials(self.materials, restitution, friction)
        self.walls = walls if walls is not None else Walls()
        self.models = models
        if models.normal not in ("hertz", "linear"):
            raise InputError("dem: normal model must be 'hertz' or 'linear', "
                             f"got {models.normal!r}")
        self.interactions = interactions or Interactions()
        if models.normal == "linear" and not self.interactions.k_n > 0:
            raise InputError("dem: the linear normal model needs interactions.k_n > 0")
        check_material_ids(len(self.materials), particle=p.material, wall=self.walls.materials)
        g = np.zeros(3)
        g[: len(gravity)] = gravity
        self.gravity = g
        if p.dim == 2 and g[2] != 0:
            raise InputError("dem: 2D disks need gravity in the x-y plane")
        volume = p.mass / p.density
        self.fluid_density = fluid_density
        self.m_eff = p.mass - (fluid_density * volume if fluid_density else 0.0)

        self.rayleigh_time = particle_rayleigh_time(p, self.materials)
        self.dt = choose_step(dt, self.rayleigh_time, allow_large_dt)
        self.allow_large_dt = allow_large_dt
        self.overlap_tolerance = overlap_tolerance
        self.skin = float(skin if skin is not None else SKIN_FRACTION * p.radius.min())

        self._check_initial(overlap_tolerance)
        self._set_laws(models, self.interactions)
        self._moving_walls = self.walls.moving
        self._mesh_speed = float(np.max(np.linalg.norm(self.walls.triangle_info[:, 2:5], axis=1),
                                        initial=0.0))
        n = len(p)
        for name in _PER_PARTICLE:  # in the particles' registry: they grow with them
            p.register(name, (3,))
        p.register("wall_history", (self.walls.num_primitives, 3))
        p.register("lubricated", fill=1.0)
        self.wall_force = np.zeros((len(self.walls), 3))
        self.mesh_pairs = (np.empty(0, np.int64), np.empty(0, np.int64))
        self.mesh_history = np.zeros((0, 3))
        self._mesh_keys = np.empty(0, np.int64)
        self.charge = p.charge if p.charge is not None else np.zeros(n)
        self.pairs = (np.empty(0, np.int64), np.empty(0, np.int64))
        self.pair_history = np.zeros((0, 3))
        self._keys = np.empty(0, np.int64)
        self.stats = NeighbourStats()
        self.free_flight = bool(free_flight)
        self.free_flight_steps = 0
        self.time = 0.0
        self._time_build = 0.0
        self.step_count = 0
        self.contacts = 0
        self._order = np.empty(0, np.int64)  # run's row k is the caller's row _order[k]
        self._sorted_at = 0
        self._rebuild()
        self._compute_forces()

    def _set_laws(self, models: Models, it: Interactions) -> None:
        """Check and freeze the laws and their parameters into the compiled kernels."""
        if models.lubrication and not (it.viscosity > 0 and it.lubrication_range
                                       > it.lubrication_min_gap > 0):
            raise InputError(
                "dem: lubrication needs interactions.viscosity > 0 and lubrication_range > "
                f"lubrication_min_gap > 0; got {it.viscosity:g} Pa s, {it.lubrication_range:g} "
                f"m, {it.lubrication_min_gap:g} m")
        self.models, self.interactions = models, it
        self.reach = self.skin + it.reach(models)
        params = np.zeros(len(PARAM))
        for name in PARAM:
            if name == "cos_theta":
                params[PARAM[name]] = math.cos(it.contact_angle)
            elif name not in ("dt", "planar"):
                params[PARAM[name]] = getattr(it, name)
        params[PARAM["dt"]] = self.dt
        params[PARAM["planar"]] = float(self.particles.dim == 2)
        self.params = params
        self._kernels = make_kernels(models, self.threads > 1)

    def enable_lubrication(self, viscosity: float, cutoff: float, min_gap: float,
                           rows: np.ndarray | None = None) -> None:
        """Switch the squeeze-film correction on (the coupling does, knowing the fluid and
        its mesh): it acts from the gap ``cutoff`` (m) down and stops growing below
        ``min_gap`` (m), between the particles ``rows`` and against the walls (default:
        every particle, and those added later; with ``rows``, particles added later feel it
        only once :meth:`lubricate` says so). The neighbour list is rebuilt with the longer
        reach (for the lubricated particles only); the forces of the current step are kept
        (the correction enters at the next force evaluation).
        """
        it = dataclasses.replace(self.interactions, viscosity=float(viscosity),
                                 lubrication_range=float(cutoff),
                                 lubrication_min_gap=float(min_gap))
        p = self.particles
        if rows is None:
            p.register("lubricated", fill=1.0)[...] = 1.0
        else:
            p.register("lubricated", fill=0.0)[...] = 0.0
        self._set_laws(self.models._replace(lubrication=True), it)
        self.lubricate(slice(None) if rows is None else rows)

    def lubricate(self, rows) -> None:
        """Let the particles ``rows`` (the caller's rows) feel the lubrication law too; the
        neighbour list is rebuilt."""
        self.particles["lubricated"][rows] = 1.0
        self._rebuild()

    def add(self, new: Particles) -> None:
        """Insert particles (pouring): they join with no contacts and no history.

        Raises:
            InputError: a new particle overlaps a wall or another particle, or is smaller
                than the DEM time step allows.
        """
        p = self.particles
        n_old = len(p)
        p.append(new)
        n = len(p)
        check_inserted(self.dt, p, self.materials, self.allow_large_dt)
        volume = p.mass / p.density
        self.m_eff = p.mass - (self.fluid_density * volume if self.fluid_density else 0.0)
        self.charge = p.charge if p.charge is not None else np.zeros(n)
        self._check_initial(self.overlap_tolerance, first=n_old)
        self._order = np.empty(0, np.int64)  # the next run sorts them all afresh
        self._rebuild()
        # gravity (and buoyancy) act on the new particles from their first step
        self.force[n_old:] = self.m_eff[n_old:, None] * self.gravity[None, :]
        if p.dim == 2:
            self.force[:, 2] = 0.0

    def gather(self) -> None:
        """Every particle's state on every rank: this engine keeps it so (the LAMMPS
        engine's counterpart gathers it)."""

    # -- state (checkpoints) ------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        """The complete dynamic state: particles, forces, contact history, neighbour lists,
        wall positions (arrays; scalars as 0-d arrays)."""
        state = {f"dem.{k}": np.array(getattr(self, k))
                 for k in _STATE_ARRAYS + _STATE_SCALARS + _ORDER_STATE}
        state.update(self.particles.state_dict())
        state["dem.pairs_i"], state["dem.pairs_j"] = self.pairs
        state["dem.mesh_pairs_p"], state["dem.mesh_pairs_t"] = self.mesh_pairs
        state["walls.plane_array"] = self.walls.plane_array
        state["walls.vertices"] = self.walls.vertices
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict`; particles it holds beyond this system's (poured
        after the start) are added first."""
        p = self.particles
        n = len(p)
        if len(state["particles.x"]) > n:
            extra = slice(n, None)
            for k in ("x", "v", "omega"):  # the first ones where they were, then the others
                getattr(p, k)[...] = state[f"particles.{k}"][:n]
            self.add(Particles.create(state["particles.x"][extra],
                                      state["particles.radius"][extra],
                                      state["particles.density"][extra],
                                      material=state["particles.material"][extra], dim=p.dim))
        p.load_state_dict(state)
        for k in _STATE_ARRAYS:
            setattr(self, k, state[f"dem.{k}"].copy())
        for k in _STATE_SCALARS:
            setattr(self, k, type(getattr(self, k))(state[f"dem.{k}"]))
        self._order = state.get("dem._order", np.empty(0, np.int64)).astype(np.int64)
        self._sorted_at = int(state.get("dem._sorted_at", 0))
        self.pairs = (state["dem.pairs_i"].copy(), state["dem.pairs_j"].copy())
        self.mesh_pairs = (state["dem.mesh_pairs_p"].copy(), state["dem.mesh_pairs_t"].copy())
        self.walls.plane_array[...] = state["walls.plane_array"]
        self.walls.vertices[...] = state["walls.vertices"]
        self._near_wall = self._near_walls(self._x_build)

    # -- set-up checks --------------------------------------------------------------------
    def _check_initial(self, tolerance: float, first: int = 0) -> None:
        """Refuse particles (from index ``first`` on) outside or in a wall, or overlapping
        another particle by more than ``tolerance`` of the smaller radius."""
        p = self.particles
        if len(self.walls):
            dist = self.walls.distances(p.x)
            dist[:first] = np.inf
            outside = dist < 0
            if outside.any():
                i, k = np.argwhere(outside)[0]
                raise InputError(f"dem: particle {i} at {p.x[i].tolist()} is outside wall "
                                 f"{self.walls.names[k]!r}")
            over = (p.radius[:, None] - dist) > tolerance * p.radius[:, None]
            if over.any():
                i, k = np.argwhere(over)[0]
                raise InputError(f"dem: particle {i} overlaps wall {self.walls.names[k]!r} by "
                                 f"{p.radius[i] - dist[i, k]:.3g} m (> {tolerance:g} r)")
        if len(self.walls.triangles):
            ip, it, dist = self.walls.mesh_distances(p.x, p.radius, 0.0)
            over = (p.radius[ip] - dist > tolerance * p.radius[ip]) & (ip >= first)
            if over.any():
                k = int(np.argmax(over))
                name = self.walls.names[self.walls.num_primitives
                                        + int(self.walls.triangle_info[it[k], 0])]
                raise InputError(f"dem: particle {ip[k]} overlaps wall mesh {name!r} by "
                                 f"{p.radius[ip[k]] - dist[k]:.3g} m (> {tolerance:g} r)")
        pi, pj = build_pairs(p.x, p.radius, 0.0)
        if len(pi):
            d = np.linalg.norm(p.x[pi] - p.x[pj], axis=1)
            overlap = p.radius[pi] + p.radius[pj] - d
            limit = tolerance * np.minimum(p.radius[pi], p.radius[pj])
            bad = (overlap > limit) & (np.maximum(pi, pj) >= first)
            if bad.any():
                k = int(np.argmax(bad))
                raise InputError(f"dem: particles {pi[k]} and {pj[k]} overlap by "
                                 f"{overlap[k]:.3g} m (> {tolerance:g} of the smaller radius); "
                                 "place them apart or raise overlap_tolerance")

    def elastic_energy(self) -> float:
        """Energy stored in the normal springs of all contacts (Hertz: 8/15 Y* sqrt(R*)
        delta^(5/2); linear: k delta^2 / 2). Tangential springs are not counted."""
        p, t = self.particles, self.table
        pi, pj = self.pairs
        delta = p.radius[pi] + p.radius[pj] - np.linalg.norm(p.x[pi] - p.x[pj], axis=1)
        on = delta > 0
        r_star = (p.radius[pi] * p.radius[pj] / (p.radius[pi] + p.radius[pj]))[on]
        y_star = t.y_star[p.material[pi[on]], p.material[pj[on]]]
        deltas, r_stars, y_stars = [delta[on]], [r_star], [y_star]
        if len(self.walls):
            dw = p.radius[:, None] - self.walls.distances(p.x)
            i, k = np.nonzero(dw > 0)
            deltas.append(dw[i, k])
            r_stars.append(p.radius[i])
            y_stars.append(t.y_star[p.material[i], self.walls.materials[k]])
        delta, r_star, y_star = map(np.concatenate, (deltas, r_stars, y_stars))
        if self.models.normal == "linear":
            return float(0.5 * self.interactions.k_n * np.sum(delta**2))
        return float(8.0 / 15.0 * np.sum(y_star * np.sqrt(r_star) * delta**2.5))

    def energy(self) -> float:
        """Kinetic plus elastic energy (conserved without damping, friction and gravity)."""
        return self.particles.kinetic_energy() + self.elastic_energy()

    # -- the step -------------------------------------------------------------------------
    def _rebuild(self) -> None:
        p = self.particles
        lubricated = p["lubricated"]
        if self.models.lubrication and not np.all(lubricated):
            # only lubricated pairs need the film's range: half of it on each such particle
            # (a pair with one lubricated particle is listed a little early; harmless)
            laws = self.models._replace(lubrication=False)
            radius = p.radius + 0.5 * self.interactions.lubrication_range * lubricated
            pi, pj = build_pairs(p.x, radius, self.skin + self.interactions.reach(laws))
        else:
            pi, pj = build_pairs(p.x, p.radius, self.reach)
        keys = pair_keys(p.ids, pi, pj)
        self.pair_history = transfer_history(self.pairs[0], self._keys, self.pair_history,
                                             pi, keys, len(p))
        self.pairs, self._keys = (pi, pj), keys
        if len(self.walls.triangles):
            mp, mt = self.walls.mesh_distances(p.x, p.radius, self.reach)[:2]
            mkeys = p.ids[mp] * np.int64(2**31) + mt
            self.mesh_history = transfer_history(self.mesh_pairs[0], self._mesh_keys,
                                                 self.mesh_history, mp, mkeys, len(p))
            self.mesh_pairs, self._mesh_keys = (mp, mt), mkeys
        self._x_build = p.x.copy()
        self._near_wall = self._near_walls(p.x)
        self.wall_history[~self._near_wall] = 0.0  # out of reach: no contact to remember
        self._time_build = self.time
        self.stats.builds += 1
        vmax = float(np.sqrt(np.max(np.sum(p.v**2, axis=1), initial=0.0)))
        self.stats.estimate = self.skin / (2 * vmax * self.dt) if vmax > 0 else math.inf

    def _near_walls(self, x: np.ndarray) -> np.ndarray:
        """Which particles at ``x`` are within the list's reach of a plane or cylinder: only
        they can touch one before the next build (a particle moves less than skin / 2
        until then), so the wall loop skips the others (all are near when walls move)."""
        n, w = len(x), self.walls
        if self._moving_walls or not w.num_primitives:
            return np.full(n, w.num_primitives > 0)
        gap = w.distances(x) - self.particles.radius[:, None]
        return np.any(gap < self.reach, axis=1)

    @property
    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The Verlet list: pairs (i[k], j[k]), i < j."""
        return self._pairs.i, self._pairs.j

    @pairs.setter
    def pairs(self, pairs: tuple[np.ndarray, np.ndarray]) -> None:
        pi, pj = pairs
        if self._kernels.threaded:  # the pairs in blocks that threads can share out
            self._pairs = PairList(pi, pj, *pair_blocks(pi, pj, len(self.particles)))
        else:  # the serial kernels run over (i, j) alone
            none = np.empty(0, np.int64)
            self._pairs = PairList(pi, pj, none, none, none, np.zeros(1, np.int64))

    def _bodies(self) -> Bodies:
        p = self.particles
        return Bodies(p.x, p.v, p.omega, p.radius, p.mass, p.inertia, p.material, self.charge,
                      p["lubricated"], self._near_wall)

    def _loads(self) -> Loads:
        return Loads(self.force, self.torque, self.wall_force, self.m_eff, self.gravity,
                     self.external_force, self.external_torque)

    def _compute_forces(self) -> None:
        p, t, w = self.particles, self.table, self.walls
        bodies = self._bodies()
        with using_threads(self.threads):
            self.contacts = self._kernels.force(
                bodies, self._pairs, self.pair_history, w.plane_array, w.cylinder_array,
                self.wall_history, t, self.params, self._loads(), p.dim == 2)
        if len(self.walls.triangles):
            mp, mt = self.mesh_pairs
            self.contacts += self._kernels.mesh(
                bodies, mp, mt, w.vertices, w.triangles, w.triangle_info, self.mesh_history, t,
                self.params, self.force, self.torque, self.wall_force, w.num_primitives)
            if p.dim == 2:
                self.force[:, 2] = 0.0
                self.torque[:, :2] = 0.0

    def step(self) -> None:
        """One velocity-Verlet step of length ``dt``."""
        with using_threads(self.threads):
            self._step()

    def _step(self) -> None:
        p = self.particles
        dmax2 = self._kernels.initial_integrate(p.x, p.v, p.omega, self.force, self.torque,
                                                p.mass, p.inertia, self.dt, self._x_build)
        if self._moving_walls:
            self.walls.move(self.dt)
        # moving meshes use up the skin too
        drift = self._mesh_speed * (self.time + self.dt - self._time_build)
        if dmax2 > (0.5 * self.skin) ** 2 or (drift and math.sqrt(dmax2) + drift > 0.5 * self.skin):
            self._rebuild()
        self._compute_forces()
        self._kernels.final_integrate(p.v, p.omega, self.force, self.torque, p.mass,
                                      p.inertia, self.dt)
        self.time += self.dt
        self.step_count += 1
        self.stats.steps += 1

    def run(self, nsteps: int) -> None:
        """``nsteps`` steps (compiled in one loop between list rebuilds when the walls are
        fixed planes and cylinders; step by step otherwise), on the particles sorted in
        space every ``sort_interval`` steps when there are enough of them."""
        with using_threads(self.threads):
            if self.sort_interval and len(self.particles) >= SORT_MIN_PARTICLES:
                self._run_in_space_order(nsteps)
            else:
                self._run(nsteps)

    def _run_in_space_order(self, nsteps: int) -> None:
        """Run on a copy of the particles in space order; the caller's arrays keep their
        rows and get the state back at the end. The order is kept between runs (and in
        checkpoints), so consecutive runs see the same frame, bit for bit."""
        outside, m_eff, charge = self.particles, self.m_eff, self.charge
        if len(self._order) != len(outside):
            self._order = np.arange(len(outside))
            self._sorted_at = self.step_count - self.sort_interval  # due now
        self._reorder(self._order)
        try:
            left = nsteps
            while left > 0:
                if self.step_count - self._sorted_at >= self.sort_interval:
                    p = self.particles
                    rows = space_order(p.x, bin_grid(p.x, p.radius, self.reach)[1])
                    self._reorder(rows)
                    self._order = self._order[rows]
                    self._sorted_at = self.step_count
                    self._rebuild()  # the list in the new order (history by permanent keys)
                piece = min(left, self._sorted_at + self.sort_interval - self.step_count)
                self._run(piece)
                left -= piece
        finally:
            self._give_back(outside, m_eff, charge)

    def _reorder(self, rows: np.ndarray) -> None:
        """Renumber the DEM's particles: the new row k is the current row ``rows[k]``."""
        self.particles = self.particles.take(rows, _CARRIED)
        self.m_eff, self.charge, self._x_build, self._near_wall = (
            np.take(a, rows, axis=0) for a in (self.m_eff, self.charge, self._x_build,
                                               self._near_wall))
        self._renumber(_inverse(rows))

    def _give_back(self, outside: Particles, m_eff: np.ndarray, charge: np.ndarray) -> None:
        """The state into the caller's particles, in their rows."""
        order, inside = self._order, self.particles
        back = _inverse(order)  # the caller's row r is row back[r] here
        for name in ("x", "v", "omega"):
            np.take(getattr(inside, name), back, axis=0, out=getattr(outside, name),
                    mode="clip")  # in place (other layers may hold the arrays); not buffered
        for name in _CARRIED:
            np.take(inside[name], back, axis=0, out=outside[name], mode="clip")
        x_build = np.take(self._x_build, back, axis=0)
        self._near_wall = np.take(self._near_wall, back, axis=0)
        self.particles, self.m_eff, self.charge, self._x_build = outside, m_eff, charge, x_build
        self._renumber(order)

    def _renumber(self, new_row: np.ndarray) -> None:
        """The pair and wall-mesh lists of particles that moved to rows ``new_row[old]``."""
        pi, pj, self.pair_history = renumber_pairs(new_row, *self.pairs, self.pair_history)
        self.pairs = (pi, pj)
        mp, mt = self.mesh_pairs
        self.mesh_pairs = (new_row[mp], mt)

    def _run(self, nsteps: int) -> None:
        if self._moving_walls or len(self.walls.triangles):
            for _ in range(nsteps):
                self._step()
            return
        p, t, w = self.particles, self.table, self.walls
        left = nsteps
        while left > 0:
            done, contacts, rebuild = self._kernels.run(
                left, self.dt, (0.5 * self.skin) ** 2, self._bodies(), self._pairs,
                self.pair_history, w.plane_array, w.cylinder_array, self.wall_history, t,
                self.params, self._loads(), p.dim == 2, self._x_build)
            self.time += done * self.dt
            self.step_count += done
            self.stats.steps += done
            left -= done
            if done:
                self.contacts = contacts
            if rebuild:  # the step that was stopped: positions moved, forces not yet
                self._rebuild()
                self._compute_forces()
                self._kernels.final_integrate(p.v, p.omega, self.force, self.torque, p.mass,
                                              p.inertia, self.dt)
                self.time += self.dt
                self.step_count += 1
                self.stats.steps += 1
                left -= 1


    def _out_of_reach(self, dt: float) -> bool:
        """True when no particle can come within reach of a wall or another particle
        during ``dt`` (bound: |v| dt + |F/m| dt^2 / 2 with the held force)."""
        p = self.particles
        if (self.contacts or len(p) > self.FREE_FLIGHT_MAX_PARTICLES or self._moving_walls
                or len(self.walls.triangles)):
            return False
        speed = np.linalg.norm(p.v, axis=1)
        accel = np.linalg.norm(self.force, axis=1) / p.mass
        travel = speed * dt + 0.5 * accel * dt * dt
        if len(self.walls):
            gap = self.walls.distances(p.x) - p.radius[:, None]
            if np.any(gap <= (travel + self.reach)[:, None]):
                return False
        if len(p) > 1:
            dist = np.linalg.norm(p.x[:, None, :] - p.x[None, :, :], axis=2)
            gap = dist - p.radius[:, None] - p.radius[None, :]
            np.fill_diagonal(gap, np.inf)
            if np.any(gap <= travel[:, None] + travel[None, :] + self.reach):
                return False
        return True

    def advance(self, dt_fluid: float, external_force: np.ndarray | None = None,
                external_torque: np.ndarray | None = None) -> int:
        """Sub-cycle over one fluid step with the external force and torque held.

        Runs n = ceil(dt_fluid / dt) steps of dt_fluid / n (never longer than dt), so the
        particles arrive exactly at the new fluid time; with ``free_flight`` one step while
        nothing is within reach. Returns n.
        """
        n = max(1, math.ceil(dt_fluid / self.dt - 1e-9))
        saved = self.dt
        new_force = 0.0 if external_force is None else np.asarray(external_force)
        new_torque = 0.0 if external_torque is None else np.asarray(external_torque)
        # the new external force enters at once (first half kick included), without
        # re-evaluating the contacts (that would advance their tangential springs twice)
        self.force += new_force - self.external_force
        self.torque += new_torque - self.external_torque
        self.external_force[:] = new_force
        self.external_torque[:] = new_torque
        if self.particles.dim == 2:
            self.force[:, 2] = 0.0
            self.torque[:, :2] = 0.0
        if n > 1 and self.free_flight and self._out_of_reach(dt_fluid):
            n = 1
            self.free_flight_steps += 1
        sub = dt_fluid / n
        self.dt = sub
        self.params[PARAM["dt"]] = sub
        try:
            self.run(n)  # the compiled loop between list rebuilds
        finally:
            self.dt = saved
            self.params[PARAM["dt"]] = saved
        return n


def _inverse(rows: np.ndarray) -> np.ndarray:
    """The inverse permutation: ``_inverse(rows)[rows[k]] == k``."""
    inverse = np.empty_like(rows)
    inverse[rows] = np.arange(len(rows))
    return inverse
