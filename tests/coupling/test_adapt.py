# SPDX-License-Identifier: MIT
"""Dynamic refinement: the mesh that follows the particles."""

import numpy as np
import pytest
from mpi4py import MPI
from scene.scenes import FOLLOWED_DISK, scene

from fdcoupling import meshing
from fdcoupling.coupling import FollowingMesh
from fdcoupling.errors import InputError
from fdcoupling.scene import Scene, Simulation


def _base():
    return meshing.box(MPI.COMM_WORLD, (0.0, 0.0), (1.0, 1.0), h=0.2)


def test_remesh_is_due_after_the_trigger_distance_or_new_particles():
    following = FollowingMesh(_base(), cells_per_diameter=4, shell=1.0, trigger=0.5)
    x, r = np.array([[0.5, 0.5, 0.0]]), np.array([0.1])
    following.mesh_around(x, r)
    assert not following.due(x + [0.099, 0.0, 0.0], r)  # 0.5 x shell x d = 0.1
    assert following.due(x + [0.101, 0.0, 0.0], r)
    assert following.due(np.vstack([x, x + 0.3]), np.array([0.1, 0.1]))
    assert following.due(x, np.array([0.05]))


@pytest.mark.parametrize("kwargs, match", [
    ({"trigger": 0.0}, "trigger"), ({"trigger": 1.5}, "trigger"), ({"shell": -1.0}, "shell"),
    ({"cells_per_diameter": 0.5}, "cells_per_diameter"),
])
def test_bad_parameters_are_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        FollowingMesh(_base(), **kwargs)


def test_a_neutrally_buoyant_disk_stays_at_rest_across_remeshes(shared_tmp, monkeypatch):
    """Re-made at every step, the mesh hands on a flow at rest and the held forces: the
    transfer adds no momentum to the fluid or the disk (remeshing on 2 ranks: the restart
    test of the runner)."""
    doc = scene(FOLLOWED_DISK, numerics__t_end=0.05)
    doc["particles"][0]["density"] = doc["fluid"]["density"]
    doc["output"] = {"fields_every": 0.025, "checkpoint_every": 0.0}
    sim = Simulation(Scene.from_dict(doc), out=shared_tmp / "neutral", quiet=True)
    sim.plan()
    monkeypatch.setattr(sim.following, "due", lambda x, r: True)
    summary = sim.run()
    assert summary["adapt"]["remeshes"] == sim.steps_done == 5
    assert np.abs(sim.particles.v).max() < 1e-12
    umax = MPI.COMM_WORLD.allreduce(float(np.abs(sim.solver.u.x.array).max()), op=MPI.MAX)
    assert umax < 1e-12
