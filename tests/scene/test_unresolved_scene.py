# SPDX-License-Identifier: MIT
"""A scene in the unresolved mode: it plans with the coupling it asked for, runs, writes
the fluid fraction, restarts, and refuses what the mode cannot do with what to change."""

import json

import numpy as np
import pytest

from fdcoupling.errors import InputError
from fdcoupling.scene import Scene, Simulation

from .scenes import BOUNCING_DISK, UNRESOLVED_SETTLING, scene


@pytest.mark.mpi
def test_an_unresolved_scene_runs_and_writes_the_fluid_fraction(shared_tmp):
    out = shared_tmp / "unresolved"
    sim = Simulation(Scene.from_dict(UNRESOLVED_SETTLING), out=out, quiet=True)
    lines = "\n".join(sim.plan().lines())
    assert "unresolved: diffusion coarse graining, b = 0.012 m (6 d), di-felice drag" in lines
    summary = sim.run()
    assert (out / "fluid_fraction.bp").exists()
    assert set(summary["time_shares"]) == {"dem", "fluid", "forcing"}
    p = sim.particles
    # 27 spheres settle (down, at most their single-sphere terminal velocity, 31 mm/s, and
    # more than half of it after 0.2 s = 1.5 relaxation times) and keep their lattice
    assert len(p) == 27
    vz = p.v[:, 2]
    assert np.all(vz < -0.015) and np.all(vz > -0.0315)
    assert sim.forcing.extremes.minimum > 0.9 and sim.forcing.solid_volume() == pytest.approx(
        27 * np.pi * 2e-3**3 / 6, rel=1e-10)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


def test_an_unresolved_scene_restarts_where_it_stopped(shared_tmp):
    whole, half = shared_tmp / "whole", shared_tmp / "half"
    Simulation(Scene.from_dict(UNRESOLVED_SETTLING), out=whole, quiet=True).run()
    first = scene(UNRESOLVED_SETTLING, numerics__t_end=0.1)
    Simulation(Scene.from_dict(first), out=half, quiet=True).run()
    sim = Simulation(Scene.from_dict(UNRESOLVED_SETTLING), out=half, restart=half, quiet=True)
    sim.run()
    done = Simulation(Scene.from_dict(UNRESOLVED_SETTLING), out=whole, quiet=True)
    done.plan()
    ends = [np.loadtxt(folder / "tracks.csv", delimiter=",", skiprows=1)[-1]
            for folder in (whole, half)]
    assert np.allclose(ends[0], ends[1], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(("changes", "message"), [
    ({"particles": [{"radius": 0.005, "density": 1200.0, "positions": [[0.01, 0.01, 0.02]]}]},
     "coupling.mode = \"resolved\""),
    ({"coupling": {"mode": "unresolved", "bandwidth": 0.001}}, "smaller than the largest"),
    ({"coupling": {"mode": "unresolved", "drag": "nope"}}, "coupling.drag"),
    ({"coupling": {"mode": "unresolved", "forces": ["pressure-gradient", "safman-mei"]}},
     "coupling.forces': each entry must be one of.*did you mean 'saffman-mei'"),
    ({"coupling": {"mode": "unresolved", "forces": ["viscous-stress"]}}, "needs a P2 velocity"),
])
def test_what_the_unresolved_mode_cannot_do_is_refused(changes, message, shared_tmp):
    doc = {**UNRESOLVED_SETTLING, **changes}
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        Simulation(Scene.from_dict(doc), out=shared_tmp / "bad", quiet=True).plan()


def test_a_2d_scene_cannot_be_unresolved(shared_tmp):
    doc = scene(BOUNCING_DISK, coupling__mode="unresolved")
    doc["domain"]["h"] = 0.5
    doc["domain"].pop("refine_path")
    with pytest.raises(InputError, match="needs a 3D scene"):
        Simulation(Scene.from_dict(doc), out=shared_tmp / "bad2d", quiet=True).plan()
