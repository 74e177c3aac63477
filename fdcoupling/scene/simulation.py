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

import dataclasses
import signal
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fdcoupling.errors import InputError, SimulationError
from fdcoupling.scene.scene import Scene
from fdcoupling.scene.timesteps import (
    TimeSteps,
    choose_time_steps,
    relaxation_time,
    terminal_velocity,
)

__all__ = ["Plan", "Simulation"]

_SAFE_NAMES = ("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh", "arctan", "pi",
               "minimum", "maximum", "where", "ones_like", "zeros_like")


def velocity_profile(source: str, key: str, expressions: list[str], dim: int):
    """A profile(x, t) -> (dim, n) from expression strings in x, y, z, t."""
    namespace = {name: getattr(np, name) for name in _SAFE_NAMES}
    try:
        codes = [compile(e, f"{source}:{key}", "eval") for e in expressions]
    except SyntaxError as err:
        raise InputError(f"{source}: key {key!r}: not a valid expression: {err.text!r}") from None

    def profile(x, t):
        env = {**namespace, "x": x[0], "y": x[1], "z": x[2], "t": t, "__builtins__": {}}
        out = np.zeros((dim, x.shape[1]))
        for k, code in enumerate(codes):
            out[k] = eval(code, env)  # noqa: S307 (restricted namespace, no builtins)
        return out

    try:
        profile(np.zeros((3, 2)), 0.0)
    except Exception as err:  # a user's expression: any error is bad input
        raise InputError(f"{source}: key {key!r}: cannot evaluate {expressions}: {err} "
                         f"(names allowed: x, y, z, t, {', '.join(_SAFE_NAMES)})") from None
    return profile


@dataclasses.dataclass
class Plan:
    """What a run will build and do (``fdcoupling check`` prints it)."""

    models: list[tuple[str, str]]  # (part, what and why)
    dim: int
    dofs: int
    cells: int
    particles: int
    steps: TimeSteps
    out: Path

    def lines(self) -> list[str]:
        out = [f"{self.dim}D scene; {self.particles} particle(s); {self.dofs} fluid dofs "
               f"on {self.cells} cells" if self.dofs else
               f"{self.dim}D scene; {self.particles} particle(s); no fluid"]
        out += [f"  {part:<9s} {why}" for part, why in self.models]
        out += ["time steps:"] + [f"  {line}" for line in self.steps.lines()]
        out.append(f"output: {self.out}")
        return out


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
        self.solver = self.dem = self.forcing = self.coupled = None
        self.particles = self.fixed = None
        self.pours: list[list[int]] = []
        self.domain = None
        self._plan: Plan | None = None
        self._built = False
        self.status = "not started"

    # -- messages -----------------------------------------------------------------------
    def log(self, *args) -> None:
        if not self.quiet and self.comm.rank == 0:
            print(*args, flush=True)

    def _fail(self, key: str, message: str):
        raise InputError(f"{self.scene.source}: key {key!r}: {message}")

    # -- the plan ------------------------------------------------------------------------
    def _mesh(self):
        from fdcoupling import meshing

        d, comm = self.scene.data["domain"], self.comm
        refinements = [meshing.Refinement(r["center"], r["radius"], r["h"], r["transition"] or 0.0)
                       for r in d["refine"]]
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
                return meshing.tube(comm, d["radius"], d["length"], d["h"],
                                    refinements=refinements)
            if d["builder"] in ("dfg_channel_2d", "dfg_channel_3d"):
                kwargs = {k: d[k] for k in ("h", "h_cylinder") if d[k] is not None}
                return getattr(meshing, d["builder"])(comm, **kwargs)
            return meshing.load_msh(comm, self.scene.path(d["file"]),
                                    required=list(self.scene.data["boundary"]))
        except InputError as err:
            raise InputError(f"{self.scene.source}: [domain] {err}") from None

    def _check_output(self) -> None:
        """The output folder must be creatable and writable (checked, nothing created)."""
        ok, reason = True, ""
        if self.comm.rank == 0:
            import os

            probe = self.out.resolve()
            while not probe.exists():
                probe = probe.parent
            if not probe.is_dir():
                ok, reason = False, f"{probe} is a file"
            elif not os.access(probe, os.W_OK | os.X_OK):
                ok, reason = False, f"{probe} is not writable"
        ok, reason = self.comm.bcast((ok, reason), root=0)
        if not ok:
            raise InputError(f"{self.scene.source}: key 'output.folder': cannot write the "
                             f"output to {self.out}: {reason}; choose another folder (--out)")

    def _check_inside(self) -> None:
        """Particle centres must lie in the fluid mesh (also when no DEM wall says so)."""
        from fdcoupling.coupling.resolved.locate import points_inside

        x = self.particles.x
        found = points_inside(self.domain.mesh, x)
        if not found.all():
            i = int(np.argmin(found))
            self._fail("particles", f"particle {i} at {x[i, :self.dim].tolist()} lies "
                       "outside the fluid domain")

    def _virtual_mass(self) -> float:
        """The scene's virtual mass, or the default for its lightest particle."""
        from fdcoupling.coupling.base import auto_virtual_mass

        value = self.scene.data["numerics"]["virtual_mass"]
        if value is not None:
            return value
        ratio = float(self.particles.density.min()) / self.scene.data["fluid"]["density"]
        return auto_virtual_mass(ratio)

    def _check_resolution(self, forcing: str) -> None:
        from fdcoupling.coupling.base import MIN_CELLS_PER_DIAMETER
        from fdcoupling.coupling.resolved.indicator import refuse_under_resolved
        from fdcoupling.coupling.resolved.locate import local_cell_size

        p = self.particles
        d_min = 2 * float(p.radius.min())
        try:
            refuse_under_resolved(p.radius, local_cell_size(self.domain.mesh, p.x, p.radius),
                                  MIN_CELLS_PER_DIAMETER, forcing)
        except InputError as err:
            self._fail("domain.h", f"{err}; in a scene: domain.refine or domain.refine_path "
                       f"with h <= {d_min / MIN_CELLS_PER_DIAMETER:.3g} around the particles")

    def _check_overlaps(self) -> None:
        from fdcoupling.dem.neighbours import build_pairs

        p = self.particles
        pi, pj = build_pairs(p.x, p.radius, 0.0)
        gap = np.linalg.norm(p.x[pi] - p.x[pj], axis=1) - p.radius[pi] - p.radius[pj]
        bad = gap < -0.01 * np.minimum(p.radius[pi], p.radius[pj])
        if bad.any():
            k = int(np.argmin(gap))
            self._fail("particles", f"particles {pi[k]} and {pj[k]} overlap by "
                       f"{-gap[k]:.3g} m; place their centres at least r_i + r_j apart")

    def _boundary_speed(self, dim: int) -> float:
        speed = 0.0
        coords = self.domain.mesh.geometry.x.T if self.domain is not None else None
        for name, bc in self.scene.data["boundary"].items():
            if bc["value"] is not None:
                speed = max(speed, float(np.linalg.norm(bc["value"])))
            elif bc["expression"] is not None:
                prof = velocity_profile(self.scene.source, f"boundary.{name}.expression",
                                        bc["expression"], dim)
                values = prof(coords, 0.0)
                local = float(np.max(np.linalg.norm(values, axis=0), initial=0.0))
                speed = max(speed, self.comm.allreduce(local, op=MPI.MAX))
        if self.scene.has_fluid and self.scene.data["fluid"]["initial_velocity"] is not None:
            speed = max(speed, float(np.linalg.norm(self.scene.data["fluid"]["initial_velocity"])))
        return speed

    def plan(self) -> Plan:
        """Validate what needs the mesh and the particles, and choose the time steps."""
        if self._plan is not None:
            return self._plan
        from fdcoupling.dem.timestep import rayleigh_time

        scene, data = self.scene, self.scene.data
        self._check_output()
        models = []
        if scene.has_fluid:
            self.domain = self._mesh()
            dim = self.domain.mesh.geometry.dim
            missing = sorted(set(data["boundary"]) - set(self.domain.boundary_names))
            if missing:
                self._fail(f"boundary.{missing[0]}", f"the domain has no boundary {missing[0]!r};"
                           f" its boundaries are {self.domain.boundary_names}")
        else:
            dim = scene.dim
            if dim is None:
                self._fail("gravity", "a DEM-only scene on a mesh file needs gravity (its "
                           "length gives the dimension)")
        self.dim = dim
        gravity = scene.gravity(dim)
        if len(gravity) != dim:
            self._fail("gravity", f"needs {dim} components for this {dim}D scene")
        numerics = data["numerics"]
        h_min = None
        cells = dofs = 0
        if scene.has_fluid:
            from fdcoupling.fluid.projection import count_dofs
            from fdcoupling.meshing import finest_cell_size

            mesh = self.domain.mesh
            h_min = finest_cell_size(mesh)
            cells = mesh.topology.index_map(mesh.topology.dim).size_global
            dofs = count_dofs(mesh, numerics["elements"])
            named = ", ".join(f"{n}: {bc['type']}" for n, bc in data["boundary"].items())
            rest = [n for n in self.domain.boundary_names if n not in data["boundary"]]
            models.append(("fluid", f"Navier–Stokes {numerics['elements']}, incremental "
                           f"pressure correction (BDF2); boundaries {named or '-'}"
                           + (f"; no-slip (not named): {', '.join(rest)}" if rest else "")))
        else:
            models.append(("fluid", "not built: the scene has no [fluid] section (DEM only)"))
        settling = tau = rayleigh = nu = None
        settling_label = ("terminal velocity, Schiller-Naumann" if dim == 3 else
                          "terminal velocity, cylinder drag (White)")
        n_particles = 0
        if scene.has_particles:
            self.particles, self.fixed = scene.particles(dim)
            self.pours = [[i, 1] for i, g in enumerate(data["particles"])
                          if g["generate"] == "poured"]  # [group, inserted so far]
            n_particles = len(self.particles)
            p = self.particles
            if scene.has_fluid:
                self._check_inside()
                self._check_resolution(numerics["forcing"])
            self._check_overlaps()
            if self.fixed.all():
                models.append(("DEM", "not built: every particle is fixed (prescribed motion)"))
                speed = np.linalg.norm(p.v, axis=1) + np.linalg.norm(p.omega, axis=1) * p.radius
                settling = float(speed.max())
                settling_label = "imposed particle motion"
            else:
                mats = scene.materials()
                shear = np.array([m.shear_modulus for m in mats])[p.material]
                poisson = np.array([m.poisson for m in mats])[p.material]
                rayleigh = rayleigh_time(p.radius, p.density, shear, poisson)
                m = data["models"]
                on = [k for k in ("rolling", "van_der_waals", "electrostatic", "capillary",
                                  "repulsion") if m[k]]
                models.append(("DEM", f"{n_particles} {'disks' if dim == 2 else 'spheres'}, "
                               f"{m['normal']} normal"
                               + (" + Mindlin tangential" if m["tangential"] else "")
                               + (f" + {', '.join(on)}" if on else "; no cohesion, rolling or "
                                  "repulsion (not asked for)")))
                from fdcoupling.dem.system import DEM

                flight = numerics["free_flight"] and n_particles <= DEM.FREE_FLIGHT_MAX_PARTICLES
                models.append(("contacts", "free flight (no sub-steps, no search) while out "
                               f"of reach of walls and particles ({n_particles} particle(s))"
                               if flight else "neighbour list with skin, every sub-step"))
                if scene.has_fluid:
                    fluid = data["fluid"]
                    g = float(np.linalg.norm(gravity))
                    settling = max(terminal_velocity(2 * r, rho, fluid["density"],
                                                     fluid["viscosity"], g, dim)
                                   for r, rho in zip(p.radius, p.density, strict=True))
                    tau = relaxation_time(p.radius, p.density, fluid["viscosity"])
                    nu = fluid["viscosity"] / fluid["density"]
            if scene.has_fluid:
                vm = ""
                if not self.fixed.all():
                    self.virtual_mass = self._virtual_mass()
                    vm = f", virtual mass {self.virtual_mass:.3g} rho_f V" + (
                        " (auto: max(1, 1 / density ratio^2))"
                        if numerics["virtual_mass"] is None else "") + (
                        f", implicit drag {numerics['implicit_drag']:g} x Stokes") + (
                        f", lubrication below {numerics['lubrication_range']:g} cell(s)"
                        if numerics["lubrication_range"] > 0 else ", no lubrication")
                models.append(("forcing", f"{numerics['forcing']}, {numerics['indicator']} "
                               "indicator" + (f", penalty {numerics['penalty']:g}"
                                              if numerics["forcing"] == "penalty" else "") + vm))
        else:
            models.append(("DEM", "not built: the scene has no particles (fluid only)"))
        steps = choose_time_steps(scene.source, numerics, h_min=h_min,
                                  boundary_speed=self._boundary_speed(dim) if scene.has_fluid
                                  else 0.0, settling_speed=settling or 0.0, tau=tau,
                                  rayleigh=rayleigh, nu=nu, settling_label=settling_label)
        if (numerics["dt"] is not None and steps.dt_viscous is not None
                and numerics["dt"] > steps.dt_viscous):
            models.append(("warning", f"numerics.dt = {numerics['dt']:.4g} s gives nu dt / h_min^2 "
                           f"= {numerics['dt'] * nu / h_min**2:.3g} > 10: the coupled motion "
                           "loses accuracy there (Verification: density-ratio)"))
        self._plan = Plan(models, dim, dofs, cells, n_particles, steps, self.out)
        return self._plan

    # -- building ------------------------------------------------------------------------
    def build(self) -> None:
        """Build the parts of the plan (mesh already built by :meth:`plan`)."""
        if self._built:
            return
        plan = self.plan()
        scene = self.scene
        dt = plan.steps.dt
        try:
            if scene.has_fluid:
                self._build_fluid(dt)
            if scene.has_particles and not self.fixed.all():
                self._build_dem(plan)
            if self.solver is not None and self.dem is not None:
                from fdcoupling.coupling import CoupledStep

                numerics = self.scene.data["numerics"]
                self.coupled = CoupledStep(
                    self.solver, self.dem, self.forcing, virtual_mass=self.virtual_mass,
                    implicit_drag=numerics["implicit_drag"],
                    lubrication_range=numerics["lubrication_range"],
                    lubrication_min_gap=numerics["lubrication_min_gap"])
            elif self.forcing is not None:  # a prescribed motion: force measured in the step
                self.forcing.check_resolution(self.particles.radius)
                self.forcing.attach(self.solver, prescribed=True)
        except InputError as err:
            if str(err).startswith(scene.source):
                raise
            raise InputError(f"{scene.source}: {err}") from None
        self._built = True

    def _build_fluid(self, dt: float) -> None:
        from fdcoupling.coupling import DirectForcing, PenaltyForcing
        from fdcoupling.fluid import (
            MovingWall,
            NoSlip,
            Outflow,
            ProjectionSolver,
            SolverOptions,
            Velocity,
        )

        data, numerics, dim = self.scene.data, self.scene.data["numerics"], self.dim
        bcs = []
        for name in self.domain.boundary_names:
            bc = data["boundary"].get(name, {"type": "no_slip"})
            if bc["type"] == "no_slip":
                bcs.append(NoSlip(name))
            elif bc["type"] == "outflow":
                bcs.append(Outflow(name))
            elif bc["type"] == "moving_wall":
                bcs.append(MovingWall(name, tuple(bc["value"])))
            elif bc["value"] is not None:
                value = np.asarray(bc["value"], float)
                bcs.append(Velocity(name, lambda x, t, v=value: np.tile(v[:, None],
                                                                        (1, x.shape[1])),
                                    time_dependent=False))
            else:
                prof = velocity_profile(self.scene.source, f"boundary.{name}.expression",
                                        bc["expression"], dim)
                bcs.append(Velocity(name, prof, time_dependent=any(
                    "t" in compile(e, "", "eval").co_names for e in bc["expression"])))
        fluid = data["fluid"]
        particles = self.scene.has_particles
        if particles and numerics["forcing"] == "penalty":
            self.forcing = PenaltyForcing(self.domain.mesh, indicator=numerics["indicator"],
                                          width=numerics["smoothing_width"],
                                          quadrature_degree=numerics["quadrature_degree"],
                                          penalty=numerics["penalty"])
        scale = self.plan().steps.velocity_scale or 1.0
        # gravity acts on the particles (net of buoyancy, in the DEM); in the fluid it
        # would only add the hydrostatic pressure, so it is left out
        options = SolverOptions.default(dim, parallel=self.comm.size > 1).with_tolerance(
            numerics["solver_rtol"])
        self.solver = ProjectionSolver(
            self.domain, bcs, density=fluid["density"], viscosity=fluid["viscosity"], dt=dt,
            elements=numerics["elements"], options=options,
            extra_terms=self.forcing.terms if self.forcing is not None else None,
            max_velocity=100.0 * scale)
        if particles and numerics["forcing"] == "direct":
            self.forcing = DirectForcing(self.solver, indicator=numerics["indicator"],
                                         width=numerics["smoothing_width"])
        if fluid["initial_velocity"] is not None:
            u0 = np.asarray(fluid["initial_velocity"], float)
            self.solver.set_initial(lambda x: np.tile(u0[:, None], (1, x.shape[1])))

    def _build_dem(self, plan: Plan) -> None:
        from fdcoupling.dem import DEM, Interactions, Models

        data, numerics = self.scene.data, self.scene.data["numerics"]
        models, interactions = Models(**data["models"]), Interactions(**data["interactions"])
        walls = self.scene.walls(self.dim)
        self.dem = DEM(self.particles, self.scene.materials(), walls=walls,
                       gravity=self.scene.gravity(self.dim), models=models,
                       interactions=interactions, dt=plan.steps.dt_dem,
                       allow_large_dt=numerics["force_dt"], skin=numerics["dem_skin"],
                       fluid_density=data["fluid"]["density"] if self.scene.has_fluid else None,
                       free_flight=numerics["free_flight"])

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
        output = RunOutput(self, out_spec, restart_time=None if meta is None else meta["t"])
        self._chunk = output.dem_chunk
        every_ck = out_spec.get("checkpoint_every")
        every_ck = t_end / 10 if every_ck is None else every_ck
        self.status = "running"
        stop = {"signal": 0}
        old = {}

        def handler(signum, frame):
            stop["signal"] = signum

        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                old[sig] = signal.signal(sig, handler)
            except ValueError:  # not the main thread
                pass
        from fdcoupling.scene.progress import Progress

        progress = Progress(self.comm, t_end, quiet=self.quiet)
        start = time.perf_counter()
        t = self.time
        progress.update(t, 0)
        last_ck = meta
        k_ck = int(np.floor(t / every_ck + 1e-9)) if every_ck else 0
        error = None
        try:
            output.write(t, first=meta is None)
            while t < t_end - 1e-9 * t_end:
                self._advance(dt, t_end)
                t = self.time
                output.write(t)
                progress.update(t, self.steps_done)
                if every_ck and t >= (k_ck + 1) * every_ck - 1e-9 * every_ck and t < t_end - 1e-9:
                    k_ck = int(np.floor(t / every_ck + 1e-9))
                    last_ck = self.checkpoint(output.checkpoint_folder, t)
                if self.comm.allreduce(stop["signal"], op=MPI.MAX):
                    break
        except SimulationError as err:
            where = (f"; the last checkpoint is {last_ck['folder']} (t = {last_ck['t']:.6g} s): "
                     f"continue with --restart {self.out}" if last_ck else "; no checkpoint "
                     "was written")
            error = SimulationError(f"{self.scene.source}: {err}{where}")
            self.status = "failed"
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
        progress.close()
        wall = self.comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
        signum = stop["signal"] if error is None else 0
        if signum:
            self.status = "interrupted"
            last_ck = self.checkpoint(output.checkpoint_folder, self.time)
            self.log(f"interrupted (signal {signum}) at t = {self.time:.6g} s; checkpoint "
                     f"written: continue with fdcoupling run {self.scene.source} --restart "
                     f"{self.out}")
        elif error is None:
            self.status = "completed"
            if every_ck:
                last_ck = self.checkpoint(output.checkpoint_folder, self.time)
        summary = output.finish(wall, self.status, error, signum)
        if error is not None:
            raise error
        self.exit_code = 128 + signum if signum else 0
        return summary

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
            n_old = len(p)
            self.dem.add(new)
            self.fixed = np.concatenate([self.fixed, np.zeros(len(pos), bool)])
            if self.coupled is not None:
                self.coupled.grow(n_old)
            pour[1] += len(pos)

    def _advance(self, dt: float, t_end: float) -> None:
        """One fluid step, or (DEM only) the DEM steps to the next output time."""
        if self.pours:
            self._pour()
        if self.coupled is not None:
            self.coupled.step()
        elif self.solver is not None:
            if self.forcing is not None:
                from fdcoupling.coupling.base import RigidBodies

                p = self.particles
                self.forcing.update(RigidBodies(p.x, p.v, p.omega, p.radius))
            self.solver.step()
        else:
            # to the next multiple of the output interval: the same stops in every run
            target = min((np.floor(self.dem.time / self._chunk + 1e-9) + 1) * self._chunk, t_end)
            self.dem.run(max(1, int(np.ceil((target - self.dem.time) / dt - 1e-9))))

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
        write_checkpoint(self.comm, folder, meta, solver=self.solver, dem=self.dem,
                         coupling=self.coupled, particles=self.particles)
        return {**meta, "folder": str(folder)}

    def _read_restart(self) -> dict:
        from fdcoupling.io.checkpoint import read_checkpoint

        meta = read_checkpoint(self.comm, self.restart)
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
        restore(self.comm, meta["folder"], solver=self.solver, dem=self.dem,
                coupling=self.coupled, particles=self.particles)
        if self.fixed is not None and len(self.fixed) < len(self.particles):
            self.fixed = np.concatenate([self.fixed, np.zeros(len(self.particles)
                                                              - len(self.fixed), bool)])
        if self.dem is not None and self.solver is None:
            self.dem.time = meta["t"]
        self.log(f"restarted from {meta['folder']} at t = {meta['t']:.6g} s (step {meta['step']})")
