# SPDX-License-Identifier: MIT
"""Scenes and the runner: a TOML file describes what to simulate; the runner builds only
the parts it needs and runs it.

- :mod:`.schema`: every key, its type, default and unit;
- :mod:`.validation`: a document checked against the schema, defaults filled; the docs table;
- :mod:`.scene`: :class:`Scene`, a validated scene (``Scene.from_toml(path)``);
- :mod:`.timesteps`: the fluid (CFL), DEM (Rayleigh) and coupling (relaxation) steps;
- :mod:`.build`: the parts of a scene (mesh, forcing, solver, DEM, coupled step);
- :mod:`.plan`: the checks that need the mesh, the models and time steps (``check``);
- :mod:`.simulation`: :class:`Simulation`, the run loop (``Simulation(scene).run()``);
- :mod:`.output`, :mod:`.progress`: what a run writes and shows.
"""

from fdcoupling.scene.scene import Scene
from fdcoupling.scene.schema import SCHEMA
from fdcoupling.scene.simulation import Plan, Simulation
from fdcoupling.scene.validation import schema_markdown

__all__ = ["SCHEMA", "Plan", "Scene", "Simulation", "schema_markdown"]
