# SPDX-License-Identifier: MIT
"""``fdcoupling bench goldschmidt`` (quick): the tutorial's beads, the metrics it promises,
and a bed that settles toward being carried by the air."""

import numpy as np
import pytest
from conftest import run_cli
from mpi4py import MPI

from fdcoupling.verify.goldschmidt import tutorial_positions


def test_the_beads_are_the_tutorials():
    # DPMFoam's constant/kinematicCloudPositions (v1912): 24 750 centres on a 3 mm lattice,
    # x from -6 to 6 mm, y from -73.5 to 73.5 mm, z from 1.5 to 295.5 mm
    x = tutorial_positions()
    assert x.shape == (24750, 3)
    for k, (low, high, count) in enumerate([(-6e-3, 6e-3, 5), (-73.5e-3, 73.5e-3, 50),
                                            (1.5e-3, 295.5e-3, 99)]):
        values = np.unique(np.round(x[:, k], 9))
        assert len(values) == count and values[0] == pytest.approx(low)
        assert values[-1] == pytest.approx(high)


@pytest.mark.slow
def test_the_quick_bed_is_measured(capsys, shared_tmp):
    code, record, _ = run_cli(["bench", "goldschmidt", "--json", "--out", str(shared_tmp)],
                              capsys)
    assert code == 0
    if MPI.COMM_WORLD.rank != 0:
        return
    m = record["metrics"]
    for name in ("core_s_per_simulated_s", "particle_steps_per_s", "share_dem", "share_fluid",
                 "share_forcing"):
        assert m[name]["value"] > 0, name
    assert m["pressure_drop"]["reference"] == pytest.approx(450.3, rel=1e-3)  # 1 000 beads
    # the loose lattice (eps 0.7) is not carried at first: it falls and packs, and the
    # pressure drop rises toward the weight
    t, dp, mean_z, _ = np.loadtxt(shared_tmp / "goldschmidt.csv", delimiter=",",
                                  skiprows=1).T
    early, late = (t > 0.01) & (t < 0.02), t > 0.09
    assert dp[late].mean() > 1.3 * dp[early].mean()
    assert mean_z[late].mean() < mean_z[early].mean()


def test_a_packed_start_settles_the_beads_into_contact(capsys, tmp_path):
    code, record, _ = run_cli(["bench", "goldschmidt", "--start", "packed", "--duration",
                               "0.002", "--json", "--out", str(tmp_path)], capsys)
    assert code == 0
    if MPI.COMM_WORLD.rank != 0:
        return
    assert record["notes"]["start"] == "packed"
    x = np.loadtxt(tmp_path / "goldschmidt_start.csv", delimiter=",", skiprows=1)
    lattice = tutorial_positions((5, 10, 20))
    assert x.shape == lattice.shape
    # denser than the lattice's columns stacked (2.5 mm apart where the lattice has 3 mm)
    assert x[:, 2].mean() < 0.75 * 2.5 / 3 * lattice[:, 2].mean()
    # the median bead touches three others at least (walls not counted; a random
    # packing: about six)
    gaps = np.linalg.norm(x[:, None] - x[None], axis=-1) + np.eye(len(x))
    touching = np.count_nonzero(gaps < 2.5e-3 * (1 + 1e-3), axis=1)
    assert np.median(touching) >= 3


def test_an_unknown_start_is_refused(capsys):
    code, _, err = run_cli(["bench", "goldschmidt", "--start", "nope"], capsys)
    assert code != 0 and "lattice" in err and "packed" in err
