# SPDX-License-Identifier: MIT
"""The corpus of broken scenes (tests/scene/bad/): each one is refused with exit code 2, a
message naming the file, the key and what is allowed, no traceback, and no output folder
left behind that looks like a finished run."""

from pathlib import Path

import pytest
from mpi4py import MPI

from fdcoupling.cli import main

BAD = sorted((Path(__file__).parent / "bad").glob("*.toml"))


def expected(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} needs an '# expect: ' first line"
    return first.removeprefix("# expect: ")


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
@pytest.mark.parametrize("command", ["check", "run"])
def test_broken_scene_is_refused_with_a_message(path, command, tmp_path, capsys):
    out = tmp_path / "out"
    own_folder = "\nfolder = " in path.read_text()  # the scene's output folder is what is wrong
    code = main([command, str(path)] if own_folder else [command, str(path), "--out", str(out)])
    err = capsys.readouterr().err
    if MPI.COMM_WORLD.rank == 0:
        assert code == 2, err
        assert "Traceback" not in err
        assert err.startswith("fdcoupling: error: ")
        assert path.name in err, f"the message does not name the file: {err}"
        assert expected(path) in err, err
    assert not (out / "summary.json").exists()
    assert not out.exists() or not any(out.iterdir())


#: one scene of each class, refused on every rank under mpiexec -n 2 (none may hang)
ON_EVERY_RANK = ["syntax_unclosed_bracket", "misspelled_key", "positions_flat", "gravity_nan",
                 "particle_in_the_floor", "unknown_boundary_name", "huge_mesh_3d",
                 "huge_memory", "too_many_dem_steps", "mesh_file_garbled",
                 "reference_column_missing", "output_folder_is_a_file",
                 "under_resolved_particle", "unresolved_particle_too_large"]


@pytest.mark.mpi
@pytest.mark.parametrize("name", ON_EVERY_RANK)
def test_a_broken_scene_is_refused_on_every_rank(name, shared_tmp, capsys):
    path = Path(__file__).parent / "bad" / f"{name}.toml"
    own_folder = "\nfolder = " in path.read_text()
    code = main(["check", str(path)] if own_folder else
                ["check", str(path), "--out", str(shared_tmp / "out")])
    assert code == 2  # on every rank: each raised the same refusal, none waits for another
    assert MPI.COMM_WORLD.rank != 0 or expected(path) in capsys.readouterr().err


def test_mesh_file_without_the_named_boundary(tmp_path, capsys):
    """A .msh whose physical groups lack a tag the scene names: the message lists them."""
    import gmsh

    msh = tmp_path / "square.msh"
    if MPI.COMM_WORLD.rank == 0:
        gmsh.initialize(["", "-v", "0"])
        gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)
        gmsh.model.occ.synchronize()
        gmsh.model.addPhysicalGroup(1, [1, 2, 3, 4], 1, name="walls")
        gmsh.model.addPhysicalGroup(2, [1], 2, name="fluid")
        gmsh.model.mesh.generate(2)
        gmsh.write(str(msh))
        gmsh.finalize()
    msh = Path(MPI.COMM_WORLD.bcast(str(msh)))
    scene = tmp_path / "scene.toml"
    scene.write_text(f'[domain]\nbuilder = "file"\nfile = "{msh.name}"\n'
                     '[fluid]\ndensity = 1.0\nviscosity = 1.0\n'
                     '[boundary.inlet]\ntype = "velocity"\nvalue = [1.0, 0.0]\n'
                     '[numerics]\nt_end = 1.0\n')
    code = main(["check", str(scene), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    if MPI.COMM_WORLD.rank == 0:
        assert code == 2 and "Traceback" not in err
        assert "scene.toml" in err and "inlet" in err and "walls" in err, err


def test_a_raised_limit_lets_the_scene_through(tmp_path, capsys):
    """The size limits are the scene's to raise: 5e9 fluid steps pass `check` with
    limits.fluid_steps = 1e10 (and the limits are not part of the physics hash)."""
    from fdcoupling.scene import Scene

    text = (Path(__file__).parent / "bad" / "too_many_fluid_steps.toml").read_text()
    path = tmp_path / "long.toml"
    path.write_text(text + "[limits]\nfluid_steps = 1e10\n")
    assert main(["check", str(path), "--out", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    assert Scene.from_toml(path).physics_hash == Scene.from_dict(
        {k: v for k, v in Scene.from_toml(path).raw.items() if k != "limits"}).physics_hash


@pytest.mark.parametrize(("error", "code", "words"), [
    (OSError(28, "No space left on device"), 2, "the file system"),
    (MemoryError(), 1, "out of memory"),
    (RuntimeError("gmsh: Unknown entity"), 1, "internal error, RuntimeError"),
])
def test_a_library_error_past_the_checks_is_an_exit_code(error, code, words, monkeypatch,
                                                           capsys):
    from fdcoupling.scene import Scene

    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(Scene, "from_toml", fail)
    monkeypatch.delenv("FDCOUPLING_TRACEBACK", raising=False)
    assert main(["check", str(BAD[0])]) == code
    err = capsys.readouterr().err
    if MPI.COMM_WORLD.rank == 0:
        assert err.startswith("fdcoupling: error: check: ") and words in err, err
        assert "Traceback" not in err
