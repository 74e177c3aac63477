# SPDX-License-Identifier: MIT
"""Metrics of a verification or benchmark case and their JSON form."""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path

__all__ = ["CaseResult", "Metric", "cores", "write_csv"]

Mode = typing.Literal["rel", "abs", "max", "range", "info"]


@dataclasses.dataclass
class Metric:
    """One measured number against its reference.

    Modes: ``rel`` passes when |value - reference| / |reference| <= tolerance; ``abs`` when
    |value - reference| <= tolerance; ``max`` when value <= tolerance (an error measure);
    ``range`` when reference[0] <= value <= reference[1]; ``info`` is reported only.
    """

    value: float
    reference: float | list[float] | None = None
    tolerance: float | None = None
    mode: Mode = "rel"
    unit: str = ""

    @property
    def rel_error(self) -> float | None:
        ref = self.reference
        if isinstance(ref, (list, tuple)):
            ref = 0.5 * (ref[0] + ref[1])
        if ref is None or ref == 0 or not math.isfinite(self.value):
            return None
        return abs(self.value - ref) / abs(ref)

    @property
    def passed(self) -> bool | None:
        result = self._passed()
        return None if result is None else bool(result)

    def _passed(self):
        v = self.value
        if self.mode == "info":
            return None
        if not math.isfinite(v):
            return False
        if self.mode == "rel":
            return self.rel_error is not None and self.rel_error <= self.tolerance
        if self.mode == "abs":
            return abs(v - self.reference) <= self.tolerance
        if self.mode == "max":
            return v <= self.tolerance
        lo, hi = self.reference
        return lo <= v <= hi

    def as_dict(self) -> dict:
        rel = self.rel_error
        out = {"value": float(self.value), "reference": self.reference,
               "rel_error": None if rel is None else float(rel),
               "tolerance": self.tolerance, "mode": self.mode, "passed": self.passed}
        if self.unit:
            out["unit"] = self.unit
        return out


@dataclasses.dataclass
class CaseResult:
    """What a case returns: its metrics, its size and anything worth printing."""

    metrics: dict[str, Metric]
    dofs: int
    notes: dict = dataclasses.field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(m.passed is not False for m in self.metrics.values())


def write_csv(comm, out: Path | None, name: str, rows, header: str) -> None:
    """A case's table as ``out/name`` (rank 0; nothing without ``out``); numbers with 12
    significant digits, other entries (a model's name) as they are."""
    if out is None or comm.rank != 0:
        return
    import csv
    import numbers

    Path(out).mkdir(parents=True, exist_ok=True)
    with open(Path(out) / name, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header.split(","))
        for row in rows:
            writer.writerow([f"{v:.12g}" if isinstance(v, numbers.Real) else v for v in row])


def cores(comm, dem) -> int:
    """The cores a coupled run keeps busy: its ranks times the DEM's threads on each (the
    built-in DEM's threads, ``numerics.dem_threads``; one for LAMMPS)."""
    return comm.size * dem.threads
