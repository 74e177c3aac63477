# SPDX-License-Identifier: MIT
"""Scenes and the runner: a TOML file describes what to simulate; the runner builds only
the parts it needs and runs it.

- :mod:`.schema`: every key, its type, default and unit (and the docs table);
- :mod:`.scene`: :class:`Scene`, a validated scene (``Scene.from_toml(path)``);
- :mod:`.timesteps`: the fluid (CFL), DEM (Rayleigh) and coupling (relaxation) steps;
- :mod:`.simulation`: :class:`Simulation`, build and run (``Simulation(scene).run()``);
- :mod:`.output`, :mod:`.progress`: what a run writes and shows.
"""

from fdcoupling.scene.scene import Scene
from fdcoupling.scene.schema import SCHEMA, schema_markdown
from fdcoupling.scene.simulation import Plan, Simulation

__all__ = ["SCHEMA", "Plan", "Scene", "Simulation", "schema_markdown"]
