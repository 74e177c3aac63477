# SPDX-License-Identifier: MIT
"""A bed settled by a DEM-only scene is read by the next scene (``generate = "file"``), as
users of the peers prepare a bed before coupling it; a file that is not a bed of this
group is refused with what is wrong."""

import numpy as np
import pytest

from fdcoupling.errors import InputError
from fdcoupling.scene import Scene, Simulation

SETTLE = {
    "gravity": [0.0, 0.0, -9.81],
    "domain": {"builder": "box", "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.04],
               "n": [2, 2, 4]},
    "materials": {"glass": {"young": 1e6, "restitution": 0.3}},
    "particles": [{"radius": 1e-3, "density": 2500.0, "generate": "random", "count": 40,
                   "lower": [0.0, 0.0, 0.01], "upper": [0.02, 0.02, 0.04], "seed": 3}],
    "numerics": {"t_end": 0.05},
    "output": {"particles_every": 0.05},
}


def _bed_scene(path, radius=1e-3):
    return {"gravity": [0.0, 0.0, -9.81], "domain": SETTLE["domain"],
            "materials": SETTLE["materials"],
            "particles": [{"radius": radius, "density": 2500.0, "generate": "file",
                           "file": str(path)}],
            "numerics": {"t_end": 0.01}}


def test_a_settled_bed_is_read_by_the_next_scene(shared_tmp):
    out = shared_tmp / "settle"
    first = Simulation(Scene.from_dict(SETTLE), out=out, quiet=True)
    first.run()
    settled = first.particles
    for path in (out / "particles.pvd", sorted(out.glob("particles_*.vtu"))[-1]):
        # relative to the scene file's folder (here: the scene's base)
        again = Scene.from_dict(_bed_scene(path.name), base=out)
        p, fixed = again.particles(3)
        assert np.array_equal(p.x, settled.x) and np.array_equal(p.v, settled.v)
        assert np.array_equal(p.omega, settled.omega) and not fixed.any()
    # and it runs on from there
    Simulation(Scene.from_dict(_bed_scene(out / "particles.pvd")), out=shared_tmp / "next",
               quiet=True).run()


def test_a_file_that_is_not_this_groups_bed_is_refused(shared_tmp):
    out = shared_tmp / "settle2"
    Simulation(Scene.from_dict(SETTLE), out=out, quiet=True).run()
    with pytest.raises(InputError, match=r"particles\[0\].radius.*radii 0.001 \.\.\. 0.001"):
        Scene.from_dict(_bed_scene(out / "particles.pvd", radius=2e-3)).particles(3)
    with pytest.raises(InputError, match=r"particles\[0\].file.*cannot read"):
        Scene.from_dict(_bed_scene(out / "nothing.pvd")).particles(3)
    (out / "nameless.pvd").write_text('<VTKFile><Collection><DataSet timestep="0"/>'
                                      '</Collection></VTKFile>')
    with pytest.raises(InputError, match=r"particles\[0\].file.*lists no particle file"):
        Scene.from_dict(_bed_scene(out / "nameless.pvd")).particles(3)
    (out / "empty.vtu").write_text("not a vtu")
    with pytest.raises(InputError, match=r"particles\[0\].file.*cannot read"):
        Scene.from_dict(_bed_scene(out / "empty.vtu")).particles(3)
    doc = _bed_scene(out / "particles.pvd")
    del doc["particles"][0]["file"]
    with pytest.raises(InputError, match=r"particles\[0\].file.*required by generate"):
        Scene.from_dict(doc)
