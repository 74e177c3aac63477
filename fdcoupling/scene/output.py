# SPDX-License-Identifier: MIT
"""What a run writes: fields (VTX), particles (VTU + PVD), tracks (CSV), plots (PNG),
``summary.json`` (written last: a folder without it is a run that did not finish).

Every file is complete at every moment: the PVD collection is rewritten atomically, the
track CSV is flushed after each row block, and the VTX files are closed on interruption.
"""

from __future__ import annotations

import json
import platform
import time

import numpy as np

from fdcoupling.coupling.base import LAG_ADVICE
from fdcoupling.scene.sizes import peak_memory_mb

__all__ = ["RunOutput"]

TRACK_COLUMNS = ("t", "id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "Fx", "Fy", "Fz")
_QUANTITY = {"x": 2, "y": 3, "z": 4, "vx": 5, "vy": 6, "vz": 7}
#: particles shown in the plots (all are in the CSV)
PLOTTED = 10


class RunOutput:
    """The output of one run (or of one segment of a restarted run)."""

    def __init__(self, sim, spec: dict, restart_time: float | None = None) -> None:
        self.sim, self.comm = sim, sim.comm
        self.out = sim.out
        t_end = sim.scene.data["numerics"]["t_end"]
        fields = spec["fields_every"]
        self.fields_every = t_end / 20 if fields is None else fields
        particles = spec["particles_every"]
        self.particles_every = self.fields_every if particles is None else particles
        tracks = spec["tracks_every"]
        if not tracks and (sim.solver is None or sim.particles_distributed):
            # DEM only, or particles gathered only to be written: a row per output, not per
            # step
            tracks = self.particles_every or t_end / 100
        self.tracks_every = tracks
        self.plots = spec["plots"]
        self.checkpoint_folder = self.out / "checkpoint"
        intervals = [v for v in (self.particles_every, self.tracks_every) if v]
        #: DEM-only runs stop at multiples of this (set by the output, not by t_end)
        self.dem_chunk = min(intervals) if intervals else t_end / 100
        self.restart_time = restart_time
        self._clock: dict[str, int] = {}
        self.started = time.perf_counter()
        if self.comm.rank == 0:
            self.out.mkdir(parents=True, exist_ok=True)
            (self.out / "summary.json").unlink(missing_ok=True)  # written again at the end
        self.comm.barrier()
        segment = ""
        if restart_time is not None:
            k = 1
            while (self.out / f"velocity.restart{k}.bp").exists():
                k += 1
            segment = f".restart{k}"
        self.fields = None
        self._segment = segment
        self._open_fields(segment)
        self.pwriter = self.tracks = None
        if sim.particles is not None and self.comm.rank == 0:
            from fdcoupling.io import ParticleWriter

            if self.particles_every:
                self.pwriter = ParticleWriter(self.out)
                if restart_time is not None:
                    self.pwriter.resume(restart_time)
            path = self.out / "tracks.csv"
            kept = []
            if restart_time is not None and path.is_file():
                lines = path.read_text().splitlines()[1:]
                kept = [ln for ln in lines if float(ln.split(",", 1)[0]) <= restart_time
                        * (1 + 1e-12) + 1e-300]
            self.tracks = path.open("w")
            self.tracks.write(",".join(TRACK_COLUMNS) + "\n")
            self.tracks.writelines(ln + "\n" for ln in kept)
            self.tracks.flush()

    def _open_fields(self, suffix: str) -> None:
        sim = self.sim
        if sim.solver is not None and self.fields_every:
            from fdcoupling.io import FieldWriter

            self.fields = FieldWriter(self.comm, self.out, [sim.solver.u, sim.solver.p]
                                      + sim.extra_fields(), suffix=suffix)

    def new_mesh(self, k: int) -> None:
        """The fields move to a re-made mesh: the next ones go to files ``*.mesh<k>.bp``
        (VTX holds one mesh per file)."""
        if self.fields is not None:
            self.fields.close()
            self._open_fields(f"{self._segment}.mesh{k}")

    def _due(self, name: str, every: float, t: float) -> bool:
        """True when t has reached the next multiple of ``every`` (counted from 0)."""
        if not every:
            return False
        k = self._clock.get(name, int(np.floor(t / every + 1e-9)))
        if name not in self._clock:
            self._clock[name] = k
            return False
        if t >= (k + 1) * every * (1 - 1e-9):
            self._clock[name] = int(np.floor(t / every + 1e-9))
            return True
        return False

    def write(self, t: float, first: bool = False) -> None:
        """Write what is due at time t (everything at the start of a new run)."""
        sim = self.sim
        due_fields = self._due("fields", self.fields_every, t) or (first and self.fields_every)
        due_particles = (self._due("particles", self.particles_every, t)
                         or (first and self.particles_every))
        due_tracks = (not self.tracks_every or self._due("tracks", self.tracks_every, t)
                      or first)
        if self.restart_time is not None and abs(t - self.restart_time) < 1e-12 * max(t, 1):
            return  # the restart time is already in the files
        if self.fields is not None and due_fields:
            self.fields.write(t)
        if sim.particles is not None and (due_particles or due_tracks):
            sim.gather_particles()
        if self.comm.rank != 0 or sim.particles is None:
            return
        p = sim.particles
        if self.pwriter is not None and due_particles:
            self.pwriter.write(t, p)
        if due_tracks:
            force = sim.hydro_force()
            force = np.zeros((len(p), 3)) if force is None or len(force) != len(p) else force
            rows = np.column_stack([np.full(len(p), t), p.ids, p.x, p.v, p.omega, force])
            np.savetxt(self.tracks, rows, delimiter=",", fmt="%.17g")
            self.tracks.flush()

    # -- the end -------------------------------------------------------------------------
    def finish(self, wall: float, status: str, error, signum: int) -> dict:
        """Close the files, plot, and write summary.json; returns the summary."""
        sim, comm = self.sim, self.comm
        if self.fields is not None:
            self.fields.close()
        peak = peak_memory_mb(comm)
        summary = None
        if comm.rank == 0:
            if self.tracks is not None:
                self.tracks.close()
            summary = self._summary(wall, status, error, signum, peak)
            if self.plots and sim.particles is not None:
                self._plot(summary)
            (self.out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
        return comm.bcast(summary, root=0)

    def _tracks(self) -> np.ndarray:
        data = np.loadtxt(self.out / "tracks.csv", delimiter=",", skiprows=1, ndmin=2)
        return data

    def _summary(self, wall, status, error, signum, peak) -> dict:
        import mpi4py

        from fdcoupling import __version__

        sim, scene = self.sim, self.sim.scene
        versions = {"fdcoupling": __version__, "python": platform.python_version(),
                    "numpy": np.__version__, "mpi4py": mpi4py.__version__}
        if sim.solver is not None:
            import dolfinx
            import petsc4py

            versions.update(dolfinx=dolfinx.__version__, petsc4py=petsc4py.__version__)
        if sim.dem is not None:
            import numba

            versions["numba"] = numba.__version__
        plan = sim.plan()
        summary = {
            "scene": scene.name, "source": str(scene.source), "scene_hash": scene.hash,
            "status": status, "ranks": sim.comm.size, "versions": versions,
            "t": sim.time, "t_end": scene.data["numerics"]["t_end"], "steps": sim.steps_done,
            "dt": plan.steps.dt, "wall_s": wall, "core_s": wall * sim.comm.size,
            "peak_memory_mb": peak, "dofs": plan.dofs, "cells": plan.cells,
            "particles": 0 if sim.particles is None else len(sim.particles),
            "models": dict(plan.models),
            "time_steps": plan.steps._asdict(),
        }
        if self.restart_time is not None:
            summary["restarted_from_t"] = self.restart_time
        if error is not None:
            summary["error"] = str(error)
        if signum:
            summary["signal"] = signum
        if sim.coupled is not None:
            summary["time_shares"] = sim.coupled.times.shares()
            if getattr(sim.coupled, "coupling_iterations", 1) > 1:  # strongly coupled
                summary["strong_coupling"] = {
                    "passes_per_step": sim.coupled.passes_per_step,
                    "unconverged_steps": sim.coupled.unconverged_steps,
                    "largest_unconverged_residual": sim.coupled.unconverged_residual}
            if getattr(sim.coupled, "lags", None):  # the resolved step's
                summary["coupling_lag"] = lag = sim.coupled.lag()
                if sim.coupled.coupling_iterations == 1 and lag["median"] > LAG_ADVICE:
                    lag["advice"] = (
                        f"the particles moved with loads off the fluid's at the step's end by "
                        f"{lag['median']:.2g} of the load in the median step (largest "
                        f"{lag['largest']:.2g}), above {LAG_ADVICE:g}: the partitioned step "
                        "lags as it does in dense packings near density ratio 1, which then "
                        "oscillate; numerics.coupling_iterations = 10 takes each step again "
                        "until the two agree (docs/accuracy.md, \"The partitioned step's lag\")")
        if sim.following is not None:
            steps, after = (float(np.median(w)) if w else None for w in sim.step_walls)
            simulated = sim.time - (self.restart_time or 0.0)
            summary["adapt"] = {"remeshes": sim.following.remeshes,
                                "remeshes_per_s": sim.following.remeshes / simulated
                                if simulated > 0 else 0.0,
                                "remesh_s": sim.coupled.times.remesh if sim.coupled else 0.0,
                                "step_s": steps, "step_after_remesh_s": after,
                                "dofs_now": sim.solver.num_dofs}
        if sim.dem is not None:
            summary["dem"] = {"steps": sim.dem.step_count, "dt": sim.dem.dt}
            if hasattr(sim.dem, "stats"):  # the built-in engine's own counts
                summary["dem"].update(free_flight_steps=sim.dem.free_flight_steps,
                                      neighbour_builds=sim.dem.stats.builds)
        if sim.particles is not None:
            p = sim.particles
            summary["results"] = {"final_position": p.x[:PLOTTED].tolist(),
                                  "final_velocity": p.v[:PLOTTED].tolist()}
            data = self._tracks()
            if len(data):
                first = data[data[:, 1] == p.ids[0]]
                speed = np.linalg.norm(first[:, 5:8], axis=1)
                summary["results"]["particle0_max_speed"] = float(speed.max())
                ref = scene.data["reference"]
                if ref is not None:
                    tr, yr = scene.reference_curve()
                    q = (speed if ref["quantity"] == "speed"
                         else first[:, _QUANTITY[ref["quantity"]]])
                    sign = 1.0 if np.max(yr) >= -np.min(yr) else -1.0
                    peak_sim, peak_ref = float(np.max(sign * q)), float(np.max(sign * yr))
                    summary["results"]["reference"] = {
                        "quantity": ref["quantity"], "peak": sign * peak_sim,
                        "reference_peak": sign * peak_ref,
                        "peak_rel_error": peak_sim / peak_ref - 1.0 if peak_ref else None,
                        "label": ref["label"]}
        if sim.solver is not None:
            summary["solver_iterations"] = dict(sim.solver.iterations)
            summary["direct_solves"] = dict(sim.solver.direct_solves)
        return summary

    def _plot(self, summary: dict) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        sim, scene = self.sim, self.sim.scene
        data = self._tracks()
        if not len(data):
            return
        dim = sim.dim
        comps = "xyz"[:dim]
        ref = scene.data["reference"]
        curve = scene.reference_curve() if ref is not None else None
        for kind, offset, unit in (("velocity", 5, "m/s"), ("position", 2, "m")):
            fig, axes = plt.subplots(1, dim, figsize=(3.6 * dim, 3.2), squeeze=False)
            for k, ax in enumerate(axes[0]):
                for pid in sim.particles.ids[:PLOTTED]:
                    rows = data[data[:, 1] == pid]
                    ax.plot(rows[:, 0], rows[:, offset + k], label=f"particle {int(pid)}")
                name = ("v" if kind == "velocity" else "") + comps[k]
                if curve is not None and ref["quantity"] == name:
                    ax.plot(*curve, "o", mfc="none", ms=4, label=ref["label"])
                ax.set(xlabel="t (s)", ylabel=f"{name} ({unit})")
            if len(sim.particles) <= 4 or curve is not None:
                axes[0][-1].legend(fontsize=7)
            fig.suptitle(f"{scene.name}: particle {kind}")
            fig.tight_layout()
            fig.savefig(self.out / f"particles_{kind}.png", dpi=110)
            plt.close(fig)

