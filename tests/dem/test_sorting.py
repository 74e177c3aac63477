# SPDX-License-Identifier: MIT
"""The DEM runs on its particles sorted in space, and nobody outside sees the order."""

import numpy as np
import pytest

import fdcoupling.dem.system as system
from fdcoupling.dem import DEM, Material, Models, Particles, box_walls
from fdcoupling.dem.packing import random_in_box

LOWER, UPPER = (-0.02, -0.02, 0.0), (0.02, 0.02, 0.04)


@pytest.fixture(autouse=True)
def sort_small_systems(monkeypatch):
    monkeypatch.setattr(system, "SORT_MIN_PARTICLES", 0)


def shuffled_bed(sort_interval: int) -> DEM:
    """600 spheres in random order in memory (their neighbours far apart), flung about in
    a box: walls, friction and rolling, so the tangential springs matter."""
    rng = np.random.default_rng(4)
    x = rng.permutation(random_in_box(600, 1.5e-3, LOWER, UPPER, seed=3))
    particles = Particles.create(x, 1.5e-3, 2500.0, velocities=rng.normal(0.0, 0.3, x.shape))
    return DEM(particles, [Material(5e6, 0.3, 0.5, 0.5, rolling_friction=0.1)],
               walls=box_walls(LOWER, UPPER), models=Models(rolling=True), dt=2e-5,
               skin=3e-4, threads=1, sort_interval=sort_interval)


def test_a_sorted_run_gives_the_callers_rows_the_unsorted_trajectory():
    """Each row keeps its particle (ids, the held external force and torque), and the
    motion is the unsorted run's to round-off (another summation order), through several
    sorts with sticking and sliding contacts."""
    rng = np.random.default_rng(5)
    force = rng.normal(0.0, 1e-4, (600, 3))
    torque = rng.normal(0.0, 1e-9, (600, 3))
    runs = {}
    for interval in (0, 25):
        dem = shuffled_bed(interval)
        ids = dem.particles.ids.copy()
        for _ in range(8):
            dem.advance(20 * dem.dt, force, torque)
        assert np.array_equal(dem.particles.ids, ids)
        runs[interval] = dem
    plain, sorted_ = runs[0], runs[25]
    assert len(plain._order) == 0 and plain.contacts > 30
    assert sorted_.step_count == 160 and sorted_._sorted_at == 150
    assert not np.array_equal(sorted_._order, np.arange(600))  # it did run in another order
    for name in ("x", "v", "omega"):
        np.testing.assert_allclose(getattr(sorted_.particles, name),
                                   getattr(plain.particles, name), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sorted_.wall_force, plain.wall_force, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(sorted_.external_force, force)
    # the springs given back in the caller's rows: the same pairs with the same springs
    springs = [dict(zip(zip(*(ids.tolist() for ids in dem.pairs), strict=True),
                        dem.pair_history.tolist(), strict=True)) for dem in (plain, sorted_)]
    common = springs[0].keys() & springs[1].keys()
    sticking = [k for k in common if np.linalg.norm(springs[0][k]) > 0]
    assert len(sticking) > 20, len(sticking)
    np.testing.assert_allclose([springs[1][k] for k in sticking],
                               [springs[0][k] for k in sticking], rtol=1e-7, atol=1e-15)


def test_sorted_runs_continue_bit_for_bit_across_runs_and_restarts():
    """The order is kept between runs and in the checkpoint: one run of 300 steps, three of
    100, and a restart after 100 give the same bits."""
    one = shuffled_bed(40)
    one.run(300)
    pieces = shuffled_bed(40)
    for _ in range(3):
        pieces.run(100)
    first = shuffled_bed(40)
    first.run(100)
    restarted = shuffled_bed(40)
    restarted.load_state_dict(first.state_dict())
    restarted.run(200)
    for dem in (pieces, restarted):
        for name in ("x", "v", "omega"):
            np.testing.assert_array_equal(getattr(dem.particles, name),
                                          getattr(one.particles, name))
        np.testing.assert_array_equal(dem.wall_force, one.wall_force)
        np.testing.assert_array_equal(dem._order, one._order)


def test_a_checkpoint_from_before_sorting_loads_and_sorts_afresh():
    old = shuffled_bed(40)
    old.run(50)
    state = {k: v for k, v in old.state_dict().items() if k not in ("dem._order",
                                                                     "dem._sorted_at")}
    new = shuffled_bed(40)
    new.load_state_dict(state)
    new.run(10)
    assert new._sorted_at == 50 and len(new._order) == 600
