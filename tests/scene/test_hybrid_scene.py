# SPDX-License-Identifier: MIT
"""Scenes in the hybrid modes: ``auto`` classifies each particle by its size against the
mesh and says why, a mix runs as one hybrid step and restarts where it stopped, resolved
particles are held among free ones, and what neither mode takes is refused with the ways
out."""

import numpy as np
import pytest

from fdcoupling.errors import InputError
from fdcoupling.scene import Scene, Simulation

from .scenes import UNRESOLVED_SETTLING, scene

#: a sphere of d = 8 mm (5.7 cells of 1.4 mm across) above 27 of d = 2 mm in 4 mm cells,
#: settling through the liquid of UNRESOLVED_SETTLING
HYBRID = scene(UNRESOLVED_SETTLING, coupling__mode="auto", numerics__t_end=0.02,
               numerics__elements="P2/P1", output__checkpoint_every=0.01)
HYBRID["domain"] = {"builder": "box", "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.04],
                    "h": 0.004, "refine": [{"center": [0.01, 0.01, 0.012], "radius": 0.006,
                                            "h": 0.0014, "transition": 0.004}]}
HYBRID["particles"] = HYBRID["particles"] + [
    {"radius": 0.004, "density": 1150.0, "positions": [[0.01, 0.01, 0.012]]}]


@pytest.mark.parametrize("forcing", ["penalty", "direct"])
def test_auto_classifies_the_particles_and_runs_them_in_one_hybrid_step(forcing, shared_tmp):
    out = shared_tmp / f"hybrid_{forcing}"
    sim = Simulation(Scene.from_dict(scene(HYBRID, numerics__forcing=forcing)), out=out,
                     quiet=True)
    lines = "\n".join(sim.plan().lines())
    assert f"forcing   {forcing}, sharp indicator" in lines
    assert "coupling.mode = 'auto' -> hybrid" in lines
    assert "1 resolved" in lines and "27 unresolved" in lines
    assert "forcing" in lines and "unresolved: diffusion coarse graining" in lines
    sim.run()
    assert (out / "fluid_fraction.bp").exists()
    p = sim.particles
    large = np.flatnonzero(p.radius > 0.003)
    assert len(large) == 1 and p.v[large[0], 2] < 0  # heavier than the liquid: it sinks
    assert np.all(p.v[p.radius < 0.003, 2] < 0)
    # no small-particle volume inside the large one, and none lost
    fields = sim.fields
    assert fields.solid_volume() == pytest.approx(27 * np.pi * 2e-3**3 / 6, rel=1e-10)


@pytest.mark.mpi
def test_a_hybrid_scene_restarts_where_it_stopped(shared_tmp):
    whole, half = shared_tmp / "hybrid_whole", shared_tmp / "hybrid_half"
    Simulation(Scene.from_dict(HYBRID), out=whole, quiet=True).run()
    Simulation(Scene.from_dict(scene(HYBRID, numerics__t_end=0.01)), out=half,
               quiet=True).run()
    Simulation(Scene.from_dict(HYBRID), out=half, restart=half, quiet=True).run()
    ends = [np.loadtxt(folder / "tracks.csv", delimiter=",", skiprows=1)[-1]
            for folder in (whole, half)]
    # the large sphere's motion (t, id, x, v, omega) as uninterrupted; its force to the
    # solvers' tolerance (their first guesses after a restart differ: 4e-5 measured)
    assert np.allclose(ends[0][:11], ends[1][:11], rtol=1e-6, atol=1e-9)
    assert np.allclose(ends[0][11:], ends[1][11:], rtol=1e-3)


def test_auto_with_one_kind_of_particle_is_that_mode(shared_tmp):
    sim = Simulation(Scene.from_dict(scene(UNRESOLVED_SETTLING, coupling__mode="auto")),
                     out=shared_tmp / "auto_unresolved", quiet=True)
    assert "-> unresolved: d = 0.002: 27 unresolved" in "\n".join(sim.plan().lines())


@pytest.mark.parametrize(("changes", "message"), [
    # 4 mm spheres in 4 mm cells: neither resolved nor unresolved
    ({"particles": [{"radius": 0.002, "density": 1200.0, "positions": [[0.01, 0.01, 0.03]]}],
      "domain": {"builder": "box", "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.04],
                 "h": 0.0016}},
     "neither resolved nor unresolved.*refine the mesh to h <= 0.001.*h >= 0.002"),
])
def test_what_the_hybrid_modes_cannot_do_is_refused(changes, message, shared_tmp):
    with pytest.raises(InputError, match=message):
        Simulation(Scene.from_dict({**HYBRID, **changes}), out=shared_tmp / "bad",
                   quiet=True).plan()


@pytest.mark.parametrize("base", [HYBRID, UNRESOLVED_SETTLING], ids=["hybrid", "unresolved"])
def test_strong_coupling_is_refused_outside_the_resolved_mode(base, shared_tmp):
    bad = scene(base, numerics__coupling_iterations=3)
    with pytest.raises(InputError, match="numerics.coupling_iterations.*resolved mode's"):
        Simulation(Scene.from_dict(bad), out=shared_tmp / "bad", quiet=True).plan()


def test_a_hybrid_scene_holds_its_fixed_resolved_particle_among_free_ones(shared_tmp):
    """The large sphere fixed (an immersed body, as a tube in a fluidised bed): the DEM
    holds it where it is while the small ones settle, and its fluid force is recorded."""
    held = scene(HYBRID, numerics__t_end=0.01)
    held["particles"] = HYBRID["particles"][:-1] + [{**HYBRID["particles"][-1],
                                                     "motion": "fixed"}]
    out = shared_tmp / "hybrid_held"
    sim = Simulation(Scene.from_dict(held), out=out, quiet=True)
    sim.run()
    p = sim.particles
    large = np.flatnonzero(p.radius > 0.003)[0]
    assert np.array_equal(p.x[large], [0.01, 0.01, 0.012]) and not np.any(p.v[large])
    assert np.all(p.v[p.radius < 0.003, 2] < 0)  # the small ones fall
    tracks = np.loadtxt(out / "tracks.csv", delimiter=",", skiprows=1)
    last = tracks[(tracks[:, 0] == tracks[-1, 0]) & (tracks[:, 1] == p.ids[large])][0]
    assert np.array_equal(last[11:], sim.hydro_force()[large]) and np.any(last[11:])


@pytest.mark.parametrize(("mode", "fixed_group", "velocity", "message"), [
    # a fixed and a free group in the resolved or unresolved mode
    ("unresolved", 0, None, "mixing fixed and free particles.*hybrid modes only"),
    # the small ones fixed among a free large one: no place to hold them
    ("auto", 0, None, "27 fixed particles are unresolved"),
    # a held particle is at rest
    ("hybrid", 1, [0.0, 0.0, -0.01], "particles.velocity.*held at rest"),
])
def test_fixed_particles_among_free_ones_that_no_step_can_hold_are_refused(
        mode, fixed_group, velocity, message, shared_tmp):
    bad = scene(HYBRID, coupling__mode=mode)
    groups = [dict(g) for g in HYBRID["particles"]]
    groups[fixed_group]["motion"] = "fixed"
    if velocity is not None:
        groups[fixed_group]["velocity"] = velocity
    bad["particles"] = groups
    with pytest.raises(InputError, match=message):
        Simulation(Scene.from_dict(bad), out=shared_tmp / "bad_held", quiet=True).plan()


def test_a_hybrid_scene_of_fixed_particles_only_measures_the_flow_through_them(shared_tmp):
    """Every particle fixed (a packed bed around an immersed body, no DEM): the liquid
    flowing up through them pushes the large sphere up."""
    fixed = scene(HYBRID, numerics__t_end=0.01)
    fixed["particles"] = [{**g, "motion": "fixed"} for g in HYBRID["particles"]]
    fixed["boundary"] = {"bottom": {"type": "velocity", "value": [0.0, 0.0, 0.01]},
                         "top": {"type": "outflow"}}
    sim = Simulation(Scene.from_dict(fixed), out=shared_tmp / "hybrid_fixed", quiet=True)
    assert "not built: every particle is fixed" in "\n".join(sim.plan().lines())
    sim.run()
    large = np.flatnonzero(sim.particles.radius > 0.003)[0]
    assert sim.hydro_force()[large, 2] > 0


def _fraction_inside(sim, index: int) -> np.ndarray:
    """The fluid fraction at this rank's dofs well inside particle ``index`` (some on one
    rank at least)."""
    fraction = sim.fields.fraction
    x = fraction.function_space.tabulate_dof_coordinates()
    p = sim.particles
    inside = np.linalg.norm(x - p.x[index], axis=1) < 0.8 * p.radius[index]
    assert sim.comm.allreduce(int(np.count_nonzero(inside))) > 0
    return fraction.x.array[inside]


#: HYBRID with its small spheres poured above the large one at 1300 per second, in steps
#: of 5 ms: 1, 7, 14 and 20 of them in the four steps
POURED = scene(HYBRID, numerics__dt=0.005)
POURED["particles"] = [{**{k: v for k, v in HYBRID["particles"][0].items() if k != "spacing"},
                        "generate": "poured", "count": 27, "rate": 1300.0},
                       HYBRID["particles"][1]]


@pytest.mark.mpi
def test_a_hybrid_scene_pours_its_small_particles_and_restarts_where_it_stopped(shared_tmp):
    """A poured group is of its first particle's class: the poured spheres are unresolved
    (their volume in the fields, none of it inside the large one), the large one resolved;
    a restart after half of the pour goes on as the uninterrupted run."""
    whole, half = shared_tmp / "hybrid_poured", shared_tmp / "hybrid_poured_half"
    sim = Simulation(Scene.from_dict(POURED), out=whole, quiet=True)
    assert "1 unresolved" in "\n".join(sim.plan().lines())  # the first of the pour
    sim.run()
    p = sim.particles
    small = p.radius < 0.003
    assert np.count_nonzero(small) == 20
    assert sim.fields.solid_volume() == pytest.approx(20 * np.pi * 2e-3**3 / 6, rel=1e-10)
    assert np.all(_fraction_inside(sim, int(np.flatnonzero(~small)[0])) == 1.0)
    Simulation(Scene.from_dict(scene(POURED, numerics__t_end=0.01)), out=half,
               quiet=True).run()
    again = Simulation(Scene.from_dict(POURED), out=half, restart=half, quiet=True)
    again.run()
    assert np.allclose(again.particles.x, p.x, rtol=0, atol=1e-9)
    assert again.fields.solid_volume() == pytest.approx(sim.fields.solid_volume(), rel=1e-12)


#: HYBRID on its 4 mm base mesh with spheres of 1 mm, the large sphere (3000 kg/m^3: it
#: falls 1 mm in 0.02 s) followed by the refined mesh (about d / 5 to half a diameter
#: beyond it, re-made after 0.2 mm; meshed anew by gmsh, whose tetrahedra come out at about
#: 1.3 times the size asked for: d / 6.5 asked)
#: (numerics.force_dt: the step's CFL bound takes the sphere's terminal velocity, 0.8 m/s,
#: where it reaches 0.1 m/s in the run)
ADAPTIVE = scene(HYBRID, domain__adapt={"cells_per_diameter": 6.5, "shell": 0.5,
                                        "transition": 0.5, "trigger": 0.05},
                 numerics__dt=0.005, numerics__force_dt=True)
del ADAPTIVE["domain"]["refine"]
ADAPTIVE["particles"] = [{**HYBRID["particles"][0], "radius": 5e-4},
                         {**HYBRID["particles"][-1], "density": 3000.0}]


def test_cells_refined_too_finely_for_the_unresolved_particles_are_refused(shared_tmp):
    # the 2 mm spheres of HYBRID in the cells of d / 8 around the 8 mm one
    bad = scene(ADAPTIVE, domain__adapt={})
    bad["particles"] = [HYBRID["particles"][0], ADAPTIVE["particles"][1]]
    with pytest.raises(InputError, match="domain.adapt.cells_per_diameter.*lower "
                                         "cells_per_diameter from 8"):
        Simulation(Scene.from_dict(bad), out=shared_tmp / "bad_adapt", quiet=True).plan()


@pytest.mark.mpi
def test_a_hybrid_scene_refines_around_its_resolved_particle_as_it_moves(shared_tmp):
    """domain.adapt in a hybrid scene: the particles the base mesh does not take as
    unresolved are resolved and followed by the refined mesh; across remeshes the small
    ones' volume stays in the fields, none inside the large one, and the run restarts
    where it stopped."""
    whole, half = shared_tmp / "hybrid_adapt", shared_tmp / "hybrid_adapt_half"
    sim = Simulation(Scene.from_dict(ADAPTIVE), out=whole, quiet=True)
    lines = "\n".join(sim.plan().lines())
    assert "1 resolved (d / 6.5 asked of the following mesh" in lines
    assert "27 unresolved" in lines
    assert "dynamic refinement" in lines
    summary = sim.run()
    assert summary["adapt"]["remeshes"] >= 2
    p = sim.particles
    large = np.flatnonzero(p.radius > 0.003)[0]
    assert p.x[large, 2] < 0.012 - 5e-4  # it fell through the re-made meshes
    assert sim.fields.solid_volume() == pytest.approx(27 * np.pi * 1e-3**3 / 6, rel=1e-10)
    assert sim.fields.mesh is sim.solver.mesh
    assert np.all(_fraction_inside(sim, large) == 1.0)
    Simulation(Scene.from_dict(scene(ADAPTIVE, numerics__t_end=0.01)), out=half,
               quiet=True).run()
    again = Simulation(Scene.from_dict(ADAPTIVE), out=half, restart=half, quiet=True)
    again.run()
    assert np.allclose(again.particles.x, p.x, rtol=0, atol=1e-9)
