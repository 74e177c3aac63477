# SPDX-License-Identifier: MIT
"""The per-particle registry: fields registered by other layers grow with the particles
and are saved and restored with them."""

import numpy as np
import pytest

from fdcoupling.dem import DEM, Material, Particles, box_walls
from fdcoupling.dem.particles import registered


def test_registered_fields_grow_with_the_particles_with_their_fill():
    p = Particles.create([[0.0, 0.0, 0.1], [0.1, 0.0, 0.1]], 0.01, 1000.0)
    p.register("hydro_force", (3,))
    p.register("cell_size", fill=0.5)
    p["hydro_force"][1] = (1.0, 2.0, 3.0)
    p.append(Particles.create([[0.2, 0.0, 0.1]], 0.01, 1000.0))
    assert p["hydro_force"].shape == (3, 3)
    np.testing.assert_array_equal(p["hydro_force"][1:], [[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(p["cell_size"], [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="built-in"):
        p.register("radius")
    with pytest.raises(ValueError, match="shape"):
        p["cell_size"] = np.zeros(2)


def test_a_layer_attribute_is_the_registered_field():
    class Layer:
        value = registered("value", "dem.particles")

        def __init__(self, dem):
            self.dem = dem
            dem.particles.register("value", (3,))

    p = Particles.create([[0.0, 0.0, 0.05]], 0.01, 1000.0)
    dem = DEM(p, [Material(1e7)], walls=box_walls((-1, -1, 0), (1, 1, 1)))
    layer = Layer(dem)
    layer.value += 2.0
    assert p["value"][0, 2] == 2.0 and layer.value is p["value"]
    assert dem.force is p["force"]  # the DEM's own vectors live there too


def test_the_state_holds_every_saved_field_and_restores_it():
    p = Particles.create([[0.0, 0.0, 0.05], [0.05, 0.0, 0.05]], 0.01, 1000.0)
    dem = DEM(p, [Material(1e7)], walls=box_walls((-1, -1, 0), (1, 1, 1)))
    p.register("fixed", dtype=bool, fill=False)[0] = True
    p.register("scratch", saved=False)
    dem.run(20)
    state = dem.state_dict()
    assert "particles.fixed" in state and "particles.force" in state
    assert "particles.scratch" not in state
    q = Particles.create([[0.0, 0.0, 0.05], [0.05, 0.0, 0.05]], 0.01, 1000.0)
    again = DEM(q, [Material(1e7)], walls=box_walls((-1, -1, 0), (1, 1, 1)))
    q.register("fixed", dtype=bool, fill=False)
    again.load_state_dict(state)
    np.testing.assert_array_equal(q.x, p.x)
    np.testing.assert_array_equal(again.force, dem.force)
    np.testing.assert_array_equal(q["fixed"], [True, False])
    again.run(10)
    dem.run(10)
    np.testing.assert_array_equal(q.x, p.x)  # the restored system goes on identically
