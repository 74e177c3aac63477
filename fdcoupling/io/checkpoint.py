# SPDX-License-Identifier: MIT
"""Checkpoints without adios4dolfinx: per-rank arrays of the fluid state, one file of the
particle state.

A checkpoint is a folder: ``fluid_rank<r>.npz`` on every rank (the velocity history and
pressure as the rank's local dof arrays, ghosts included, with the dof coordinates to check
the partition on reading), ``state.npz`` (the complete DEM and coupling state, the same on
every rank, written by rank 0) and ``checkpoint.json`` (time, step, ranks, scene hash). It
is written to ``<folder>.tmp`` and renamed, so a checkpoint folder is always complete.
Reading needs the same mesh and number of ranks (the mesh partition is deterministic).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["read_checkpoint", "restore", "write_checkpoint"]

#: DEM attributes saved (arrays, or scalars stored as 0-d arrays)
_DEM_ARRAYS = ("force", "torque", "external_force", "external_torque", "wall_force",
               "wall_history", "pair_history", "_keys", "mesh_history", "_mesh_keys",
               "_x_build")
_DEM_SCALARS = ("time", "_time_build", "step_count", "contacts", "free_flight_steps")
_PARTICLE_ARRAYS = ("x", "v", "omega", "ids")
_PARTICLE_PROPERTIES = ("radius", "density", "material")
_FLUID = ("u", "u_n", "u_nm1", "p")
_COUPLING = ("hydro_force", "hydro_torque", "_momentum", "_angular", "_a_prev", "_alpha_prev")


def _dem_state(dem) -> dict:
    state = {f"dem.{k}": np.asarray(getattr(dem, k)) for k in _DEM_ARRAYS + _DEM_SCALARS}
    state.update({f"particles.{k}": getattr(dem.particles, k)
                  for k in _PARTICLE_ARRAYS + _PARTICLE_PROPERTIES})
    state["dem.pairs_i"], state["dem.pairs_j"] = dem.pairs
    state["dem.mesh_pairs_p"], state["dem.mesh_pairs_t"] = dem.mesh_pairs
    state["walls.plane_array"] = dem.walls.plane_array
    state["walls.vertices"] = dem.walls.vertices
    return state


def _set_dem_state(dem, state: dict) -> None:
    p = dem.particles
    n = len(p)
    if len(state["particles.x"]) > n and "particles.radius" in state:  # poured since
        from fdcoupling.dem import Particles

        for k in ("x", "v", "omega"):  # the first ones where they were, then the others
            getattr(p, k)[...] = state[f"particles.{k}"][:n]
        extra = slice(n, None)
        dem.add(Particles.create(state["particles.x"][extra], state["particles.radius"][extra],
                                 state["particles.density"][extra],
                                 material=state["particles.material"][extra], dim=p.dim))
    if len(state["particles.x"]) != len(p) or np.any(state["particles.ids"] != p.ids):
        raise InputError("restart: the checkpoint holds other particles than the scene")
    for k in _PARTICLE_ARRAYS:
        getattr(p, k)[...] = state[f"particles.{k}"]
    for k in _DEM_ARRAYS:
        setattr(dem, k, state[f"dem.{k}"].copy())
    for k in _DEM_SCALARS:
        setattr(dem, k, type(getattr(dem, k))(state[f"dem.{k}"]))
    dem.pairs = (state["dem.pairs_i"].copy(), state["dem.pairs_j"].copy())
    dem.mesh_pairs = (state["dem.mesh_pairs_p"].copy(), state["dem.mesh_pairs_t"].copy())
    dem.walls.plane_array[...] = state["walls.plane_array"]
    dem.walls.vertices[...] = state["walls.vertices"]


def write_checkpoint(comm, folder: str | Path, meta: dict, *, solver=None, dem=None,
                     coupling=None, particles=None) -> Path:
    """Write the state of the parts that exist; returns the checkpoint folder."""
    folder = Path(folder)
    tmp = folder.with_name(folder.name + ".tmp")
    if comm.rank == 0:
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    comm.barrier()
    if solver is not None:
        arrays = {k: getattr(solver, k).x.array for k in _FLUID}
        arrays["V_coords"] = solver.V.tabulate_dof_coordinates()
        arrays["Q_coords"] = solver.Q.tabulate_dof_coordinates()
        arrays["scalars"] = np.array([solver.t, solver.step_count, solver._history], float)
        np.savez(tmp / f"fluid_rank{comm.rank}.npz", **arrays)
    if comm.rank == 0:
        state = {}
        if dem is not None:
            state.update(_dem_state(dem))
        elif particles is not None:
            state.update({f"particles.{k}": getattr(particles, k) for k in _PARTICLE_ARRAYS})
        if coupling is not None:
            for k in _COUPLING:
                value = getattr(coupling, k)
                state[f"coupling.{k}"] = np.array([]) if value is None else value
        np.savez(tmp / "state.npz", **state)
        (tmp / "checkpoint.json").write_text(json.dumps({**meta, "ranks": comm.size}, indent=1))
    comm.barrier()
    if comm.rank == 0:
        shutil.rmtree(folder, ignore_errors=True)
        tmp.rename(folder)
    comm.barrier()
    return folder


def read_checkpoint(comm, folder: str | Path) -> dict:
    """The metadata of a checkpoint, checked to be readable with this communicator."""
    folder = Path(folder)
    if (folder / "checkpoint").is_dir() and not (folder / "checkpoint.json").is_file():
        folder = folder / "checkpoint"
    meta_file = folder / "checkpoint.json"
    if not meta_file.is_file():
        raise InputError(f"restart: {folder} holds no checkpoint (no checkpoint.json); give "
                         "the output folder of the run or its checkpoint folder")
    meta = json.loads(meta_file.read_text())
    if meta["ranks"] != comm.size:
        raise InputError(f"restart: the checkpoint in {folder} was written by {meta['ranks']} "
                         f"rank(s); restart it with mpiexec -n {meta['ranks']} (this run has "
                         f"{comm.size})")
    meta["folder"] = str(folder)
    return meta


def restore(comm, folder: str | Path, *, solver=None, dem=None, coupling=None,
            particles=None) -> None:
    """Load a checkpoint (see :func:`read_checkpoint`) into the parts."""
    folder = Path(folder)
    if solver is not None:
        data = np.load(folder / f"fluid_rank{comm.rank}.npz")
        same = (data["V_coords"].shape == solver.V.tabulate_dof_coordinates().shape
                and np.allclose(data["V_coords"], solver.V.tabulate_dof_coordinates())
                and np.allclose(data["Q_coords"], solver.Q.tabulate_dof_coordinates()))
        if not comm.allreduce(same, op=_land()):
            raise InputError(f"restart: the mesh of the scene differs from the one of the "
                             f"checkpoint in {folder} (other mesh settings or ranks)")
        for k in _FLUID:
            getattr(solver, k).x.array[:] = data[k]
        t, steps, history = data["scalars"]
        solver.t, solver.step_count, solver._history = float(t), int(steps), bool(history)
    state = dict(np.load(folder / "state.npz"))
    if dem is not None:
        _set_dem_state(dem, state)
    elif particles is not None:
        for k in _PARTICLE_ARRAYS:
            getattr(particles, k)[...] = state[f"particles.{k}"]
    if coupling is not None:
        for k in _COUPLING:
            value = state[f"coupling.{k}"]
            setattr(coupling, k, None if value.size == 0 and k in ("_a_prev", "_alpha_prev")
                    else value.copy())


def _land():
    from mpi4py import MPI

    return MPI.LAND
