# SPDX-License-Identifier: MIT
"""Checkpoints without adios4dolfinx: per-rank arrays of the fluid state, one file of the
particle state.

A checkpoint is a folder: ``fluid_rank<r>.npz`` on every rank (the velocity history and
pressure as the rank's local dof arrays, ghosts included, with the dof coordinates to check
the partition on reading), ``state.npz`` (the complete DEM and coupling state, the same on
every rank, written by rank 0) and ``checkpoint.json`` (time, step, ranks, scene hash). It
is written to ``<folder>.tmp``; the previous one is renamed ``<folder>.old``, the new one
renamed into place, and only then the old one removed: at every moment a complete
checkpoint is on disk (a run killed between the two renames leaves ``<folder>.old``,
which :func:`read_checkpoint` takes, saying so; a leftover ``.tmp`` is never read).
Reading needs the same mesh and number of ranks (the mesh partition is deterministic).
"""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["read_checkpoint", "restore", "write_checkpoint"]

#: the particle fields saved when there is no DEM (a prescribed motion)
_PARTICLES = ("x", "v", "omega", "ids")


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
        np.savez(tmp / f"fluid_rank{comm.rank}.npz", **solver.state_dict())
    # on every rank: a coupling's state may be gathered (the fluid fraction's field), a
    # distributed DEM writes its own restart collectively
    coupled = {} if coupling is None else coupling.state_dict()
    dem_state = {} if dem is None else dem.state_dict()
    if comm.rank == 0:
        state = dict(dem_state)
        if dem is None and particles is not None:
            state.update({f"particles.{k}": getattr(particles, k) for k in _PARTICLES})
        state.update({f"coupling.{k}": v for k, v in coupled.items()})
        np.savez(tmp / "state.npz", **state)
        (tmp / "checkpoint.json").write_text(json.dumps({**meta, "ranks": comm.size}, indent=1))
    comm.barrier()
    if comm.rank == 0:
        old = _previous(folder)
        shutil.rmtree(old, ignore_errors=True)
        if folder.exists():
            folder.rename(old)
        tmp.rename(folder)
        shutil.rmtree(old, ignore_errors=True)
    comm.barrier()
    return folder


def _previous(folder: Path) -> Path:
    return folder.with_name(folder.name + ".old")


def read_checkpoint(comm, folder: str | Path) -> dict:
    """The metadata of a checkpoint, checked to be readable with this communicator."""
    folder = Path(folder)
    recovered = None
    if not (folder / "checkpoint.json").is_file():
        for candidate in (folder / "checkpoint", _previous(folder / "checkpoint"),
                          _previous(folder)):
            if (candidate / "checkpoint.json").is_file():
                if candidate.name.endswith(".old"):
                    recovered = (f"restart: no checkpoint in {candidate.with_suffix('')} (a "
                                 f"run stopped while replacing it); using the previous one, "
                                 f"{candidate}")
                folder = candidate
                break
    meta_file = folder / "checkpoint.json"
    if not meta_file.is_file():
        raise InputError(f"restart: {folder} holds no checkpoint (no checkpoint.json); give "
                         "the output folder of the run or its checkpoint folder")
    try:
        meta = json.loads(meta_file.read_text())
        ranks = int(meta["ranks"])
        for key in ("t", "step", "dt", "physics_hash", "scene"):
            meta[key]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(f"restart: checkpoint {folder} is unreadable: {err!r}; restart from "
                         "another checkpoint or start the run again") from None
    if ranks != comm.size:
        raise InputError(f"restart: the checkpoint in {folder} was written by {meta['ranks']} "
                         f"rank(s); restart it with mpiexec -n {meta['ranks']} (this run has "
                         f"{comm.size})")
    meta["folder"] = str(folder)
    if recovered:
        meta["recovered"] = recovered
    return meta


#: what each rank's fluid file must hold (ProjectionSolver.state_dict)
_FLUID_KEYS = {"u", "u_n", "u_nm1", "p", "V_coords", "Q_coords", "scalars"}


def restore(comm, folder: str | Path, *, solver=None, dem=None, coupling=None,
            particles=None) -> None:
    """Load a checkpoint (see :func:`read_checkpoint`) into the parts. A file that cannot
    be read (truncated, empty, garbled, missing), on any rank, is bad input on all."""
    folder = Path(folder)
    fluid = state = problem = None
    try:
        if solver is not None:
            fluid = dict(np.load(folder / f"fluid_rank{comm.rank}.npz"))
            if missing := sorted(_FLUID_KEYS - set(fluid)):
                raise ValueError(f"fluid_rank{comm.rank}.npz lacks {missing}")
        state = dict(np.load(folder / "state.npz"))
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        problem = f"{err!r}"
    problems = [p for p in comm.allgather(problem) if p]
    if problems:
        raise InputError(f"restart: checkpoint {folder} is unreadable: {problems[0]}; restart "
                         "from another checkpoint or start the run again")
    if solver is not None:
        try:
            solver.load_state_dict(fluid)
        except InputError as err:
            raise InputError(f"restart: checkpoint {folder}: {err}") from None
    try:
        if dem is not None:
            dem.load_state_dict(state)
        elif particles is not None:
            for k in _PARTICLES:
                getattr(particles, k)[...] = state[f"particles.{k}"]
        if coupling is not None:
            prefix = "coupling."
            coupling.load_state_dict({k[len(prefix):]: v for k, v in state.items()
                                      if k.startswith(prefix)})
    except (KeyError, ValueError) as err:  # the same file on every rank: no rank waits
        raise InputError(f"restart: checkpoint {folder} is unreadable: state.npz: {err!r}; "
                         "restart from another checkpoint or start the run again") from None
