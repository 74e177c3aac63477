# SPDX-License-Identifier: MIT
"""Fields as ADIOS2 VTX (``.bp``) folders, which ParaView opens directly."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from fdcoupling._dolfinx import dolfinx

__all__ = ["FieldWriter"]


class FieldWriter:
    """Write functions of one space per file (VTX needs that) at given times.

    Args:
        comm: the communicator of the mesh.
        folder: output folder (created).
        functions: the functions to write; those of the same space share a ``.bp`` file.
        suffix: appended to the file names (a restarted run writes new files).
    """

    def __init__(self, comm, folder: str | Path, functions: Sequence[dolfinx.fem.Function],
                 suffix: str = ""):
        folder = Path(folder)
        if comm.rank == 0:
            folder.mkdir(parents=True, exist_ok=True)
        comm.barrier()
        groups: dict[int, list] = {}
        for f in functions:
            groups.setdefault(id(f.function_space), []).append(f)
        self.paths = [folder / f"{'_'.join(f.name for f in fs)}{suffix}.bp"
                      for fs in groups.values()]
        self._writers = [dolfinx.io.VTXWriter(comm, p, fs, engine="BP4")
                         for p, fs in zip(self.paths, groups.values(), strict=True)]

    def write(self, t: float) -> None:
        """Write every function at time ``t``."""
        for w in self._writers:
            w.write(t)

    def close(self) -> None:
        """Close the files (call before reading them)."""
        for w in self._writers:
            w.close()

    def __enter__(self) -> FieldWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
