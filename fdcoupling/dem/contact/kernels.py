# SPDX-License-Identifier: MIT
"""Compose the contact laws a scene switches on into compiled kernels.

``make_kernels(models, threaded)`` returns the force (body forces, pairs, planes and
cylinders), triangle-mesh, multi-step and integration kernels of :mod:`.composed` for that
combination of laws: the switches are compile-time constants, so the branches of laws that
are off are removed by the compiler (an unused law costs nothing), and the compiled code is
cached on disk. The kernels take their arrays as named structures (:class:`Bodies`,
:class:`Loads`, :class:`PairList`, the materials' ``PairTable``).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import sys
import tempfile
import typing
from functools import cache
from pathlib import Path

__all__ = ["PARAM", "Bodies", "Kernels", "Loads", "Models", "PairList", "make_kernels"]

#: Index of each scalar parameter in the ``params`` array the kernels take.
PARAM = {name: i for i, name in enumerate((
    "dt", "k_n", "hamaker", "vdw_min_separation", "vdw_cutoff", "eps_r", "elec_cutoff",
    "surface_tension", "cos_theta", "rupture_distance", "repulsion_range", "eps_particles",
    "eps_walls", "viscosity", "lubrication_range", "lubrication_min_gap", "planar",
))}


class Bodies(typing.NamedTuple):
    """The particle arrays the kernels read (and the run kernel integrates): positions,
    velocities, angular velocities (n x 3), radii, masses, moments of inertia, material
    ids, charges, whether each feels the lubrication law (1.0 or 0.0) and whether it was
    within the list's reach of a plane or cylinder when the list was built (True or False;
    the others skip the wall loop until the next build) (n)."""

    x: typing.Any
    v: typing.Any
    w: typing.Any
    r: typing.Any
    m: typing.Any
    inertia: typing.Any
    mat: typing.Any
    q: typing.Any
    lub: typing.Any
    near_wall: typing.Any


class Loads(typing.NamedTuple):
    """What the force kernel starts from and fills: force and torque (n x 3, filled), the
    force on each wall (filled), the buoyant mass and gravity (the body force), and the
    external force and torque (n x 3, e.g. hydrodynamic)."""

    F: typing.Any
    T: typing.Any
    wall_force: typing.Any
    m_eff: typing.Any
    g: typing.Any
    F_ext: typing.Any
    T_ext: typing.Any


class PairList(typing.NamedTuple):
    """A neighbour list as the pair kernel takes it: pairs (i[k], j[k]), i < j. For the
    threaded kernels also the pairs in blocks of their first particle's row, ``block_pairs[
    block_start[b]:block_start[b + 1]]`` ascending, each reaching at most ``reach[0]``
    blocks ahead, and the pairs that reach farther (``far``), from
    :func:`fdcoupling.dem.neighbours.pair_blocks`; empty for the serial kernels."""

    i: typing.Any
    j: typing.Any
    block_start: typing.Any
    block_pairs: typing.Any
    far: typing.Any
    reach: typing.Any


class Models(typing.NamedTuple):
    """Which laws are on. ``normal`` is "hertz" or "linear"."""

    normal: str = "hertz"
    tangential: bool = True
    rolling: bool = False
    van_der_waals: bool = False
    electrostatic: bool = False
    capillary: bool = False
    repulsion: bool = False
    lubrication: bool = False  # normal squeeze-film force below the mesh resolution
    limit_force: bool = False  # clip an attractive (negative) normal contact force to zero


#: the modules whose code or constants (PARAM) the composed kernels use: a change to any
#: makes new kernels
_SOURCES = ("composed", "kernels", "cohesion", "hertz", "linear", "lubrication", "repulsion",
            "rolling", "tangential")
_CONFIG = re.compile(r"# --- configuration ---\n.*?# --- end of configuration ---", re.S)


def _cache_folder() -> Path:
    """Where the composed kernel modules (and numba's compiled code beside them) are kept:
    ``$FDCOUPLING_CACHE``, else ``$XDG_CACHE_HOME/fdcoupling``, else ``~/.cache/fdcoupling``;
    a temporary folder where none of these can be written."""
    base = os.environ.get("FDCOUPLING_CACHE") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fdcoupling"
    for folder in (Path(base), Path(tempfile.gettempdir()) / f"fdcoupling-{os.getuid()}"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise OSError("dem: no writable folder for the compiled kernels (set FDCOUPLING_CACHE)")


class Kernels(typing.NamedTuple):
    """The compiled kernels of one combination of laws (:mod:`.composed`)."""

    force: typing.Callable
    mesh: typing.Callable
    run: typing.Callable
    initial_integrate: typing.Callable
    final_integrate: typing.Callable
    threaded: bool


@cache
def make_kernels(models: Models, threaded: bool = False) -> Kernels:
    """The compiled kernels for this combination of laws, serial or with numba's parallel
    loops (``threaded``; they take twice as long to compile): a copy of :mod:`.composed`
    with its configuration set, cached on disk by a hash of its text and of the laws it
    calls. The threaded kernels give the same numbers on any thread count (no sum depends
    on how the particles are shared among threads); the serial ones differ from them in
    the last bits."""
    config = {"use_hertz": models.normal == "hertz", "tangential": models.tangential,
              "rolling": models.rolling, "vdw": models.van_der_waals,
              "elec": models.electrostatic, "cap": models.capillary, "rep": models.repulsion,
              "limit": models.limit_force, "lub": models.lubrication, "parallel": threaded}
    here = Path(__file__).parent
    template = (here / "composed.py").read_text()
    block = "\n".join(f"{k} = {v!r}" for k, v in config.items())
    source = _CONFIG.sub(lambda _: f"# --- configuration ---\n{block}\n"
                         "# --- end of configuration ---", template)
    digest = hashlib.sha256("".join([source] + [(here / f"{name}.py").read_text()
                                               for name in _SOURCES[1:]]
                                    + [(here.parent / f"{name}.py").read_text()
                                       for name in ("integrator", "trimesh")]).encode())
    name = f"dem_kernels_{digest.hexdigest()[:20]}"
    path = _cache_folder() / f"{name}.py"
    if not path.is_file() or path.read_text() != source:
        tmp = path.with_name(f"{name}.{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)  # atomic: ranks writing the same module at once are safe
    module = sys.modules.get(name)
    if module is None:  # registered first: numba's cached code refers to it by name
        spec = importlib.util.spec_from_file_location(name, path)
        module = sys.modules[name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return Kernels(module.force_kernel, module.mesh_kernel, module.run_kernel,
                   module.initial_integrate, module.final_integrate, threaded)
