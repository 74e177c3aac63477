# SPDX-License-Identifier: MIT
"""A scene in the unresolved mode: it plans with the coupling it asked for, runs, writes
the fluid fraction, restarts, and refuses what the mode cannot do with what to change."""

import json

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling.errors import InputError
from fdcoupling.scene import Scene, Simulation

from .scenes import BOUNCING_DISK, NEEDS_LAMMPS, UNRESOLVED_SETTLING, scene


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
    assert sim.fields.extremes.minimum > 0.9 and sim.fields.solid_volume() == pytest.approx(
        27 * np.pi * 2e-3**3 / 6, rel=1e-10)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


@pytest.mark.mpi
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
    ({"coupling": {"mode": "unresolved", "model": "B", "forces": ["pressure-gradient"]}},
     "model B's fluid carries the whole pressure gradient.*coupling.model = \"A\""),
    ({"coupling": {"mode": "unresolved", "model": "C"}}, "coupling.model"),
    ({"coupling": {"mode": "unresolved"}, "numerics": {"t_end": 0.2, "grad_div": -1.0}},
     "numerics.grad_div"),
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


@pytest.mark.parametrize("model", ["A", "B"])
def test_a_fixed_bed_carries_the_pressure_drop_of_its_closure(model, shared_tmp):
    # a lattice of fixed spheres filling a slip-walled column, water entering at U: what
    # the bed holds back, the sum of the fluid forces on its particles, is the pressure
    # drop across it (model A: drag plus -V grad p; model B: drag / eps), and each
    # particle's share is the closure's homogeneous bed (Gidaspow: Ergun's)
    # K(eps) U / eps^2 at its own eps, in both models
    from fdcoupling._dolfinx import MPI, dolfinx, ufl
    from fdcoupling.coupling.unresolved.drag import coefficient

    s, d, u_in = 2.6e-3, 2e-3, 0.005
    width, bottom, layers = 8 * s, 0.02, 12
    doc = {
        "gravity": [0.0, 0.0, -9.81],
        "domain": {"builder": "box", "lower": [0.0, 0.0, 0.0],
                   "upper": [width, width, 0.08], "n": [4, 4, 16]},
        "fluid": {"density": 1000.0, "viscosity": 1e-3},
        "boundary": {"bottom": {"type": "velocity", "value": [0.0, 0.0, u_in]},
                     "top": {"type": "outflow"},
                     **{b: {"type": "slip"} for b in ("left", "right", "front", "back")}},
        "particles": [{"radius": d / 2, "density": 2500.0, "motion": "fixed",
                       "generate": "lattice", "lower": [0.0, 0.0, bottom],
                       "upper": [width, width, bottom + layers * s], "spacing": s}],
        "coupling": {"mode": "unresolved", "drag": "gidaspow", "bandwidth": 1.5 * s,
                     "model": model},
        "numerics": {"t_end": 0.3, "dt": 0.01, "elements": "P1/P1"},
        "output": {"fields_every": 0.0, "checkpoint_every": 0.0},
    }
    sim = Simulation(Scene.from_dict(doc), out=shared_tmp / f"fixed_bed_{model}", quiet=True)
    assert f"model {model}, forces besides drag: " + (
        "pressure-gradient" if model == "A" else "none") in "\n".join(sim.plan().lines())
    sim.run()
    assert np.array_equal(sim.particles.x[:, 2] >= bottom, np.ones(len(sim.particles), bool))
    held = float(sim.hydro_force()[:, 2].sum())
    mesh, p = sim.solver.mesh, sim.solver.p
    ds = ufl.Measure("ds", domain=mesh, subdomain_data=sim.domain.facet_tags)
    inlet = ds(sim.domain.facet_tag("bottom"))
    drop = mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(p * inlet)),
                               op=MPI.SUM)
    assert held == pytest.approx(drop, rel=0.02)
    # each particle as in a homogeneous bed of the fluid fraction it sees
    eps = sim.coupled.fluid_fraction
    closure = float(np.sum(coefficient("gidaspow", d, eps, u_in / eps, 1000.0, 1e-3)
                           * u_in / eps**2))
    # (measured 2.5 % below; the whole bed at the lattice's eps = 0.76 would give 17 % more:
    # the smoothed ends see 0.88)
    assert held == pytest.approx(closure, rel=0.05)


LAMMPS_SETTLING = scene(UNRESOLVED_SETTLING, numerics__dem_engine="lammps",
                        numerics__t_end=0.1, output__checkpoint_every=0.05)


@NEEDS_LAMMPS
@pytest.mark.mpi
def test_the_lammps_engine_runs_the_unresolved_scene_as_the_builtin_one_and_restarts(
        shared_tmp):
    # no contacts here: the held force over a fluid step is constant, so the built-in
    # engine's one free-flight step and LAMMPS' sub-steps land on the same state; the
    # restart is what the two ranks are for (LAMMPS writes and reads its file collectively)
    if MPI.COMM_WORLD.size < 2:
        pytest.skip("needs 2 ranks")
    ends = []
    for engine in ("builtin", "lammps"):
        out = shared_tmp / engine
        sim = Simulation(Scene.from_dict(scene(LAMMPS_SETTLING, numerics__dem_engine=engine)),
                         out=out, quiet=True)
        if engine == "lammps":
            assert "DEM engine LAMMPS" in "\n".join(sim.plan().lines())
        sim.run()
        ends.append(np.loadtxt(out / "tracks.csv", delimiter=",", skiprows=1))
    assert np.allclose(ends[1][-27:], ends[0][-27:], rtol=1e-9, atol=1e-12)
    half = shared_tmp / "half"
    Simulation(Scene.from_dict(scene(LAMMPS_SETTLING, numerics__t_end=0.05)), out=half,
               quiet=True).run()
    Simulation(Scene.from_dict(LAMMPS_SETTLING), out=half, restart=half, quiet=True).run()
    restarted = np.loadtxt(half / "tracks.csv", delimiter=",", skiprows=1)
    assert np.allclose(restarted, ends[1], rtol=1e-6, atol=1e-9)


@NEEDS_LAMMPS
@pytest.mark.mpi
def test_lammps_particles_kept_on_their_ranks_run_as_gathered_ones_and_restart(shared_tmp):
    """numerics.dem_gather = false: each rank couples only its own particles, the tracks
    are written at the particles' interval, and the run and its restart end where the
    gathering run does."""
    kept = scene(LAMMPS_SETTLING, numerics__dem_gather=False)
    runs = {}
    for name, doc in (("gathered", LAMMPS_SETTLING), ("kept", kept)):
        sim = Simulation(Scene.from_dict(doc), out=shared_tmp / name, quiet=True)
        lines = "\n".join(sim.plan().lines())
        assert ("keeps and couples only its own" in lines) == (name == "kept")
        summary = sim.run()
        runs[name] = (np.loadtxt(shared_tmp / name / "tracks.csv", delimiter=",",
                                 skiprows=1), summary)
    (gathered, everywhere), (kept_rows, summary) = runs["gathered"], runs["kept"]
    times = np.unique(kept_rows[:, 0])
    assert len(times) < len(np.unique(gathered[:, 0]))  # not every step
    assert times[-1] == pytest.approx(0.1)
    assert np.allclose(kept_rows[-27:], gathered[-27:], rtol=1e-9, atol=1e-12)
    assert np.allclose(summary["results"]["final_position"],
                       everywhere["results"]["final_position"], rtol=1e-9, atol=1e-12)
    half = shared_tmp / "kept_half"
    Simulation(Scene.from_dict(scene(kept, numerics__t_end=0.05)), out=half,
               quiet=True).run()
    Simulation(Scene.from_dict(kept), out=half, restart=half, quiet=True).run()
    restarted = np.loadtxt(half / "tracks.csv", delimiter=",", skiprows=1)
    assert np.allclose(restarted[-27:], gathered[-27:], rtol=1e-6, atol=1e-9)


@NEEDS_LAMMPS
@pytest.mark.parametrize(("changes", "message"), [
    ({"coupling": {"mode": "resolved"}}, "runs DEM-only and unresolved scenes"),
    ({"models": {"van_der_waals": True}}, "does not map van_der_waals"),
    ({"numerics": {**LAMMPS_SETTLING["numerics"], "dem_threads": 2}},
     "one thread per rank"),
    ({"numerics": {**LAMMPS_SETTLING["numerics"], "dem_sort_interval": 0}},
     "LAMMPS sorts its atoms itself"),
    ({"numerics": {**LAMMPS_SETTLING["numerics"], "dem_gather": False},
      "coupling": {"mode": "unresolved", "coarse_graining": "kernel"}},
     "gather.: false needs a coarse graining that deposits a particle from its own cell"),
    ({"numerics": {**LAMMPS_SETTLING["numerics"], "dem_gather": False,
                   "dem_engine": "builtin"}}, "is the LAMMPS engine's"),
])
def test_what_the_lammps_engine_cannot_run_is_refused(changes, message, shared_tmp):
    doc = {**LAMMPS_SETTLING, **changes}
    with pytest.raises(InputError, match=f"numerics.dem_.*{message}"):
        Simulation(Scene.from_dict(doc), out=shared_tmp / "bad", quiet=True).plan()
