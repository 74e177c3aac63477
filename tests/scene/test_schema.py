# SPDX-License-Identifier: MIT
"""The scene schema: defaults, suggestions, and the documentation table."""

import pytest

from fdcoupling.errors import InputError
from fdcoupling.scene import SCHEMA, Scene, schema_markdown
from fdcoupling.scene.timesteps import terminal_velocity

from .scenes import BOUNCING_DISK, scene


def test_defaults_are_filled_in():
    s = Scene.from_dict(scene())
    assert s.data["numerics"]["cfl"] == SCHEMA.keys["numerics"].keys["cfl"].default
    assert s.data["numerics"]["elements"] == "P2/P1"
    assert s.data["particles"][0]["motion"] == "free"
    assert s.dim == 2 and s.name == "scene"


def test_unknown_key_gets_the_nearest_valid_one():
    doc = scene()
    doc["numerics"]["cfll"] = 0.5
    with pytest.raises(InputError, match=r"unknown key 'cfll'; did you mean 'cfl'\?"):
        Scene.from_dict(doc, "my.toml")


def test_physics_hash_ignores_output_and_end_time():
    a = Scene.from_dict(scene())
    b = Scene.from_dict(scene(numerics__t_end=9.0, output__fields_every=1.0))
    c = Scene.from_dict(scene(fluid__viscosity=0.06))
    assert a.physics_hash == b.physics_hash != c.physics_hash
    assert a.hash != b.hash
    # a copy of the scene under another name and description restarts from it
    d = Scene.from_dict(scene(scene__name="longer", scene__description="to t = 9 s"))
    assert d.physics_hash == a.physics_hash


def test_a_poisson_ratio_of_minus_one_is_refused():
    doc = scene()
    doc["materials"]["disk"]["poisson"] = -1.0
    with pytest.raises(InputError, match=r"materials.disk.poisson'?: must be > -1"):
        Scene.from_dict(doc, "my.toml")


def test_every_key_is_documented():
    text = schema_markdown()
    for name, section in SCHEMA.keys.items():
        for key in getattr(section, "keys", {}):
            assert f"`{key}`" in text, f"{name}.{key} missing from the schema table"


def test_terminal_velocity_matches_stokes_at_low_reynolds():
    d, rho_p, rho_f, mu, g = 3e-5, 2500.0, 1000.0, 1e-3, 9.81
    stokes = (rho_p - rho_f) * g * d**2 / (18 * mu)  # Re = 0.02
    assert terminal_velocity(d, rho_p, rho_f, mu, g) == pytest.approx(stokes, rel=0.015)
    # Re ~ 0.8: Schiller-Naumann's 1 + 0.15 Re^0.687 slows it by 11 %
    d = 1e-4
    stokes = (rho_p - rho_f) * g * d**2 / (18 * mu)
    assert terminal_velocity(d, rho_p, rho_f, mu, g) == pytest.approx(stokes / 1.13, rel=0.01)
    assert terminal_velocity(d, rho_f, rho_f, mu, g) == 0.0


def test_bouncing_disk_scene_is_valid():
    assert Scene.from_dict(BOUNCING_DISK).has_fluid
