# SPDX-License-Identifier: MIT
"""The runner: parts built only when needed, restart = uninterrupted, signals, MPI."""

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

from fdcoupling.scene import Scene, Simulation
from fdcoupling.scene.sizes import estimate_cells, peak_memory_mb

from .scenes import BOUNCING_DISK, FOLLOWED_DISK, FOLLOWED_DISK_GMSH, NEEDS_LAMMPS, scene

SCENES = Path(__file__).parents[2] / "demos" / "scenes"
serial_only = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="launches its own processes")

#: a DEM-only scene with contacts (and their history) all the time
PILE = {
    "gravity": [0.0, 0.0, -9.81],
    "domain": {"builder": "box", "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.05],
               "h": 0.01},
    "materials": {"glass": {"young": 5e6, "poisson": 0.45, "restitution": 0.5,
                            "friction": 0.5}},
    "particles": [{"radius": 1.5e-3, "density": 2500.0, "generate": "random", "count": 60,
                   "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.04], "seed": 3}],
    "numerics": {"t_end": 0.06},
    "output": {"particles_every": 0.01, "checkpoint_every": 0.03},
}

#: particles poured into a small box over time (DEM only)
POUR = {
    "gravity": [0.0, 0.0, -9.81],
    "domain": {"builder": "box", "lower": [0.0, 0.0, 0.0], "upper": [0.02, 0.02, 0.06],
               "h": 0.01},
    "materials": {"glass": {"young": 5e6, "poisson": 0.45, "restitution": 0.5,
                            "friction": 0.5}},
    "particles": [{"radius": 1.5e-3, "density": 2500.0, "generate": "poured", "count": 30,
                   "rate": 400.0, "lower": [0.0, 0.0, 0.045], "upper": [0.02, 0.02, 0.06],
                   "seed": 1, "velocity": [0.0, 0.0, -0.2]}],
    "numerics": {"t_end": 0.12},
    "output": {"particles_every": 0.01, "checkpoint_every": 0.06},
}


def tracks(folder) -> np.ndarray:
    return np.loadtxt(Path(folder) / "tracks.csv", delimiter=",", skiprows=1, ndmin=2)


def test_every_demo_has_a_scene_and_every_scene_plans(shared_tmp):
    # the convergence study runs many scenes' worth of meshes; scene_api loads a scene
    demos = {p.stem for p in SCENES.parent.glob("*.py")} - {"stokes_drag_convergence",
                                                              "scene_api"}
    scenes = {p.stem for p in SCENES.glob("*.toml")}
    assert demos <= scenes, f"demos without a scene: {demos - scenes}"
    for path in sorted(SCENES.glob("*.toml")):
        scene = Scene.from_toml(path)
        plan = Simulation(scene, out=shared_tmp / path.stem).plan()
        assert plan.steps.dt > 0 and plan.steps.steps > 0
        assert not (shared_tmp / path.stem).exists()  # planning writes nothing
        if scene.has_fluid:  # the size estimated before meshing is the mesh's (0.94-1.27)
            cells, dim = estimate_cells(scene)
            assert dim == plan.dim and 0.8 < cells / plan.cells < 1.5, (path.name, cells)


def test_only_the_needed_parts_are_built(shared_tmp):
    dem_only = Simulation(Scene.from_dict(PILE), out=shared_tmp / "a", quiet=True)
    dem_only.build()
    assert dem_only.solver is None and dem_only.domain is None and dem_only.dem is not None
    fluid = Scene.from_toml(SCENES / "lid_driven_cavity.toml")
    fluid_only = Simulation(fluid, out=shared_tmp / "b", quiet=True)
    fluid_only.build()
    assert fluid_only.dem is None and fluid_only.forcing is None
    assert "not built" in dict(fluid_only.plan().models)["DEM"]
    fixed = Simulation(Scene.from_toml(SCENES / "stokes_drag_2d.toml"), out=shared_tmp / "c")
    fixed.build()
    assert fixed.dem is None and fixed.forcing is not None


def test_check_says_in_which_order_the_dem_runs_the_particles(shared_tmp):
    def order(**changes):
        doc = {**PILE, "numerics": {**PILE["numerics"], **changes.pop("numerics", {})}}
        if changes:
            doc["particles"] = [{**PILE["particles"][0], **changes}]
        models = Simulation(Scene.from_dict(doc), out=shared_tmp / "o", quiet=True).plan()
        return dict(models.models)["DEM order"]

    assert "scene's order (sorted in space from 2000 particles)" in order()
    assert "never sorted" in order(numerics={"dem_sort_interval": 0})
    assert "sorted in space every 500 steps" in order(
        numerics={"dem_sort_interval": 500}, count=2500, radius=4e-4)


def test_fixed_particle_feels_the_exact_stokes_drag(shared_tmp):
    """The stokes_drag_2d scene: drag of the translating cylinder in its fixed annulus
    against the exact value (reference README §3)."""
    from fdcoupling.verify.stokes_drag import exact_2d

    sim = Simulation(Scene.from_toml(SCENES / "stokes_drag_2d.toml"), out=shared_tmp / "s",
                     quiet=True)
    sim.run()
    if MPI.COMM_WORLD.rank == 0:
        fx = tracks(shared_tmp / "s")[-1, 11]
        assert fx == pytest.approx(exact_2d(0.01, 0.0)[0], rel=0.03)


@pytest.mark.mpi
@pytest.mark.parametrize("doc", [BOUNCING_DISK, PILE, POUR, FOLLOWED_DISK, FOLLOWED_DISK_GMSH,
                                 scene(numerics__coupling_iterations=6)],
                         ids=["coupled", "dem", "poured", "adaptive", "adaptive-gmsh",
                              "strongly-coupled"])
def test_restart_gives_the_uninterrupted_trajectory(doc, shared_tmp):
    """Interrupted at t_end / 2 and restarted = uninterrupted, to 1e-12 (also on 2 ranks;
    dynamic refinement: the restart re-makes the mesh of the checkpoint)."""
    t_end = doc["numerics"]["t_end"]
    whole, first = shared_tmp / "whole", shared_tmp / "part"
    Simulation(Scene.from_dict(doc), out=whole, quiet=True).run()
    half = scene(doc, numerics__t_end=t_end / 2)
    Simulation(Scene.from_dict(half), out=first, quiet=True).run()
    summary = Simulation(Scene.from_dict(doc), out=first, restart=first, quiet=True).run()
    assert summary["status"] == "completed"
    assert summary["restarted_from_t"] == pytest.approx(t_end / 2, rel=0.01)
    if MPI.COMM_WORLD.rank == 0:
        a, b = tracks(whole), tracks(first)
        assert a.shape == b.shape  # no row lost or written twice
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-15)
        pvd = (first / "particles.pvd").read_text()
        assert pvd.count("<DataSet") == (whole / "particles.pvd").read_text().count("<DataSet")


@pytest.mark.mpi
@NEEDS_LAMMPS
@pytest.mark.parametrize("gather", [True, False], ids=["gathered", "kept"])
def test_a_poured_scene_on_lammps_restarts_where_it_stopped(gather, shared_tmp):
    """Particles poured into a pile, with contacts, half of them before the checkpoint:
    LAMMPS' restart file carries the atoms and the contact and wall histories, the
    checkpoint the forces of the last step (LAMMPS took them with half-step velocities) and
    the poured particles' registry; LAMMPS rebuilds its neighbour lists on reading it, and
    the run that wrote the checkpoint (here at t_end / 2 in both) goes on from the file as
    the restart does: the same to the bit. Before the engine named the pair style again
    after reading the file, 12 of 212 re-reads stopped here (LAMMPS left the pair's global
    cut-off unset: "box size << cutoff"), and on two ranks it hung. The same with the
    particles kept on their ranks (gathered to be written and poured)."""
    doc = scene(POUR, numerics__dem_engine="lammps", numerics__dem_gather=gather)
    t_end = doc["numerics"]["t_end"]
    whole, first = shared_tmp / "whole", shared_tmp / "part"
    Simulation(Scene.from_dict(doc), out=whole, quiet=True).run()
    Simulation(Scene.from_dict(scene(doc, numerics__t_end=t_end / 2)), out=first,
               quiet=True).run()
    summary = Simulation(Scene.from_dict(doc), out=first, restart=first, quiet=True).run()
    assert summary["status"] == "completed"
    if MPI.COMM_WORLD.rank == 0:
        a, b = tracks(whole), tracks(first)
        assert a.shape == b.shape
        np.testing.assert_array_equal(b, a)
        assert np.abs(a[:, 5:8]).max() > 0.1  # a pile in motion, not at rest


@pytest.mark.parametrize("doc", [FOLLOWED_DISK, FOLLOWED_DISK_GMSH], ids=["bisect", "gmsh"])
def test_dynamic_refinement_follows_the_disk_and_matches_the_static_mesh(doc, shared_tmp):
    """domain.adapt: the mesh is re-made as the disk falls (fields in one file per mesh),
    the disk stays resolved, and its fall matches the run on the static path-refined mesh
    of the same size (h 0.1) to a few per cent of the distance fallen."""
    static, followed = shared_tmp / "static", shared_tmp / "followed"
    Simulation(Scene.from_dict(BOUNCING_DISK), out=static, quiet=True).run()
    sim = Simulation(Scene.from_dict(doc), out=followed, quiet=True)
    summary = sim.run()
    assert summary["status"] == "completed"
    assert summary["adapt"]["remeshes"] >= 2
    assert 0 < summary["time_shares"]["remesh"] < 1
    line = next(line for line in sim.plan().lines() if "dynamic refinement" in line)
    # what the bisection made of the d/4.5 asked for, measured inside the disk: halvings
    # end within a factor sqrt(2) of it (gmsh's triangles: closer)
    per_d = float(line.split("d / mean edge ")[1].rstrip(")"))
    assert 4.5 / np.sqrt(2) <= per_d <= 4.5 * np.sqrt(2)
    assert ("meshed anew by gmsh" in line) == (doc is FOLLOWED_DISK_GMSH)
    if MPI.COMM_WORLD.rank == 0:
        k = summary["adapt"]["remeshes"]
        assert (followed / "velocity.bp").is_dir()
        assert (followed / f"velocity.mesh{k}.bp").is_dir()
        a, b = tracks(static), tracks(followed)
        fallen = a[0, 3] - a[:, 3].min()
        assert fallen > 0.1
        assert np.abs(b[:, 3] - a[:, 3]).max() < 0.05 * fallen


def test_restart_refuses_another_scene(shared_tmp):
    from fdcoupling.errors import InputError

    Simulation(Scene.from_dict(scene(PILE, numerics__t_end=0.01)), out=shared_tmp / "r",
               quiet=True).run()
    other = scene(PILE, numerics__t_end=0.02)
    other["particles"][0]["density"] = 2000.0
    with pytest.raises(InputError, match="another version of the scene"):
        Simulation(Scene.from_dict(other), out=shared_tmp / "r", restart=shared_tmp / "r",
                   quiet=True).run()


@pytest.mark.mpi
@pytest.mark.parametrize("damage", ["truncated state", "empty metadata", "garbled fluid"])
def test_a_damaged_checkpoint_is_bad_input_on_every_rank(damage, shared_tmp):
    from fdcoupling.errors import InputError

    doc = scene(numerics__t_end=0.04)
    doc["output"] = {"checkpoint_every": 0.02, "fields_every": 0.0, "plots": False}
    out = shared_tmp / "damaged"
    Simulation(Scene.from_dict(doc), out=out, quiet=True).run()
    folder = out / "checkpoint"
    if MPI.COMM_WORLD.rank == 0:
        if damage == "truncated state":
            data = (folder / "state.npz").read_bytes()
            (folder / "state.npz").write_bytes(data[: len(data) // 2])
        elif damage == "empty metadata":
            (folder / "checkpoint.json").write_text("")
        else:  # one rank's fluid file only: no rank may wait for the others
            (folder / f"fluid_rank{MPI.COMM_WORLD.size - 1}.npz").write_bytes(b"not a zip")
    MPI.COMM_WORLD.barrier()
    longer = scene(doc, numerics__t_end=0.08)
    with pytest.raises(InputError, match=r"checkpoint .* is unreadable"):
        Simulation(Scene.from_dict(longer), out=out, restart=out, quiet=True).run()


def test_a_run_stopped_while_replacing_its_checkpoint_restarts_from_the_previous(
        shared_tmp, capsys):
    # the checkpoint is replaced by renames (old aside, new in, old removed): stopped
    # between them, the folder holds checkpoint.old and a half-written checkpoint.tmp
    doc = scene(numerics__t_end=0.04)
    doc["output"] = {"checkpoint_every": 0.02, "fields_every": 0.0, "plots": False}
    whole, cut = shared_tmp / "replaced_whole", shared_tmp / "replaced_cut"
    longer = scene(doc, numerics__t_end=0.06)
    Simulation(Scene.from_dict(longer), out=whole, quiet=True).run()
    Simulation(Scene.from_dict(doc), out=cut, quiet=True).run()
    assert sorted(p.name for p in cut.iterdir() if p.name.startswith("checkpoint")) == [
        "checkpoint"]  # no .old or .tmp left by a completed write
    MPI.COMM_WORLD.barrier()  # every rank has looked before the folder is changed
    if MPI.COMM_WORLD.rank == 0:  # the folder is shared: one rank changes it
        (cut / "checkpoint").rename(cut / "checkpoint.old")
        (cut / "checkpoint.tmp").mkdir()
        (cut / "checkpoint.tmp" / "state.npz").write_bytes(b"half")
    MPI.COMM_WORLD.barrier()
    Simulation(Scene.from_dict(longer), out=cut, restart=cut, quiet=True).run()
    assert "using the previous one" in capsys.readouterr().out
    ends = [np.loadtxt(folder / "tracks.csv", delimiter=",", skiprows=1)[-1]
            for folder in (whole, cut)]
    assert np.allclose(ends[0], ends[1], rtol=1e-6, atol=1e-9)


def _write_toml(doc: dict, path: Path) -> Path:
    """A scene dict as TOML (enough of TOML for the test scenes)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in doc.items() if not isinstance(v, (dict, list))
             or (isinstance(v, list) and not isinstance(v[0], dict))]
    for k, v in doc.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines += [f"[[{k}]]"] + [f"{a} = {value(b)}" for a, b in item.items()]
        elif isinstance(v, dict):
            flat = {a: b for a, b in v.items() if not (isinstance(b, dict) and k == "materials")}
            if flat:
                lines += [f"[{k}]"] + [f"{a} = {value(b)}" for a, b in flat.items()]
            for a, b in v.items():
                if isinstance(b, dict) and k == "materials":
                    lines += [f"[{k}.{a}]"] + [f"{c} = {value(d)}" for c, d in b.items()]
    path.write_text("\n".join(lines) + "\n")
    assert tomllib.loads(path.read_text()) == doc
    return path


@serial_only
def test_sigint_checkpoints_and_the_restart_continues_the_same_run(tmp_path):
    exe = Path(sys.executable).with_name("fdcoupling")
    doc = scene(PILE, numerics__t_end=0.3)
    path = _write_toml(doc, tmp_path / "pile.toml")
    whole = tmp_path / "whole"
    done = subprocess.run([exe, "run", path, "--out", whole, "--quiet"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    out = tmp_path / "cut"
    proc = subprocess.Popen([exe, "run", path, "--out", out], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline:  # interrupt once it has written a few outputs
        csv = out / "tracks.csv"
        if csv.is_file() and len(csv.read_text().splitlines()) > 180:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 128 + signal.SIGINT, stderr[-2000:]
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["t"] < 0.3
    assert f"--out {out} --restart {out}" in stdout  # followed literally, it goes on here
    resumed = subprocess.run([exe, "run", path, "--out", out, "--restart", out, "--quiet"],
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    np.testing.assert_allclose(tracks(out), tracks(whole), rtol=1e-12, atol=1e-15)


@serial_only
def test_a_dem_only_run_answers_sigterm_within_a_fraction_of_a_second_and_ignores_a_second(
        tmp_path):
    # one output interval for the whole run: the signal must not wait for the next output
    exe = Path(sys.executable).with_name("fdcoupling")
    doc = scene(PILE, numerics__t_end=50.0)
    doc["output"] = {"particles_every": 50.0, "checkpoint_every": 0.0, "plots": False}
    path = _write_toml(doc, tmp_path / "long.toml")
    out = tmp_path / "long"
    proc = subprocess.Popen([exe, "run", path, "--out", out, "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (out / "tracks.csv").is_file() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # well into the DEM steps
    sent = time.time()
    proc.send_signal(signal.SIGTERM)
    time.sleep(0.05)  # and an impatient Ctrl-C, while it writes its checkpoint and summary
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    latency = time.time() - sent
    assert proc.returncode == 128 + signal.SIGTERM, stderr[-2000:]
    assert "Traceback" not in stderr
    assert latency < 3.0, f"answered after {latency:.1f} s"
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert (out / "checkpoint" / "checkpoint.json").is_file()


@pytest.mark.mpi
@pytest.mark.parametrize("forcing", ["penalty", "direct"])
def test_a_strongly_coupled_scene_says_so_and_counts_its_passes(forcing, shared_tmp,
                                                               monkeypatch):
    """numerics.coupling_iterations > 1: check names the strong coupling, the summary gives
    the passes per step, and the disk falls as in the partitioned run (the same fall,
    within the partitioned step's lag of a few per cent), with either forcing. Both report
    the lag of each step's first pass, the partitioned step itself; only the partitioned
    run advises strong coupling where its median lag is above LAG_ADVICE (lowered here)."""
    from fdcoupling.scene import output

    monkeypatch.setattr(output, "LAG_ADVICE", 0.0)
    runs, lags = {}, {}
    for iterations in (1, 6):
        doc = scene(numerics__t_end=0.1, numerics__coupling_iterations=iterations,
                    numerics__forcing=forcing)
        doc["output"] = {"fields_every": 0.0, "checkpoint_every": 0.0}
        out = shared_tmp / f"strong_{forcing}{iterations}"
        sim = Simulation(Scene.from_dict(doc), out=out, quiet=True)
        named = "strongly coupled (up to 6 passes per step" in "\n".join(sim.plan().lines())
        assert named == (iterations > 1)
        runs[iterations] = (sim.run(), tracks(out))
        lags[iterations] = sim.coupled.lags
    summary, rows = runs[6]
    assert "strong_coupling" not in runs[1][0]
    # the strongly coupled step's first pass is the partitioned step
    assert lags[6][0] == lags[1][0] and len(lags[6]) == len(lags[1]) == summary["steps"]
    partitioned = runs[1][0]["coupling_lag"]
    assert partitioned["steps"] == summary["steps"] and "advice" in partitioned
    assert 0 < partitioned["median"] <= partitioned["largest"] == max(lags[1])
    assert "advice" not in summary["coupling_lag"]
    assert summary["strong_coupling"]["unconverged_steps"] == 0
    assert summary["strong_coupling"]["largest_unconverged_residual"] == 0.0
    assert 1.5 <= summary["strong_coupling"]["passes_per_step"] <= 6
    vy, vy_partitioned = rows[-1, 6], runs[1][1][-1, 6]
    assert vy < 0 and np.isclose(vy, vy_partitioned, rtol=0.05)


def test_a_lagging_partitioned_run_ends_with_the_advice(tmp_path, capsys, monkeypatch):
    """The command line prints the summary's advice when the median lag is above
    LAG_ADVICE (lowered to zero here, raised out of reach for the second run)."""
    from fdcoupling.cli import main
    from fdcoupling.scene import output

    doc = scene(numerics__t_end=0.05)
    doc["output"] = {"fields_every": 0.0, "checkpoint_every": 0.0}
    path = _write_toml(doc, tmp_path / "disk.toml")
    printed = {}
    for threshold in (0.0, float("inf")):
        monkeypatch.setattr(output, "LAG_ADVICE", threshold)
        assert main(["run", str(path), "--out", str(tmp_path / f"out{threshold}")]) == 0
        printed[threshold] = capsys.readouterr().out
    assert "advice: the particles moved with loads off the fluid's" in printed[0.0]
    assert "numerics.coupling_iterations = 10" in printed[0.0]
    assert "advice:" not in printed[float("inf")]


@serial_only
def test_two_ranks_give_the_serial_trajectory(tmp_path):
    """Coupled scene under mpiexec -n 2 against the serial run: 1e-8 relative.

    The partition changes the rounding of every sum, and an iterative solve stops anywhere
    within its tolerance, so the two runs agree to about the solver tolerance amplified by
    the penalty (the force is kappa (u - U) with u - U ~ 1/kappa): with the default
    rtol 1e-8 they differ by ~1e-5; with solver_rtol 1e-12 (as here) by much less.
    """
    exe = Path(sys.executable).with_name("fdcoupling")
    doc = scene(numerics__t_end=0.2, numerics__solver_rtol=1e-12)
    path = _write_toml(doc, tmp_path / "disk.toml")
    results = []
    for n in (1, 2):
        launch = [str(Path(sys.executable).with_name("mpiexec")), "-n", "2"] if n == 2 else []
        run = subprocess.run([*launch, exe, "run", path, "--out", tmp_path / f"n{n}",
                              "--quiet"], capture_output=True, text=True, timeout=600,
                             env={**os.environ, "OMP_NUM_THREADS": "1"})
        assert run.returncode == 0, run.stderr[-2000:]
        results.append(tracks(tmp_path / f"n{n}"))
        assert json.loads((tmp_path / f"n{n}" / "summary.json").read_text())["ranks"] == n
    scale = np.abs(results[0]).max(axis=0)  # per column: x, v, omega, F
    worst = (np.abs(results[1] - results[0]) / (scale + 1e-300)).max(axis=0)
    print("largest difference per column:", dict(zip(
        ("t", "id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "Fx", "Fy", "Fz"),
        worst.round(16).tolist(), strict=True)))
    worst = worst.max()
    assert worst < 1e-8, f"largest difference {worst:.2e} of the column's scale"


@pytest.mark.mpi
@pytest.mark.parametrize("path", sorted(SCENES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_demo_scene_runs_a_few_steps(path, shared_tmp):
    """Each scene of demos/scenes/ runs two steps on 2 ranks (the MPI session). On one
    rank every scene is planned (test_every_demo_has_a_scene_and_every_scene_plans), the
    demo scripts run the same cases built inline (test_demos.py), and the runner's serial
    path is what the other scene tests run; running them here too cost 45 s."""
    if MPI.COMM_WORLD.size < 2:
        pytest.skip("needs 2 ranks")
    doc = tomllib.loads(path.read_text())
    sim = Simulation(Scene.from_dict(doc, str(path), path.parent), out=shared_tmp / "x",
                     quiet=True)
    dt = sim.plan().steps.dt
    doc["numerics"]["t_end"] = 2 * dt
    doc.setdefault("output", {})["checkpoint_every"] = 0.0
    summary = Simulation(Scene.from_dict(doc, str(path), path.parent), out=shared_tmp / "y",
                         quiet=True).run()
    assert summary["status"] == "completed" and summary["ranks"] == MPI.COMM_WORLD.size
    assert (shared_tmp / "y" / "summary.json").is_file()


def test_pouring_inserts_particles_at_the_rate_without_overlap(shared_tmp):
    summary = Simulation(Scene.from_dict(POUR), out=shared_tmp / "pour", quiet=True).run()
    rate, count = POUR["particles"][0]["rate"], POUR["particles"][0]["count"]
    expected = min(count, int(rate * summary["t"]) + 1)
    assert expected - 3 <= summary["particles"] <= expected  # a particle that does not fit waits
    if MPI.COMM_WORLD.rank == 0:
        rows = tracks(shared_tmp / "pour")
        last = rows[rows[:, 0] == rows[-1, 0]]
        x = last[:, 2:5]
        dist = np.linalg.norm(x[:, None] - x[None, :], axis=2) + np.eye(len(x))
        # contacts, no interpenetration (impacts of this soft material overlap by ~5 %)
        assert dist.min() > 2 * 1.5e-3 * 0.9
        assert x[:, 2].min() > 1.5e-3 * 0.9  # nothing through the floor


@pytest.mark.mpi
def test_the_peak_memory_is_the_largest_rank_s_in_mb():
    """peak_memory_mb (summaries, benches, the 3D demo): in MB, where Linux reports kB, of
    the order of what this rank holds now (the kernel updates the peak lazily), and the
    same number on every rank."""
    with open("/proc/self/status") as status:
        now_mb = next(int(line.split()[1]) for line in status if line.startswith("VmRSS")) / 1024
    peak = peak_memory_mb(MPI.COMM_WORLD)
    everywhere = MPI.COMM_WORLD.allgather(peak)
    assert 0.5 * now_mb <= peak < 100 * now_mb  # kB would be 1024 times it, bytes 1/1024
    assert everywhere == [peak] * MPI.COMM_WORLD.size
