# SPDX-License-Identifier: MIT
"""The DEM on LAMMPS, for particle counts that outgrow one process.

:class:`LammpsDEM` takes the particles, materials, walls and laws of :class:`~fdcoupling.
dem.system.DEM` and runs them in LAMMPS (the optional extra ``fdcoupling[lammps]``), whose
spatial decomposition spreads the particles over the ranks of its communicator. The laws
map one to one onto ``pair_style granular`` and ``fix wall/gran granular``:

- Hertz normal force with the pair's Y* (``hertz/material``) and the restitution damping
  of the built-in engine (``damping coeff_restitution``: sqrt(5) |beta| sqrt(m* k_n) with
  k_n = 4/3 Y* sqrt(R* delta) is LIGGGHTS' 2 sqrt(5/6) |beta| sqrt(m* S_n));
- Mindlin tangential stiffness k_t = 8 G* sqrt(R* delta) with the Coulomb cap, its
  dashpot the normal one times sqrt(S_t / S_n) = 2 sqrt(G* / Y*) as in the built-in
  engine, in LAMMPS' incremental form (``mindlin/force``): it slides as the built-in
  engine does, where the displacement form keeps the dashpot's share in the spring and
  turns the friction of a damped impact forward at first (docs/method.md); a sticking
  contact whose overlap changes differs (the built-in spring force scales with the
  contact radius, the increment does not);
- rolling resistance as a spring–dashpot–slider (``rolling sds``) whose slider is the
  built-in constant torque mu_r R* F_n; the spring (the Mindlin stiffness at an overlap of
  :data:`ROLLING_OVERLAP` R*) and its critical dashpot only shape the first instants of a
  roll;
- ``limit_force`` as ``limit_damping``; planes with axis-aligned normals as ``xplane`` …
  ``zplane``, two facing planes of one axis and material as one fix (``xplane lo hi``:
  LAMMPS loops over the particles once per fix and step, which was most of its step in a
  box of six walls), its load split between them by the side of each contact;
  cylinders along a coordinate axis as a ``region cylinder`` wall.

LAMMPS mixes each pair's and each wall's coefficients as if both sides were one material,
so every type pair is given the modulus and Poisson ratio of a material whose self-mixed
Y* and G* are the pair's (:func:`equivalent_material`).

Not available here (refused with a message): disks (2D), the linear normal law, the
cohesion, repulsion and lubrication laws, triangulated and moving walls, external torques.
The particles' arrays are gathered onto every rank after each advance (as the built-in
engine holds them): the coupling reads them as it reads the built-in engine's. With
``gather=False`` a rank updates only the particles LAMMPS gives it (:attr:`LammpsDEM.
owned_rows`; the coupling's distributed phase fields take those,
:class:`~fdcoupling.coupling.unresolved.fields.PhaseFields`), the registry's fields follow
each particle that changes rank, and :meth:`LammpsDEM.gather` brings every particle's
state to every rank when a whole view is wanted (output, checkpoints).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from fdcoupling.dem.contact.kernels import Models
from fdcoupling.dem.materials import Material, PairTable, check_material_ids
from fdcoupling.dem.particles import Particles
from fdcoupling.dem.system import SKIN_FRACTION
from fdcoupling.dem.timestep import check_inserted, choose_step, particle_rayleigh_time
from fdcoupling.dem.walls import Walls
from fdcoupling.errors import InputError

__all__ = ["GATHER", "ROLLING_OVERLAP", "LammpsDEM", "check_mappable", "equivalent_material",
           "lammps_available"]

#: the rolling spring's stiffness is the Mindlin one at this overlap, relative to R*
ROLLING_OVERLAP = 1e-3
#: gather every particle onto every rank after each run (the built-in engine's view)
GATHER = True
_AXES = "xyz"
_INSTALL = 'the LAMMPS engine needs LAMMPS: pip install "fdcoupling[lammps]"'


class _WallFix(NamedTuple):
    """A ``fix wall/gran`` and the walls it stands for."""

    fix: str  #: its LAMMPS id
    rows: tuple[int, ...]  #: the walls' rows in ``wall_force``: one, or a low and a high plane
    axis: int  #: the planes' normal axis
    split: float  #: contacts above it along ``axis`` are the high plane's


def lammps_available() -> bool:
    """Whether the ``lammps`` module can be imported."""
    try:
        _import_lammps()
    except ImportError:
        return False
    return True


def _import_lammps():
    try:  # the DOLFINx wheel's MPI first, so that LAMMPS shares it
        import dolfinx_solver  # noqa: F401
    except ModuleNotFoundError:
        pass
    import lammps

    return lammps


def equivalent_material(y_star: float, g_star: float) -> tuple[float, float]:
    """Young's modulus and Poisson ratio of the material whose self-mixed effective moduli
    are ``y_star`` = Y / (2 (1 - nu^2)) and ``g_star`` = Y / (4 (2 - nu)(1 + nu))."""
    ratio = g_star / y_star
    nu = (4.0 * ratio - 1.0) / (2.0 * ratio - 1.0)
    return 2.0 * (1.0 - nu * nu) * y_star, nu


def _num(value) -> str:
    """A number as LAMMPS reads it back exactly."""
    return repr(float(value))


def _restitution(beta: float) -> float:
    """The coefficient of restitution of ``beta`` = ln e / sqrt(ln^2 e + pi^2)."""
    return math.exp(beta * math.pi / math.sqrt(1.0 - beta * beta)) if beta < 0 else 1.0


class LammpsDEM:
    """A DEM system of spheres run by LAMMPS on the ranks of ``comm``.

    The arguments are :class:`~fdcoupling.dem.system.DEM`'s (``dt`` and ``skin`` default
    the same way); the laws it cannot map are refused.

    Args:
        comm: the ranks LAMMPS spreads the particles over (an mpi4py communicator; None:
            every rank of the world).
        particles: the particle state; its arrays are updated after every run.
        materials: material types, indexed by ``particles.material`` and the walls.
        gather: update every particle on every rank after each run; False: only the
            particles this rank owns (:attr:`owned_rows`), the others' rows left as they
            were until :meth:`gather`.
    """

    def __init__(self, comm, particles: Particles, materials: Sequence[Material], *,
                 walls: Walls | None = None, gravity: Sequence[float] = (0.0, 0.0, -9.81),
                 models: Models = Models(),  # noqa: B008 (an immutable NamedTuple)
                 dt: float | None = None, allow_large_dt: bool = False,
                 skin: float | None = None, fluid_density: float | None = None,
                 restitution: np.ndarray | None = None,
                 friction: np.ndarray | None = None, gather: bool = GATHER) -> None:
        p = self.particles = particles
        self.walls = walls if walls is not None else Walls()
        check_mappable(p.dim, models, self.walls)
        lammps = _import_lammps()
        from mpi4py import MPI  # after LAMMPS: the DOLFINx wheel's MPI comes first

        comm = MPI.COMM_WORLD if comm is None else comm
        self.comm = comm
        self._mpi_finalized = MPI.Is_finalized
        self.materials = list(materials)
        self.table = PairTable.from_materials(self.materials, restitution, friction)
        self.models = models
        check_material_ids(len(self.materials), particle=p.material, wall=self.walls.materials)
        self.gravity = np.zeros(3)
        self.gravity[: len(gravity)] = gravity
        self.fluid_density = fluid_density
        self.m_eff = p.mass - (fluid_density * p.mass / p.density if fluid_density else 0.0)
        self.rayleigh_time = particle_rayleigh_time(p, self.materials)
        self.dt = choose_step(dt, self.rayleigh_time, allow_large_dt)
        self.allow_large_dt = allow_large_dt
        self.skin = float(skin if skin is not None else SKIN_FRACTION * p.radius.min())
        self.threads = 1
        self.time = 0.0
        self.step_count = 0
        self.contacts = 0
        self.wall_force = np.zeros((len(self.walls), 3))
        self.external_force = np.zeros((len(p), 3))
        self._lammps = lammps
        self._lmp = None
        self._timestep = None  # the step LAMMPS was last set up with
        self._wall_fixes: list[_WallFix] = []
        self.gathers = bool(gather)
        #: the rows of the particles whose state this rank keeps up to date (every row
        #: where the engine gathers); None until LAMMPS has placed them
        self.owned_rows: np.ndarray | None = None
        # LAMMPS talks on a communicator of its own: it does not duplicate the one it is
        # given (a message in flight on ``comm`` reached its exchange of particles, tested)
        self._lammps_comm = comm.Dup()
        self._start()

    # -- set-up -------------------------------------------------------------------------
    def _start(self, restart: Path | None = None) -> None:
        """Start LAMMPS with the particles (or the state of a ``restart`` file) and the
        laws, and evaluate the forces of the start."""
        self._close_lammps()
        self.owned_rows = None  # every row is this rank's to start from
        self._lmp = lmp = self._lammps.lammps(comm=self._lammps_comm, cmdargs=[
            "-log", "none", "-screen", "none", "-nocite"])
        # the ranks' parts are columns along gravity: a settled bed spreads over all of them
        grid = ["*", "*", "*"]
        if np.count_nonzero(self.gravity) == 1:
            grid[int(np.flatnonzero(self.gravity)[0])] = "1"
        lmp.command("processors " + " ".join(grid))
        if restart is None:
            self._create()
        else:  # atoms, pair coefficients, groups, regions and the contact history
            lmp.command(f"read_restart {restart}")
            # the restart file does not keep the pair style's global cut-off, and reading
            # it leaves that member unset (LAMMPS 2025.7.22, PairGranular::cutoff_global):
            # a value of the heap then became the contact range: mostly 0, inf in 12 of 212
            # re-reads ("box size << cutoff"; on two ranks a hang, one rank stopping);
            # naming the same style again only sets it (-1: from the radii), keeping the
            # coefficients
            lmp.command("pair_style granular")
        # ghosts within two of the largest radii and the skin (a restart file does not
        # keep the cut-off the pair style set)
        ghost = 2 * float(self.particles.radius.max()) + self.skin
        lmp.commands_string("\n".join([
            f"comm_modify vel yes cutoff {_num(ghost)}",
            f"neighbor {_num(self.skin)} bin", "neigh_modify delay 0 every 1 check yes",
            "fix integrate all nve/sphere",
            "fix external all external pf/array 1",
            "compute contacts all contact/atom",
        ]))
        g = np.linalg.norm(self.gravity)
        if g > 0:
            lmp.command("fix gravity all gravity " + " ".join(
                [_num(g), "vector", *map(_num, self.gravity / g)]))
        self._wall_fixes = self._make_walls(regions=restart is None)
        lmp.command(f"timestep {_num(self.dt)}")
        lmp.command("run 0 post no")  # fix external's array exists from the first set-up on
        self._owned_external()[:] = self._held_force(self.external_force)
        lmp.command("run 0 post no")  # the forces, contacts and wall loads of the start
        self._timestep = self.dt
        self._gather()

    def _create(self) -> None:
        """The box, the particles and their pair laws."""
        p, lmp = self.particles, self._lmp
        lower, upper = self._box()
        lmp.commands_string("\n".join([
            "units si", "atom_style sphere", "atom_modify map array", "boundary m m m",
            "newton off",
            "region box block " + " ".join(f"{_num(lo)} {_num(hi)}"
                                           for lo, hi in zip(lower, upper, strict=True)),
            f"create_box {len(self.materials)} box",
        ]))
        n = len(p)
        lmp.create_atoms(n, list(range(1, n + 1)), (p.material + 1).tolist(),
                         p.x.ravel().tolist(), v=p.v.ravel().tolist())
        if lmp.get_natoms() != n:
            raise InputError(f"dem: LAMMPS created {lmp.get_natoms()} of {n} particles")
        rows = self._local_rows()
        self._owned("radius")[:] = p.radius[rows]
        self._owned("rmass")[:] = p.mass[rows]
        self._owned("omega")[:] = p.omega[rows]
        lmp.commands_string("\n".join([
            "pair_style granular",
            *(f"pair_coeff {i + 1} {j + 1} {self._law(i, j)}"
              for i in range(len(self.materials)) for j in range(i, len(self.materials))),
            *(f"group material{k} type {k + 1}" for k in np.unique(p.material)),
        ]))

    def _box(self) -> tuple[np.ndarray, np.ndarray]:
        """A box around the particles and the planes (LAMMPS shrink-wraps it as they move)."""
        p = self.particles
        margin = 2 * float(p.radius.max())
        lower = p.x.min(axis=0) - margin
        upper = p.x.max(axis=0) + margin
        for row in self.walls.plane_array:
            axis = int(np.argmax(np.abs(row[3:6])))
            lower[axis] = min(lower[axis], row[axis] - margin)
            upper[axis] = max(upper[axis], row[axis] + margin)
        return lower, upper

    def _pair_moduli(self, i: int, j: int) -> tuple[float, float, float, float]:
        """E and nu of the equivalent material, e and mu of the pair of types i, j."""
        t = self.table
        young, nu = equivalent_material(t.y_star[i, j], t.g_star[i, j])
        return young, nu, _restitution(float(t.beta[i, j])), float(t.friction[i, j])

    def _law(self, i: int, j: int, wall: bool = False) -> str:
        """The granular model of the pair of material types i, j (j a wall's material)."""
        t, p = self.table, self.particles
        young, nu, e, mu = self._pair_moduli(i, j)
        law = f"hertz/material {_num(young)} {_num(e)} {_num(nu)} damping coeff_restitution"
        if self.models.tangential:
            dashpot = 2 * math.sqrt(t.g_star[i, j] / t.y_star[i, j])
            law += f" tangential mindlin/force NULL {_num(dashpot)} {_num(mu)}"
        else:
            law += " tangential linear_nohistory 0.0 0.0"
        if self.models.rolling:
            # R* and m* of the smallest spheres of these types (of all, for a type without
            # particles: such a pair never meets, LAMMPS wants finite numbers all the same)
            of_type = [p.material == k if np.any(p.material == k) else slice(None)
                       for k in (i, j)]
            small = [float(p.radius[rows].min()) for rows in of_type]
            light = [float(p.density[rows].min()) for rows in of_type]
            r_star = small[0] if wall else small[0] * small[1] / (small[0] + small[1])
            mass = [4.0 / 3.0 * math.pi * r**3 * rho for r, rho in zip(small, light,
                                                                       strict=True)]
            m_star = mass[0] if wall else mass[0] * mass[1] / (mass[0] + mass[1])
            k_roll = 8.0 * t.g_star[i, j] * r_star * math.sqrt(ROLLING_OVERLAP)
            gamma_roll = 2.0 * math.sqrt(k_roll * m_star)
            law += f" rolling sds {_num(k_roll)} {_num(gamma_roll)} {_num(float(t.rolling[i, j]))}"
        if self.models.limit_force:
            law += " limit_damping"
        return law

    def _make_walls(self, regions: bool = True,
                    materials: Sequence[int] | None = None) -> list[_WallFix]:
        """The ``fix wall/gran`` of each wall (or pair of facing planes) and particle
        material (the laws are per pair); ``regions``: define the cylinders' regions (a
        restart file holds them); ``materials``: those to make them for (default: the
        particles')."""
        w, lmp = self.walls, self._lmp
        present = np.unique(self.particles.material) if materials is None else materials
        fixes = []
        for rows in self._plane_fixes():
            planes = w.plane_array[list(rows)]
            axis = int(np.argmax(np.abs(planes[0, 3:6])))
            position = [repr(float(row[axis])) for row in planes]
            if len(rows) == 2:
                bounds, split = " ".join(position), float(planes[:, axis].mean())
            else:
                bounds = (f"{position[0]} NULL" if planes[0, 3 + axis] > 0
                          else f"NULL {position[0]}")
                split = math.inf
            style = f"wall/gran granular {{law}} {_AXES[axis]}plane {bounds} contacts"
            fixes += self._wall_fix(rows, axis, split, int(planes[0, 9]), style, present)
        for c, row in enumerate(w.cylinder_array):
            axis = int(np.argmax(np.abs(row[3:6])))
            across = [a for a in range(3) if a != axis]
            if regions:
                lmp.command(f"region cylinder{c} cylinder {_AXES[axis]} "
                            f"{_num(row[across[0]])} {_num(row[across[1]])} {_num(row[6])} "
                            "INF INF side in")
            style = f"wall/gran/region granular {{law}} region cylinder{c} contacts"
            fixes += self._wall_fix((len(w.planes) + c,), axis, math.inf, int(row[7]), style,
                                    present)
        return fixes

    def _plane_fixes(self) -> list[tuple[int, ...]]:
        """The planes' rows one fix stands for: a low and a high plane of one axis and
        material, in order, where no particle reaches across (LAMMPS takes the nearer one
        of the two for each particle); alone the others."""
        planes = self.walls.plane_array
        axes = [int(np.argmax(np.abs(row[3:6]))) for row in planes]
        low = [i for i, row in enumerate(planes) if row[3 + axes[i]] > 0]
        high = [i for i in range(len(planes)) if i not in low]
        reach = 2 * float(self.particles.radius.max())
        pairs, alone = [], []
        for i in low:
            match = [j for j in high if axes[j] == axes[i] and planes[j, 9] == planes[i, 9]
                     and planes[j, axes[j]] - planes[i, axes[i]] > reach]
            if match:
                pairs.append((i, match[0]))
                high.remove(match[0])
            else:
                alone.append((i,))
        return sorted(pairs + alone + [(j,) for j in high])

    def _wall_fix(self, rows: tuple[int, ...], axis: int, split: float, material: int,
                  style: str, present) -> list[_WallFix]:
        out = []
        for k in present:
            fix = f"wall{rows[0]}_m{k}"
            law = self._law(int(k), material, wall=True)
            self._lmp.command(f"fix {fix} material{k} {style.format(law=law)}")
            out.append(_WallFix(fix, rows, axis, split))
        return out

    # -- the particles' arrays ----------------------------------------------------------
    def _local_rows(self) -> np.ndarray:
        """The rows of the particles' arrays of the particles this rank owns."""
        return self._owned("id").astype(np.int64) - 1

    def _owned_external(self) -> np.ndarray:
        """fix external's force array of the particles this rank owns (a view)."""
        return self._lmp.numpy.fix_external_get_force("external")

    def _owned(self, name: str) -> np.ndarray:
        """LAMMPS' per-atom array ``name`` of the particles this rank owns (a view)."""
        return self._lmp.numpy.extract_atom(name)[: self._lmp.extract_setting("nlocal")]

    def _gathered(self, name: str) -> np.ndarray:
        """LAMMPS' per-atom vector ``name`` of every particle in id order, on every rank."""
        data = self._lmp.gather_atoms(name, 1, 3)
        return np.ctypeslib.as_array(data, shape=(len(self.particles) * 3,)).reshape(-1, 3)

    def _gather(self) -> None:
        """After a run: every particle's x, v and omega from its owner, on every rank; or,
        not gathering, the owned particles' and the registry of those that came from
        another rank."""
        if self.gathers:
            p = self.particles
            p.x[...], p.v[...], p.omega[...] = (self._gathered(k) for k in ("x", "v", "omega"))
            self.owned_rows = np.arange(len(p))
        else:
            self._update_owned()
        self._count_contacts()

    def _update_owned(self) -> None:
        p, rows = self.particles, self._local_rows()
        for name in ("x", "v", "omega"):
            getattr(p, name)[rows] = self._owned(name)
        if self.owned_rows is not None:  # the registry of a particle goes where it went
            lost = np.setdiff1d(self.owned_rows, rows)
            gained = np.setdiff1d(rows, self.owned_rows)
            names = list(p.fields)
            moved = self.comm.allgather(
                (lost, [p[k][lost] for k in names], self.external_force[lost]))
            for where, values, external in moved:
                take = np.isin(where, gained)
                if not take.any():
                    continue
                for name, value in zip(names, values, strict=True):
                    p[name][where[take]] = value[take]
                self.external_force[where[take]] = external[take]
        self.owned_rows = np.sort(rows)

    def gather(self) -> None:
        """Every particle's state and registry from the rank that owns it, on every rank
        (collective; a no-op where the engine gathers after each run)."""
        if self.gathers:
            return
        p, rows = self.particles, self.owned_rows
        for name in ("x", "v", "omega", *p.fields):
            array = getattr(p, name) if name in ("x", "v", "omega") else p[name]
            for where, values in self.comm.allgather((rows, array[rows])):
                array[where] = values
        for where, values in self.comm.allgather((rows, self.external_force[rows])):
            self.external_force[where] = values

    def _count_contacts(self) -> None:
        lmp = self._lmp
        owned = lmp.extract_setting("nlocal")
        pairs = float(np.sum(lmp.numpy.extract_compute("contacts", 1, 1)[:owned]))
        force = np.zeros((len(self.walls), 3))
        touching = 0.0
        for wall in self._wall_fixes:
            data = lmp.numpy.extract_fix(wall.fix, 1, 2)
            if data is None or not owned:
                continue
            data = data[:owned]
            touching += float(np.sum(data[:, 0]))
            high = data[:, 4 + wall.axis] > wall.split  # the contact point's side
            # on the wall: minus the force on the particles
            force[wall.rows[0]] -= data[~high, 1:4].sum(axis=0)
            force[wall.rows[-1]] -= data[high, 1:4].sum(axis=0)
        pairs, touching = self.comm.allreduce(np.array([pairs, touching]))  # sums
        self.wall_force = self.comm.allreduce(force)
        self.contacts = int(round(pairs / 2 + touching))

    def _held_force(self, external: np.ndarray) -> np.ndarray:
        """The force LAMMPS adds to each owned particle: the external one, and buoyancy
        (gravity acts on the whole mass in LAMMPS)."""
        rows = self._local_rows()
        p = self.particles
        buoyancy = (self.m_eff - p.mass)[rows, None] * self.gravity[None, :]
        return external[rows] + buoyancy

    # -- running ------------------------------------------------------------------------
    def run(self, nsteps: int) -> None:
        """``nsteps`` steps of ``dt`` (the external force held)."""
        if nsteps <= 0:
            return
        lmp = self._lmp
        fresh = self._timestep != self.dt
        if fresh:
            lmp.command(f"timestep {_num(self.dt)}")
            self._owned_external()[:] = self._held_force(self.external_force)
            self._timestep = self.dt
        lmp.command(f"run {int(nsteps)} pre {'yes' if fresh else 'no'} post no")
        self.time += nsteps * self.dt
        self.step_count += nsteps
        self._gather()

    def step(self) -> None:
        """One velocity-Verlet step of length ``dt``."""
        self.run(1)

    def advance(self, dt_fluid: float, external_force: np.ndarray | None = None,
                external_torque: np.ndarray | None = None) -> int:
        """Sub-cycle over one fluid step with the external force held, as
        :meth:`~fdcoupling.dem.system.DEM.advance` does (n = ceil(dt_fluid / dt) steps of
        dt_fluid / n; the new force enters the first half kick). Returns n."""
        if external_torque is not None and np.any(external_torque):
            raise InputError("dem: the LAMMPS engine takes no external torques (fix external "
                             "carries forces only); use the built-in engine")
        n = max(1, math.ceil(dt_fluid / self.dt - 1e-9))
        new = (np.zeros_like(self.external_force) if external_force is None
               else np.broadcast_to(np.asarray(external_force, float), self.external_force.shape))
        held = self._held_force(new)
        sub = dt_fluid / n
        if self._timestep is not None and math.isclose(self._timestep, sub, rel_tol=1e-12):
            sub = self._timestep  # LAMMPS' step as it is set up: run() sets nothing up again
            # the force of the last step holds the old external force: swap it, so that
            # the first half kick feels the new one (no re-evaluation of the contacts)
            self._owned("f")[:] += held - self._held_force(self.external_force)
        self.external_force = new.copy()
        self._owned_external()[:] = held
        saved = self.dt
        self.dt = sub
        try:
            self.run(n)
        finally:
            self.dt = saved
        return n

    def add(self, new: Particles) -> None:
        """Insert particles (pouring): they join with no contacts and no history, at their
        places even above the box LAMMPS has shrink-wrapped around the others."""
        p, lmp = self.particles, self._lmp
        check_material_ids(len(self.materials), particle=new.material)
        check_inserted(self.dt, new, self.materials, self.allow_large_dt)
        n_old = len(p)
        p.append(new)
        self._grow(n_old)
        # the box shrink-wrapped around the others may not reach the new ones: widen it
        # (the next set-up wraps it again)
        low, high = (np.asarray(b, float) for b in lmp.extract_box()[:2])
        margin = 2 * float(new.radius.max())
        low = np.minimum(low, new.x.min(axis=0) - margin)
        high = np.maximum(high, new.x.max(axis=0) + margin)
        lmp.command("change_box all " + " ".join(
            f"{a} final {_num(lo)} {_num(hi)}" for a, lo, hi in zip(_AXES, low, high,
                                                                     strict=True))
            + " units box")
        # the input command, not the library's create_atoms: that one writes over the
        # ghosts of a set-up system (measured: a crash on two ranks)
        rows = []
        for k in range(n_old, len(p)):
            rows += [f"create_atoms {p.material[k] + 1} single "
                     + " ".join(map(_num, p.x[k])) + " units box",
                     f"set atom {k + 1} diameter {_num(2 * p.radius[k])} mass {_num(p.mass[k])}"
                     " vx {} vy {} vz {} omega {} {} {}".format(*map(_num, p.v[k]),
                                                                *map(_num, p.omega[k]))]
        lmp.commands_string("\n".join(rows))
        if lmp.get_natoms() != len(p):
            raise InputError(f"dem: LAMMPS inserted {lmp.get_natoms() - n_old} of "
                             f"{len(p) - n_old} particles")
        present = set(np.unique(p.material[:n_old]).tolist())
        lmp.commands_string("\n".join(
            [f"group material{k} type {k + 1}" for k in np.unique(new.material)]
            + [f"pair_coeff {i + 1} {j + 1} {self._law(i, j)}"  # the rolling spring's R*
               for i in range(len(self.materials)) for j in range(i, len(self.materials))]))
        for k in sorted(set(np.unique(new.material).tolist()) - present):
            self._wall_fixes += self._make_walls(regions=False, materials=[k])
        self._timestep = None  # set up again: the new particles' forces and neighbours

    def _grow(self, n_old: int) -> None:
        """The per-particle arrays of this engine for the particles added after ``n_old``."""
        p = self.particles
        self.m_eff = p.mass - (self.fluid_density * p.mass / p.density
                               if self.fluid_density else 0.0)
        self.external_force = np.vstack([self.external_force[:n_old],
                                         np.zeros((len(p) - n_old, 3))])

    # -- state (checkpoints) ------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        """The particles' registry, the time and held force, and LAMMPS' own restart file
        (atoms, contact and wall histories) as bytes (collective; complete on rank 0).

        The system then goes on from the file it wrote, as a restart from it will: reading
        a restart file does not give back LAMMPS' state exactly (its contact histories come
        back with fresh neighbour lists: a rubbing pile's paths parted by 4e-8 m in 300
        fluid steps), so a run restarted from any checkpoint continues as the run that
        wrote it did, to the bit, only if the writer re-reads too.
        """
        self.gather()
        folder = tempfile.mkdtemp(prefix="fdc-lammps-") if self.comm.rank == 0 else None
        path = Path(self.comm.bcast(folder)) / "dem.restart"
        self._lmp.command(f"write_restart {path}")  # one file, written by rank 0
        if self.comm.rank == 0:
            restart = np.frombuffer(path.read_bytes(), dtype=np.uint8)
            path.unlink()
            path.parent.rmdir()
        else:
            restart = np.zeros(0, np.uint8)
        state = self.particles.state_dict()
        # the forces of the last step: LAMMPS evaluated them with the half-step velocities,
        # a set-up after the restart would take the whole-step ones (other damping)
        for name in ("f", "torque"):
            state[f"lammps.{name}"] = self._gathered(name).copy()
        state.update({"lammps.restart": restart, "dem.time": np.array(self.time),
                      "dem.step_count": np.array(self.step_count),
                      "dem.external_force": self.external_force.copy()})
        self.load_state_dict(state)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` (collective): LAMMPS starts again from its restart
        file, on the ranks of this system (any number)."""
        p, n = self.particles, len(self.particles)
        if len(state["particles.x"]) > n:  # poured after the start: LAMMPS' file has them
            extra = slice(n, None)
            p.append(Particles.create(state["particles.x"][extra],
                                      state["particles.radius"][extra],
                                      state["particles.density"][extra],
                                      material=state["particles.material"][extra]))
            self._grow(n)
        p.load_state_dict(state)
        self.time = float(state["dem.time"])
        self.step_count = int(state["dem.step_count"])
        self.external_force = np.array(state["dem.external_force"], float)
        folder = tempfile.mkdtemp(prefix="fdc-lammps-") if self.comm.rank == 0 else None
        path = Path(self.comm.bcast(folder)) / "dem.restart"
        if self.comm.rank == 0:
            path.write_bytes(np.asarray(state["lammps.restart"], np.uint8).tobytes())
        self.comm.barrier()
        try:
            self._start(restart=path)
        finally:
            self.comm.barrier()
            if self.comm.rank == 0:
                path.unlink()
                path.parent.rmdir()
        rows = self._local_rows()
        for name in ("f", "torque"):
            self._owned(name)[:] = np.asarray(state[f"lammps.{name}"])[rows]

    def close(self) -> None:
        """Free LAMMPS and its communicator (collective; the object is unusable afterwards)."""
        self._close_lammps()
        if self._lammps_comm is not None:
            self._lammps_comm.Free()
            self._lammps_comm = None

    def __del__(self) -> None:
        # an engine nobody closed frees its communicator when collected, as LAMMPS' own
        # object closes itself then (MPICH frees a communicator without talking to the
        # other ranks); LAMMPS first, which uses it
        if getattr(self, "_lammps_comm", None) is not None and not self._mpi_finalized():
            self.close()

    def _close_lammps(self) -> None:
        if self._lmp is not None:
            self._lmp.close()
            self._lmp = None


def check_mappable(dim: int, models: Models, walls: Walls) -> None:
    """Refuse what the LAMMPS engine cannot run, with the way out."""
    if dim != 3:
        raise InputError("dem: the LAMMPS engine runs spheres (3D); disks need the built-in "
                         "engine")
    if models.normal != "hertz":
        raise InputError(f"dem: the LAMMPS engine maps the Hertz normal law only, not "
                         f"{models.normal!r}; use the built-in engine")
    other = [name for name in ("van_der_waals", "electrostatic", "capillary", "repulsion",
                               "lubrication") if getattr(models, name)]
    if other:
        raise InputError(f"dem: the LAMMPS engine does not map {', '.join(other)}; use the "
                         "built-in engine")
    if len(walls.meshes):
        raise InputError("dem: the LAMMPS engine takes planes and cylinders, not triangulated "
                         "walls; use the built-in engine")
    if walls.moving:
        raise InputError("dem: the LAMMPS engine takes fixed walls only; use the built-in "
                         "engine for moving ones")
    for kind, normals in (("plane normal", walls.plane_array[:, 3:6]),
                          ("cylinder axis", walls.cylinder_array[:, 3:6])):
        off_axis = np.sum(np.abs(normals) > 1e-12, axis=1) != 1
        if np.any(off_axis):
            k = int(np.argmax(off_axis))
            raise InputError(f"dem: the LAMMPS engine needs each {kind} along x, y or z "
                             f"(got {normals[k].tolist()}); use the built-in engine")
