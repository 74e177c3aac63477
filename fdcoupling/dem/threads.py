# SPDX-License-Identifier: MIT
"""How many threads the DEM's compiled loops use.

On more than one thread the contact, wall, integration and list-build loops are numba
parallel loops written so that their result does not depend on the thread count
(docs/method.md, "DEM"): a run on 2 or 8 threads gives the same trajectory bit for bit;
one thread runs the serial kernels, whose pair sums differ in the last bits. The default
is ``OMP_NUM_THREADS`` when it is set (as in LAMMPS and LIGGGHTS), else one thread: on the
2-core machines measured (docs/performance.md) a second thread gains 1.46x at 5000 and
1.58x at 50 000 spheres (medians of five rounds), every MPI rank of a coupled run holds
the whole built-in DEM (ranks x threads would exceed the cores), and the threaded kernels
take twice as long to compile.
"""

from __future__ import annotations

import contextlib
import os

import numba

from fdcoupling.errors import InputError

__all__ = ["LAYER_PRIORITY", "check_threads", "default_threads", "max_threads",
           "using_threads"]

#: numba's threading layers in the order tried. numba puts TBB first when a TBB runtime is
#: installed (Debian's liggghts brings one), and on TBB the threaded kernels ran 10-20x
#: slower than on OpenMP (measured: 0.3-0.8 M against 5.2 M particle-steps/s, 5000
#: spheres on 2 threads). NUMBA_THREADING_LAYER or NUMBA_THREADING_LAYER_PRIORITY override.
LAYER_PRIORITY = ("omp", "workqueue", "tbb")
if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = list(LAYER_PRIORITY)


def max_threads() -> int:
    """The most threads numba can start in this process (``NUMBA_NUM_THREADS``)."""
    return int(numba.config.NUMBA_NUM_THREADS)


def _int_env(name: str) -> int | None:
    try:
        value = int(os.environ.get(name, ""))
    except ValueError:
        return None
    return value if value > 0 else None


def default_threads() -> int:
    """``OMP_NUM_THREADS`` if set (at most :func:`max_threads`), else 1."""
    return min(_int_env("OMP_NUM_THREADS") or 1, max_threads())


def check_threads(threads: int | None) -> int:
    """The thread count to use: ``threads``, or :func:`default_threads` for None.

    Raises:
        InputError: not an integer in 1 … :func:`max_threads`.
    """
    if threads is None:
        return default_threads()
    if isinstance(threads, bool) or int(threads) != threads or not 1 <= threads <= max_threads():
        raise InputError(f"dem: threads must be an integer in 1 … {max_threads()} (the cores "
                         f"numba may use; NUMBA_NUM_THREADS raises it), got {threads!r}")
    return int(threads)


@contextlib.contextmanager
def using_threads(threads: int):
    """Run numba's parallel loops on ``threads`` threads inside the block."""
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        yield
    finally:
        numba.set_num_threads(before)
