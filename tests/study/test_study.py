# SPDX-License-Identifier: MIT
"""The quick study and the quick stability map keep running; the advice uses the fit."""

from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from mpi4py import MPI

from fdcoupling.study import stability, tradeoff

SCENES = Path(__file__).parents[2] / "demos" / "scenes"


@pytest.mark.slow
@pytest.mark.parametrize("case", ["stokes-drag-2d", "stokes-drag-3d", "settling-disk-2d",
                                  "single-particle-unresolved"])
def test_quick_tradeoff_study(capsys, shared_tmp, case):
    code, record, _ = run_cli(["study", "tradeoff", "--quick", "--json", "--case", case,
                               "--out", str(shared_tmp)], capsys)
    assert code == 0
    if MPI.COMM_WORLD.rank == 0:
        rows = record["rows"]
        assert len(rows) == sum(r["case"] == case for r in tradeoff.matrix(quick=True)) > 0
        assert {r["case"] for r in rows} == {case}
        assert all(np.isfinite(r["error"]) and r["wall_s"] > 0 and r["dofs"] > 0 for r in rows)
        for name in ("tradeoff.csv", "tradeoff_error_vs_wall.png", "tradeoff_resolution.png"):
            assert (shared_tmp / name).is_file()
        if case == "stokes-drag-2d":
            # without the local refinement the same d/h costs more dofs
            eight = {r["refined"]: r for r in rows if r["d_over_h"] == 8
                     and r["elements"] == "P2/P1" and r["indicator"] == "sharp"
                     and r["penalty"] == 1e4}
            assert eight[False]["dofs"] > 1.5 * eight[True]["dofs"]
            # the finer 2D run is the more accurate (first order or better)
            two = {r["d_over_h"]: r["error"] for r in tradeoff.baseline(rows, case)}
            assert two[8] < two[6]
            assert record["fits"][case]["error_order"] > 0
        if case == "settling-disk-2d":
            # the DEM knob: sub-steps at 0.2 of the Rayleigh time, one in free flight
            disk = {r["dem_dt"]: r for r in rows}
            assert disk[0.0]["dem_substeps"] == 1.0
            assert disk[tradeoff.DEM_DT]["dem_substeps"] > 10
        if case == "single-particle-unresolved":
            # the sphere settles at its closure's terminal velocity (0.5 diameters per
            # cell, diffusion: within 2 % after 0.3 s), outside the resolved fits
            assert rows[0]["coarse_graining"] == "diffusion" and rows[0]["error"] < 0.02
            assert case not in record["fits"]


def test_pareto_front_keeps_only_undominated_runs():
    rows = [{"wall_s": 1.0, "error": 0.1}, {"wall_s": 2.0, "error": 0.2},
            {"wall_s": 3.0, "error": 0.01}, {"wall_s": 0.5, "error": 0.5}]
    front = tradeoff.pareto(rows)
    assert [r["wall_s"] for r in front] == [0.5, 1.0, 3.0]
    c, p = tradeoff.fit_power([2, 4, 8], [0.4, 0.1, 0.025])
    assert p == pytest.approx(-2.0) and c == pytest.approx(1.6)


def test_classifier_of_the_map():
    t = np.linspace(0, 1, 40)
    smooth = np.column_stack([t, t, t, t, -1.0 + 0.0 * t])
    assert stability.classify(smooth, -1.0, 0.1) == ("accurate", 0.0)
    assert stability.classify(smooth, -1.1, 0.1)[0] == "inaccurate"
    saw = smooth.copy()
    saw[::2, 4] = -0.5
    assert stability.classify(saw, -1.0, 0.1)[0] == "unstable"
    bad = smooth.copy()
    bad[-1, 4] = np.nan
    assert stability.classify(bad, -1.0, 0.1)[0] == "unstable"
    assert stability.classify(smooth, -1.0, 50.0)[0] == "stable"  # no reference at Re 50
    # landed on the floor: a vibration of 0.5 % of the fall speed is rest, not an instability
    landed = np.column_stack([t, t, t, t, np.where(t < 0.3, -t / 0.3,
                                                   0.005 * (-1.0) ** np.arange(40))])
    assert stability.classify(landed, None, 0.1)[0] == "stable"
    landed[20:, 4] *= 10.0
    assert stability.classify(landed, None, 0.1)[0] == "unstable"


#: the quick map's sweeps and the verdict each must keep (one test each, so that the
#: workers share them out)
QUICK_VERDICTS = {
    # a disk 2 cells wide is refused, with the resolution that would take it
    "resolution": ("refused", "cells per diameter"),
    # the light disk, stabilised by the default virtual mass, rises at Faxén's speed
    "density ratio": ("accurate", ""),
    # released 0.02 d from a wall (blew up before the wall cells lost their forcing and the
    # particle update took the drag semi-implicitly)
    "wall contact": ("stable", ""),
    # two disks 0.02 d apart at Ga = 50 (oscillated and blew up while the momentum of the
    # fluid inside a particle jumped as the pair rule switched cells on and off)
    "particle contact": ("stable", ""),
    # dt = tau: stable and accurate with the semi-implicit drag (blew up without it)
    "time step": ("accurate", ""),
    # unresolved: a sphere 2.5 cells wide is refused with the resolved mode advised; one
    # sinking through an upflow keeps its terminal slip at a coupling interval of 4 tau
    # (semi-implicit drag) and as a gas-like particle (density ratio 2000)
    "unresolved: d/h": ("refused", "resolved mode"),
    "unresolved: coupling interval": ("accurate", ""),
    "unresolved: gas-like": ("accurate", ""),
    # hybrid: beads of 0.4 times the resolved sphere's size are neither resolved nor
    # unresolved
    "hybrid: size ratio": ("refused", "(d = 0.0032) is neither resolved nor unresolved"),
}


def test_the_quick_map_is_the_tested_one_and_unknown_sweeps_are_refused(capsys):
    from fdcoupling.study import stability_hybrid, stability_unresolved

    cells = (stability.map_cells(True) + stability_unresolved.map_cells(True)
             + stability_hybrid.map_cells(True))
    assert sorted(c["sweep"] for c in cells) == sorted(QUICK_VERDICTS)
    code, _, err = run_cli(["study", "stability", "--quick", "--case", "colour"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "time step" in err)


@pytest.mark.slow
@pytest.mark.parametrize("sweep", list(QUICK_VERDICTS))
def test_quick_stability_map(capsys, shared_tmp, sweep):
    code, record, _ = run_cli(["study", "stability", "--quick", "--json", "--case", sweep,
                               "--out", str(shared_tmp)], capsys)
    assert code == 0
    if MPI.COMM_WORLD.rank == 0:
        (row,) = record["rows"]
        verdict, detail = QUICK_VERDICTS[sweep]
        assert row["sweep"] == sweep and row["verdict"] == verdict, row
        assert detail in row["detail"]
        assert (shared_tmp / "stability.csv").is_file()


def test_check_proposes_a_resolution_for_a_target_error(capsys, shared_tmp):
    from fdcoupling.cli import main

    scene = str(SCENES / "sedimenting_sphere.toml")
    code = main(["check", scene, "--out", str(shared_tmp / "x"), "--target-error", "2%"])
    out = capsys.readouterr().out
    assert code == 0
    if MPI.COMM_WORLD.rank == 0:
        assert "predicted drag error" in out
        assert "target 2.0%: needs d/h" in out  # the scene runs at d/h = 5
        # and at dt = tau / 2 the fitted time-step term (7 % on 2026-12-13) needs a smaller dt
        from fdcoupling.study.advice import load_fit

        slope = load_fit()["time-step"]["slope"]
        assert f"dt / tau = 0.5 -> about {0.5 * slope:.2%} more" in out
        assert "set numerics.dt <=" in out
    code, _, err = run_cli(["check", scene, "--target-error", "lots"], capsys)
    assert code == 2 and (MPI.COMM_WORLD.rank != 0 or "--target-error" in err)


@pytest.mark.parametrize(("method", "verdict"), [
    ("diffusion", "target 5.0%: met by the coupling"),
    ("centroid", "set coupling.coarse_graining = \"diffusion\""),
])
def test_check_advises_an_unresolved_scene_from_its_measured_error(method, verdict, shared_tmp):
    # 2 mm spheres in 4 mm cells (d/h = 0.5): diffusion was within 0.2 % of its closure's
    # terminal velocity there, the centroid method 40 % off
    from scene.scenes import UNRESOLVED_SETTLING

    from fdcoupling.scene import Scene, Simulation
    from fdcoupling.study.advice import advise

    doc = {**UNRESOLVED_SETTLING, "coupling": {"mode": "unresolved", "coarse_graining": method}}
    lines = advise(Simulation(Scene.from_dict(doc), out=shared_tmp / method, quiet=True), 0.05)
    text = "\n".join(lines)
    assert f"this scene: {method}, d/h = 0.5 -> about" in text
    assert verdict in text and "drag closure (di-felice)" in text
