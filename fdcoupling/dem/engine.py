# SPDX-License-Identifier: MIT
"""Which program runs the DEM: the built-in engine (numba, every particle on every rank)
or LAMMPS (:mod:`fdcoupling.dem.lammps_engine`, the particles spread over the ranks)."""

from __future__ import annotations

from fdcoupling.errors import InputError

__all__ = ["DEFAULT_ENGINE", "ENGINES", "LAMMPS_THREADS", "make_dem"]

ENGINES = ("builtin", "lammps")
DEFAULT_ENGINE = "builtin"
#: why the LAMMPS engine takes no thread count
LAMMPS_THREADS = "threads are the built-in engine's; LAMMPS runs one thread per rank"


def make_dem(comm, engine: str, particles, materials, **options):
    """The DEM system of ``particles`` on ``engine``; ``options`` are
    :class:`~fdcoupling.dem.system.DEM`'s keywords (``threads`` and ``free_flight`` are the
    built-in engine's own)."""
    if engine == "builtin":
        from fdcoupling.dem.system import DEM

        return DEM(particles, materials, **options)
    if engine == "lammps":
        from fdcoupling.dem.lammps_engine import LammpsDEM

        if options.pop("threads", None) not in (None, 1):
            raise InputError(f"dem: {LAMMPS_THREADS} (start more ranks)")
        options.pop("free_flight", None)  # the built-in engine's shortcut for few particles
        return LammpsDEM(comm, particles, materials, **options)
    raise InputError(f"dem: engine must be one of {', '.join(ENGINES)}; got {engine!r}")
