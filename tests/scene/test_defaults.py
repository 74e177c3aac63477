# SPDX-License-Identifier: MIT
"""A scene and the Python API give the same defaults: every schema key that maps to a
parameter of the API has that parameter's default."""

import dataclasses
import inspect

import pytest

from fdcoupling.coupling import (
    CoupledStep,
    DirectForcing,
    PenaltyForcing,
    PhaseFields,
    UnresolvedStep,
)
from fdcoupling.coupling.base import QUADRATURE_DEGREE
from fdcoupling.dem import DEM, Interactions, Material, Models
from fdcoupling.errors import InputError
from fdcoupling.fluid import ProjectionSolver, SolverOptions
from fdcoupling.scene.schema import SCHEMA
from fdcoupling.scene.validation import default


def _parameter(func, name):
    return inspect.signature(func).parameters[name].default


#: (section, key) -> the API's default of the parameter it sets
MAPPED = {
    ("numerics", "elements"): _parameter(ProjectionSolver, "elements"),
    ("numerics", "solver_rtol"): SolverOptions.default(3).momentum["ksp_rtol"],
    ("numerics", "indicator"): _parameter(PenaltyForcing, "indicator"),
    ("numerics", "smoothing_width"): _parameter(PenaltyForcing, "width"),
    ("numerics", "penalty"): _parameter(PenaltyForcing, "penalty"),
    ("numerics", "quadrature_degree"): _parameter(PenaltyForcing, "quadrature_degree"),
    ("numerics", "implicit_drag"): _parameter(CoupledStep, "implicit_drag"),
    ("numerics", "lubrication_range"): _parameter(CoupledStep, "lubrication_range"),
    ("numerics", "lubrication_min_gap"): _parameter(CoupledStep, "lubrication_min_gap"),
    ("numerics", "virtual_mass"): _parameter(CoupledStep, "virtual_mass"),
    ("numerics", "free_flight"): _parameter(DEM, "free_flight"),
    ("numerics", "dem_dt"): _parameter(DEM, "dt"),
    ("numerics", "dem_skin"): _parameter(DEM, "skin"),
    ("numerics", "dem_sort_interval"): _parameter(DEM, "sort_interval"),
    ("coupling", "coarse_graining"): _parameter(PhaseFields, "coarse_graining"),
    ("coupling", "bandwidth"): _parameter(PhaseFields, "bandwidth"),
    ("coupling", "fraction_rate"): _parameter(PhaseFields, "fraction_rate"),
    ("coupling", "min_fluid_fraction"): _parameter(PhaseFields, "min_fluid_fraction"),
    ("coupling", "drag"): _parameter(UnresolvedStep, "drag"),
    ("coupling", "forces"): _parameter(UnresolvedStep, "forces"),
    ("coupling", "model"): _parameter(PhaseFields, "model"),
    ("numerics", "grad_div"): _parameter(ProjectionSolver, "grad_div"),
    **{("materials", k): v for k, v in Material._field_defaults.items()},
    **{("models", k): Models._field_defaults[k] for k in SCHEMA.keys["models"].keys},
    **{("interactions", f.name): f.default for f in dataclasses.fields(Interactions)
       if f.name in SCHEMA.keys["interactions"].keys},
}


@pytest.mark.parametrize(("section", "key"), sorted(MAPPED))
def test_schema_default_is_the_api_default(section, key):
    assert default(section, key) == MAPPED[section, key]


def test_the_direct_forcing_has_the_penalty_forcing_defaults():
    for name in ("indicator", "width", "min_cells_per_diameter"):
        assert _parameter(DirectForcing, name) == _parameter(PenaltyForcing, name)


def test_every_law_of_the_schema_is_mapped():
    for section in ("models", "interactions", "materials"):
        keys = [k for k in SCHEMA.keys[section].keys if k != "young"]
        assert all((section, k) in MAPPED for k in keys), section
    assert QUADRATURE_DEGREE[2] > QUADRATURE_DEGREE[3]  # the doc text names both


def test_an_absent_section_validates_to_its_defaults():
    from fdcoupling.scene import Scene

    from .scenes import scene

    data = Scene.from_dict(scene()).data
    assert data["models"] == {k: default("models", k) for k in SCHEMA.keys["models"].keys}
    assert data["output"]["plots"] is True
    assert data["reference"] is None  # has required keys: absent means no reference


def test_the_default_remesh_makes_a_generated_domain_anew_and_bisects_a_mesh_file(tmp_path):
    """remesh = "auto": gmsh where it generates the domain (a box here), bisection of the
    base for a mesh file, which gmsh cannot make anew."""
    import copy

    from fdcoupling.scene import Scene

    from .scenes import FOLLOWED_DISK_GMSH

    generated = Scene.from_dict(FOLLOWED_DISK_GMSH)
    assert generated.data["domain"]["adapt"]["remesh"] == "auto"
    assert generated.remesh == "gmsh"
    from_file = copy.deepcopy(FOLLOWED_DISK_GMSH)
    from_file["domain"] = {"builder": "file", "file": "box.msh",
                           "adapt": from_file["domain"]["adapt"]}
    (tmp_path / "box.msh").touch()  # read only when the mesh is built
    assert Scene.from_dict(from_file, base=tmp_path).remesh == "bisect"
    from_file["domain"]["adapt"]["remesh"] = "gmsh"
    with pytest.raises(InputError, match="domain.adapt.remesh"):
        Scene.from_dict(from_file, base=tmp_path)
