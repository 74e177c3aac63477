# SPDX-License-Identifier: MIT
"""Run a scene: build only the parts it needs, choose the time steps, march, write.

``Simulation(scene).run()`` is what ``fdcoupling run`` does; ``Simulation(scene).plan()``
is what ``fdcoupling check`` prints. The parts:

- fluid (mesh, Navier–Stokes solver) only with a ``[fluid]`` section;
- DEM only with free particles (fixed particles are a prescribed motion: no DEM);
- the forcing only with particles in a fluid;
- contact laws only those the scene switches on; free flight (no sub-cycling, no contact
  search) while few particles are out of reach of everything.
"""

from __future__ import annotations

import contextlib
import signal
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.errors import InputError, SimulationError
from fdcoupling.scene.build import build_coupling, build_dem, build_fluid
from fdcoupling.scene.plan import Plan, make_plan
from fdcoupling.scene.scene import Scene

__all__ = ["Plan", "Simulation"]

@contextlib.contextmanager
def _recording(stop: dict):
    """SIGINT and SIGTERM set ``stop["signal"]`` instead of raising, while inside; SIGTERM
    outranks SIGINT, as in the MAX over the ranks below: an impatient Ctrl-C after a
    scheduler's SIGTERM must not turn the exit status into an interrupt, and when both are
    pending (the main thread inside a compiled DEM piece) Python runs the handlers in
    signal-number order, SIGINT first, so "the first one wins" cannot tell them apart."""
    def handler(signum, frame):
        stop["signal"] = max(stop["signal"], signum)

    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old[sig] = signal.signal(sig, handler)
        except ValueError:  # not the main thread
            pass
    try:
        yield stop
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


#: a DEM-only run checks for signals after about this many particle-steps (0.02-0.2 s),
#: and after at least this many steps: a run in space order (the DEM's ``sort_interval``)
#: copies its particles in and out, about two steps' worth, each time
DEM_PIECE, DEM_PIECE_STEPS = 200_000, 40


class Simulation:
    """A scene, built and run.

    Args:
        scene: the scene (or a path to its TOML file).
        comm: MPI communicator (default COMM_WORLD).
        out: output folder (default: the scene's output.folder, else results/<name>).
        restart: a previous run's output folder (or checkpoint folder) to continue from.
        quiet: no progress bar or log lines.
    """

    def __init__(self, scene: Scene | str | Path, comm=None, *, out: str | Path | None = None,
                 restart: str | Path | None = None, quiet: bool = False) -> None:
        self.scene = scene if isinstance(scene, Scene) else Scene.from_toml(scene)
        self.comm = comm if comm is not None else MPI.COMM_WORLD
        folder = out if out is not None else self.scene.data["output"]["folder"]
        self.out = Path(folder) if folder is not None else Path("results") / self.scene.name
        self.restart = Path(restart) if restart is not None else None
        self.quiet = quiet
        self.solver = self.dem = self.forcing = self.fields = self.coupled = None
        self.particles = None
        self.pours: list[list[int]] = []
        self._pour_resolved: dict[int, bool] = {}  # hybrid: per poured group, its class
        self.domain = self.following = self._output = None
        self.step_walls: tuple[list[float], list[float]] = ([], [])  # (others, after remesh)
        self._plan: Plan | None = None
        self._built = False
        self.status = "not started"

    # -- messages -----------------------------------------------------------------------
    def log(self, *args) -> None:
        if not self.quiet and self.comm.rank == 0:
            print(*args, flush=True)

    @property
    def fixed(self) -> np.ndarray | None:
        """Per particle: held in place (a prescribed motion); None without particles."""
        return None if self.particles is None else self.particles["fixed"]

    # -- the plan ------------------------------------------------------------------------
    def plan(self) -> Plan:
        """Validate what needs the mesh and the particles, and choose the time steps
        (:func:`fdcoupling.scene.plan.make_plan`); the mesh and particles it builds are kept."""
        if self._plan is None:
            plan = self._plan = make_plan(self.scene, self.comm, self.out)
            self.dim, self.domain = plan.dim, plan.domain
            self.particles, self.pours = plan.bodies, plan.pours
            self.virtual_mass = plan.virtual_mass
            self.following = plan.following
            # hybrid: a poured group is of its first particle's class (poured at the start)
            starts = np.cumsum([0, *self.scene.group_sizes]) if self.pours else []
            self._pour_resolved = ({g: bool(plan.resolved[starts[g]]) for g, _ in self.pours}
                                   if plan.mode == "hybrid" else {})
        return self._plan

    # -- building ------------------------------------------------------------------------
    def build(self) -> None:
        """Build the parts of the plan (mesh and particles already built by :meth:`plan`)."""
        if self._built:
            return
        plan, scene = self.plan(), self.scene
        try:
            if scene.has_fluid:
                self.forcing, self.fields, self.solver = build_fluid(
                    scene, self.comm, self.domain, self.dim, plan.steps.dt,
                    plan.steps.velocity_scale or 1.0, plan.mode, self._small_diameter())
            if scene.has_particles and not self.fixed.all():
                self.dem = build_dem(self.comm, scene, self.particles, self.dim,
                                     plan.steps.dt_dem)
            mode = {"mode": plan.mode, "resolved": plan.resolved}
            if self.solver is not None and self.dem is not None:
                self.coupled = build_coupling(scene, self.solver, self.dem, self.forcing,
                                              self.fields, self.virtual_mass, **mode,
                                              particles=self.particles)
            elif self.fields is not None:  # a fixed bed: its fields and forces, no DEM
                self.coupled = build_coupling(scene, self.solver, None, self.forcing,
                                              self.fields, self.virtual_mass, **mode,
                                              particles=self.particles)
            elif self.forcing is not None:
                self._prescribe(self.solver, self.forcing)
        except InputError as err:
            if str(err).startswith(scene.source):
                raise
            raise InputError(f"{scene.source}: {err}") from None
        self._built = True

    # -- running -------------------------------------------------------------------------
    def run(self) -> dict:
        """Run to t_end (or on from ``restart``); returns the summary (also summary.json)."""
        from fdcoupling.scene.output import RunOutput

        plan = self.plan()
        meta = None
        if self.restart is not None:  # the step of the checkpointed run (t_end may differ)
            meta = self._read_restart()
            steps = plan.steps
            plan.steps = steps._replace(dt=meta["dt"], substeps=max(1, int(np.ceil(
                meta["dt"] / steps.dt_dem - 1e-9))) if steps.dt_dem else 1)
        self.build()
        for line in plan.lines():
            self.log(line)
        numerics, out_spec = self.scene.data["numerics"], self.scene.data["output"]
        t_end, dt = numerics["t_end"], plan.steps.dt
        if meta is not None:
            self._restore(meta)
        output = self._output = RunOutput(self, out_spec,
                                          restart_time=None if meta is None else meta["t"])
        self._chunk = output.dem_chunk
        every_ck = out_spec.get("checkpoint_every")
        every_ck = t_end / 10 if every_ck is None else every_ck
        self.status = "running"
        from fdcoupling.scene.progress import Progress

        progress = Progress(self.comm, t_end, quiet=self.quiet)
        start = time.perf_counter()
        t = self.time
        progress.update(t, 0)
        last_ck = meta
        k_ck = int(np.floor(t / every_ck + 1e-9)) if every_ck else 0
        error = None
        # the signals stop the loop after the step they arrive in
        with _recording({"signal": 0}) as stop:
            try:
                output.write(t, first=meta is None)
                while t < t_end - 1e-9 * t_end:
                    self._advance(dt, t_end)
                    t = self.time
                    output.write(t)
                    progress.update(t, self.steps_done)
                    due = every_ck and t >= (k_ck + 1 - 1e-9) * every_ck
                    if due and t < t_end - 1e-9:
                        k_ck = int(np.floor(t / every_ck + 1e-9))
                        last_ck = self.checkpoint(output.checkpoint_folder, t)
                    if self.comm.allreduce(stop["signal"], op=MPI.MAX):
                        break
            except (SimulationError, OSError, MemoryError) as err:
                if isinstance(err, OSError):  # a full disk, a folder removed under the run
                    err = f"writing the output failed: {err}"
                elif isinstance(err, MemoryError):
                    err = ("out of memory (the size estimate of `check` did not foresee it: "
                           "run on more ranks or coarsen the scene)")
                where = (f"; the last checkpoint is {last_ck['folder']} (t = "
                         f"{last_ck['t']:.6g} s): continue with {self._continue_command()}"
                         if last_ck
                         else "; no checkpoint was written")
                error = SimulationError(f"{self.scene.source}: {err}{where}")
                self.status = "failed"
        progress.close()
        wall = self.comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
        signum = stop["signal"] if error is None else 0
        with _recording({"signal": 0}):  # a second Ctrl-C must not cut the final writes
            summary = self._finish(output, wall, signum, error, every_ck)
        adapt = summary.get("adapt")
        if adapt and adapt["remeshes"]:
            self.log(f"adapt: {adapt['remeshes']} remeshes ({adapt['remeshes_per_s']:.3g} per "
                     f"simulated s), {adapt['remesh_s'] / adapt['remeshes']:.3g} s each; a step "
                     f"{adapt['step_s'] or 0:.3g} s, {adapt['step_after_remesh_s'] or 0:.3g} s "
                     "right after a remesh")
        if error is not None:
            raise error
        self.exit_code = 128 + signum if signum else 0
        return summary

    def _finish(self, output, wall: float, signum: int, error, every_ck) -> dict:
        """The final checkpoint, the log line and the summary."""
        if signum:
            self.status = "interrupted"
            self.checkpoint(output.checkpoint_folder, self.time)
            self.log(f"interrupted (signal {signum}) at t = {self.time:.6g} s; checkpoint "
                     f"written: continue with {self._continue_command()}")
        elif error is None:
            self.status = "completed"
            if every_ck:
                self.checkpoint(output.checkpoint_folder, self.time)
        self.gather_particles()  # the summary's final positions and velocities
        return output.finish(wall, self.status, error, signum)

    def _continue_command(self) -> str:
        """The command that continues this run into the same folder."""
        return (f"fdcoupling run {self.scene.source} --out {self.out} --restart {self.out}")

    @property
    def time(self) -> float:
        if self.solver is not None:
            return self.solver.t
        return self.dem.time

    @property
    def steps_done(self) -> int:
        return self.solver.step_count if self.solver is not None else self.dem.step_count

    def _pour(self) -> None:
        """Insert the poured particles that are due (rate x t, the first at t = 0)."""
        from fdcoupling.dem import Particles
        from fdcoupling.scene.scene import pour_positions

        for pour in self.pours:
            group = self.scene.data["particles"][pour[0]]
            due = min(group["count"], int(np.floor(group["rate"] * self.time + 1e-9)) + 1)
            if due <= pour[1]:
                continue
            self.gather_particles()  # new ones keep clear of every particle
            p = self.particles
            pos = pour_positions(group, pour[1], due - pour[1], p.x, p.radius)
            if not len(pos):
                continue
            names = self.scene.material_names()
            mat = names.index(group["material"]) if group["material"] is not None else 0
            velocity = np.zeros((len(pos), 3))
            if group["velocity"] is not None:
                velocity[:, : self.dim] = group["velocity"]
            new = Particles.create(pos, group["radius"], group["density"], velocities=velocity,
                                   material=mat, dim=self.dim)
            self.dem.add(new)
            if pour[0] in self._pour_resolved:
                self.coupled.grow(np.full(len(pos), self._pour_resolved[pour[0]]))
            elif self.coupled is not None:
                self.coupled.grow()
            pour[1] += len(pos)

    def _small_diameter(self) -> float | None:
        """Hybrid: the unresolved particles' largest diameter (the fields' unit; of the
        particles at the start, poured groups' first ones among them)."""
        plan = self.plan()
        if plan.mode != "hybrid" or plan.resolved.all():
            return None
        return 2.0 * float(plan.bodies.radius[:len(plan.resolved)][~plan.resolved].max())

    def _prescribe(self, solver, forcing) -> None:
        """Every particle fixed, resolved: a prescribed motion whose force the forcing
        measures in every ``solver.step()``."""
        forcing.check_resolution(self.particles.x, self.particles.radius)
        forcing.attach(solver, prescribed=True)

    def _build_fluid(self, domain):
        """The forcing, the solver and (hybrid) the phase fields of the scene on ``domain``
        (a re-made mesh)."""
        plan = self.plan()
        forcing, fields, solver = build_fluid(self.scene, self.comm, domain, self.dim,
                                              plan.steps.dt, plan.steps.velocity_scale or 1.0,
                                              plan.mode, self._small_diameter())
        return (forcing, solver) if fields is None else (forcing, solver, fields)

    def _use_fluid(self, solver, forcing, *more) -> None:
        """Make ``solver`` and ``forcing`` (and the phase fields ``more``; on a new mesh)
        the run's."""
        if self.coupled is not None and self.coupled.solver is not solver:
            self.coupled.replace_fluid(solver, forcing, *more)
        elif self.coupled is None:
            self._prescribe(solver, forcing)
        self.solver, self.forcing, self.domain = solver, forcing, solver.domain
        if self.fields is not None:  # hybrid
            self.fields = self.coupled.fields
        if self._output is not None:
            self._output.new_mesh(self.following.remeshes)

    def _advance(self, dt: float, t_end: float) -> None:
        """One fluid step, or (DEM only) DEM steps towards the next output time."""
        if self.pours:
            self._pour()
        # (held particles do not move: their mesh stays)
        remeshed = (self.following is not None and self.coupled is not None
                    and self.following.follow(self.coupled, self._build_fluid))
        if remeshed:
            self._use_fluid(self.coupled.solver, self.coupled.forcing)
        if self.coupled is not None:
            start = time.perf_counter()
            self.coupled.step()
            if self.following is not None:  # the cost of a step, and of one after a remesh
                self.step_walls[int(remeshed)].append(time.perf_counter() - start)
        elif self.solver is not None:
            if self.forcing is not None:
                from fdcoupling.coupling.base import RigidBodies

                p = self.particles
                self.forcing.update(RigidBodies(p.x, p.v, p.omega, p.radius))
            self.solver.step()
        else:
            # to the next multiple of the output interval (the same stops in every run), in
            # pieces of about DEM_PIECE particle-steps, so that a signal is answered soon
            target = min((np.floor(self.dem.time / self._chunk + 1e-9) + 1) * self._chunk, t_end)
            steps = max(1, int(np.ceil((target - self.dem.time) / dt - 1e-9)))
            self.dem.run(min(steps, max(DEM_PIECE_STEPS,
                                        DEM_PIECE // max(1, len(self.particles)))))

    @property
    def particles_distributed(self) -> bool:
        """Whether each rank keeps only the particles it owns (the LAMMPS engine with
        ``numerics.dem_gather = false``): a whole view needs :meth:`gather_particles`."""
        return self.dem is not None and not self.dem.gathers

    def gather_particles(self) -> None:
        """Every particle's state on every rank, before a whole view is read (output,
        summary, pouring; collective)."""
        if self.dem is not None:
            self.dem.gather()

    def extra_fields(self) -> list:
        """Fields written beside velocity and pressure: unresolved and hybrid, the fluid
        fraction."""
        return [] if self.fields is None else [self.fields.fraction]

    def hydro_force(self) -> np.ndarray | None:
        """Hydrodynamic force on each particle at the current time (None without fluid)."""
        if self.coupled is not None:
            return self.coupled.hydro_force
        if self.forcing is not None and len(self.forcing.force):
            return self.forcing.force
        return None

    # -- checkpoints ---------------------------------------------------------------------
    def checkpoint(self, folder: Path, t: float) -> dict:
        from fdcoupling import __version__
        from fdcoupling.io.checkpoint import write_checkpoint

        meta = {"t": t, "step": self.steps_done, "dt": self.plan().steps.dt,
                "poured": [list(p) for p in self.pours],
                "scene": str(self.scene.source),
                "physics_hash": self.scene.physics_hash, "fdcoupling": __version__}
        if self.following is not None:  # a restart re-makes this mesh
            meta["following"] = {k: v.tolist()
                                 for k, v in self.following.state_dict().items()}
        write_checkpoint(self.comm, folder, meta, solver=self.solver, dem=self.dem,
                         coupling=self.coupled, particles=self.particles)
        return {**meta, "folder": str(folder)}

    def _read_restart(self) -> dict:
        from fdcoupling.io.checkpoint import read_checkpoint

        meta = read_checkpoint(self.comm, self.restart)
        if "recovered" in meta and self.comm.rank == 0:
            print(meta["recovered"], flush=True)
        if meta["physics_hash"] != self.scene.physics_hash:
            raise InputError(f"restart: the checkpoint in {meta['folder']} was written for "
                             f"another version of the scene ({meta['scene']}): only output and "
                             "numerics.t_end may change on a restart")
        if meta["t"] >= self.scene.data["numerics"]["t_end"] * (1 - 1e-9):
            raise InputError(f"restart: the checkpoint in {meta['folder']} is at t = "
                             f"{meta['t']:.6g} s, not before numerics.t_end = "
                             f"{self.scene.data['numerics']['t_end']:.6g} s; raise t_end to go on")
        return meta

    def _restore(self, meta: dict) -> None:
        from fdcoupling.io.checkpoint import restore

        if self.pours:
            self.pours = [list(p) for p in meta["poured"]]
        if self.following is not None:
            domain = self.following.load_state_dict(
                {k: np.asarray(v) for k, v in meta["following"].items()})
            forcing, solver, *more = self._build_fluid(domain)
            self._use_fluid(solver, forcing, *more)
        restore(self.comm, meta["folder"], solver=self.solver, dem=self.dem,
                coupling=self.coupled, particles=self.particles)
        if self.dem is not None and self.solver is None:
            self.dem.time = meta["t"]
        self.log(f"restarted from {meta['folder']} at t = {meta['t']:.6g} s (step {meta['step']})")
