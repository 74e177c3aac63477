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
    code = main([command, str(path), "--out", str(out)]
                if path.stem != "output_not_writable" else [command, str(path)])
    err = capsys.readouterr().err
    if MPI.COMM_WORLD.rank == 0:
        assert code == 2, err
        assert "Traceback" not in err
        assert err.startswith("fdcoupling: error: ")
        assert path.name in err, f"the message does not name the file: {err}"
        assert expected(path) in err, err
    assert not (out / "summary.json").exists()
    assert not out.exists() or not any(out.iterdir())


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
