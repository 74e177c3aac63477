# SPDX-License-Identifier: MIT
"""Functions moved to a re-made mesh (fluid.transfer): copying the coefficients at the
nodes both meshes share, and evaluating the old functions at the others in the old cells
located by the k-d tree, gives DOLFINx's non-matching interpolation over every cell."""

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling import meshing
from fdcoupling._dolfinx import dolfinx
from fdcoupling.fluid.transfer import interpolate_onto


def _field(x):
    """Not in any polynomial space: away from the shared nodes an interpolation of it
    differs from its values on the old mesh, so a node wrongly copied shows."""
    return np.stack([np.sin(3 * x[0]) * np.cos(2 * x[1]) + x[2], np.exp(x[0] * x[1]),
                     np.cos(x[2] + x[0])])


def _bisected(comm, centre):
    base = meshing.box(comm, (0, 0, 0), (1, 1, 1), n=(4, 4, 4))
    return meshing.refine_locally(base, [meshing.Refinement(centre, 0.3, 0.08, 0.2)])


def _meshed(comm, centre):  # gmsh's mesh anew: no node in common but the corners
    return meshing.box(comm, (0, 0, 0), (1, 1, 1), h=0.25,
                       refinements=[meshing.Refinement(centre, 0.3, 0.08, 0.2)])


@pytest.mark.mpi
@pytest.mark.parametrize("make", [_bisected, _meshed], ids=["bisected", "meshed-anew"])
@pytest.mark.parametrize(("degree", "shape"), [(2, (3,)), (1, ())])
def test_the_copy_at_shared_nodes_is_the_full_interpolation(degree, shape, make):
    comm = MPI.COMM_WORLD
    old, new = (make(comm, c) for c in ((0.5, 0.5, 0.55), (0.5, 0.5, 0.4)))
    spaces = [dolfinx.fem.functionspace(m.mesh, ("Lagrange", degree, shape))
              for m in (old, new)]
    source = dolfinx.fem.Function(spaces[0])
    source.interpolate(_field if shape else lambda x: _field(x)[0])
    fast, full = dolfinx.fem.Function(spaces[1]), dolfinx.fem.Function(spaces[1])
    fast.x.array[:] = np.nan  # a coefficient neither copied nor interpolated shows
    interpolated, cells = interpolate_onto([fast], [source])

    tdim = new.mesh.topology.dim
    imap = new.mesh.topology.index_map(tdim)
    every = np.arange(imap.size_local + imap.num_ghosts, dtype=np.int32)
    full.interpolate_nonmatching(source, every,
                                 dolfinx.fem.create_interpolation_data(spaces[1], spaces[0],
                                                                       every))
    full.x.scatter_forward()
    assert np.all(np.isfinite(fast.x.array))
    assert np.allclose(fast.x.array, full.x.array, rtol=0, atol=1e-12)
    # DOLFINx's search was left only what this rank's old cells do not hold: nothing on
    # one rank; under MPI the nodes near the new partition's edges
    if comm.size == 1:
        assert interpolated == 0
    assert comm.allreduce(interpolated) < 0.5 * comm.allreduce(cells)
