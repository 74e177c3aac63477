# SPDX-License-Identifier: MIT
"""The DEM's threaded loops give the same trajectory, bit for bit, on any thread count."""

import numpy as np
import pytest

from fdcoupling.dem import DEM, Material, Models, Particles, box_walls
from fdcoupling.dem.neighbours import (
    COLOUR_GRAIN,
    FAR_SHARE,
    build_pairs,
    pair_block_rows,
    pair_blocks,
)
from fdcoupling.dem.packing import random_in_box
from fdcoupling.dem.threads import default_threads, max_threads
from fdcoupling.errors import InputError

LOWER, UPPER = (-0.02, -0.02, 0.0), (0.02, 0.02, 0.04)


def settle(threads: int, steps: int = 3000, kernels_of: int | None = None, n: int = 600,
           widen: float = 1.0) -> DEM:
    """The bed of ``n`` spheres (in the box widened ``widen`` times across) after ``steps``
    on ``threads`` threads, with the kernels a DEM of ``kernels_of`` threads compiles
    (serial for one, threaded above); in the order placed (space order, not re-sorted)."""
    lower, upper = np.array(LOWER) * (widen, widen, 1), np.array(UPPER) * (widen, widen, 1)
    x = random_in_box(n, 1.5e-3, lower, upper, seed=3)
    v = np.random.default_rng(4).normal(0.0, 0.3, x.shape)
    particles = Particles.create(x, 1.5e-3, 2500.0, velocities=v)
    dem = DEM(particles, [Material(5e6, 0.3, 0.5, 0.5, rolling_friction=0.1)],
              walls=box_walls(lower, upper), models=Models(rolling=True), dt=2e-5,
              skin=3e-4, threads=kernels_of or threads, sort_interval=0)
    dem.threads = threads
    dem.run(steps)
    return dem


@pytest.mark.skipif(max_threads() < 2, reason="numba may use one thread only here")
@pytest.mark.parametrize(("n", "widen", "steps"), [(600, 1.0, 3000), (6000, 2.5, 400)])
def test_the_threaded_kernels_give_the_same_trajectory_on_any_thread_count(n, widen, steps):
    """Few blocks of pairs (one per colour) and many (the colours' blocks on both
    threads at once)."""
    one, two = settle(1, steps, kernels_of=2, n=n, widen=widen), settle(2, steps, n=n,
                                                                        widen=widen)
    assert one.contacts > 200  # a bed with walls, friction and rolling, not a free fall
    for name in ("x", "v", "omega"):
        np.testing.assert_array_equal(getattr(one.particles, name),
                                      getattr(two.particles, name))
    np.testing.assert_array_equal(one.wall_force, two.wall_force)
    np.testing.assert_array_equal(one.pair_history, two.pair_history)
    assert one.stats.builds == two.stats.builds
    blocks, reach = len(two._pairs.block_start) - 1, two._pairs.reach[0]
    assert n < 1000 or blocks >= 4 * (reach + 1)  # several blocks run at once


@pytest.mark.skipif(max_threads() < 2, reason="numba may use one thread only here")
def test_serial_and_threaded_kernels_differ_by_round_off_only():
    serial, threaded = settle(1, 200), settle(2, 200)
    assert serial.contacts > 20
    np.testing.assert_allclose(serial.particles.x, threaded.particles.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(serial.particles.v, threaded.particles.v, rtol=1e-9,
                               atol=1e-12)


def test_thread_counts_out_of_range_are_refused(monkeypatch):
    p = Particles.create([[0.0, 0.0, 0.01]], 1e-3, 1000.0)
    for bad in (0, -1, max_threads() + 1, 1.5, True):
        with pytest.raises(InputError, match="threads must be an integer"):
            DEM(p, [Material(1e7)], threads=bad)
    monkeypatch.setenv("OMP_NUM_THREADS", str(max_threads()))
    assert default_threads() == max_threads()
    monkeypatch.setenv("OMP_NUM_THREADS", str(64 * max_threads()))
    assert default_threads() == max_threads()
    monkeypatch.delenv("OMP_NUM_THREADS")
    assert default_threads() == 1


def test_the_threads_run_on_openmp_or_workqueue_not_tbb():
    """numba prefers TBB wherever a TBB runtime is installed; the DEM's threaded kernels
    ran 10-20x slower there (docs/performance.md), so fdcoupling asks for OpenMP first."""
    import os
    import subprocess
    import sys

    code = ("import numba, fdcoupling.dem.threads as t\n"
            "with t.using_threads(1): pass\n"
            "print(numba.threading_layer())")
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env)
    assert out.stdout.strip() in ("omp", "workqueue")


@pytest.mark.parametrize("shuffled", [False, True])
def test_pair_blocks_hold_every_pair_once_and_blocks_a_reach_apart_share_no_particle(shuffled):
    """What lets the threaded pair loop run the blocks of a colour at once."""
    x = random_in_box(4000, 1e-3, (0, 0, 0), (0.1, 0.1, 0.01), seed=2)
    if shuffled:
        x = np.random.default_rng(1).permutation(x)
    pi, pj = build_pairs(x, np.full(len(x), 1e-3), 1e-4)
    start, listed, far, reach = pair_blocks(pi, pj, len(x))
    rows = pair_block_rows(pi, pj, len(x))
    assert np.array_equal(np.sort(np.r_[listed, far]), np.arange(len(pi)))
    assert len(far) <= FAR_SHARE * len(pi) and np.all(np.diff(far) > 0)
    blocks = len(start) - 1
    touched = []
    for b in range(blocks):
        mine = listed[start[b]:start[b + 1]]
        assert np.all(np.diff(mine) > 0) and np.all(pi[mine] // rows == b)
        assert np.all(pj[mine] // rows - b <= reach[0])
        touched.append(set(pi[mine]) | set(pj[mine]))
    for b in range(blocks - reach[0] - 1):
        assert not touched[b] & touched[b + reach[0] + 1]
    if not shuffled:  # in space order: two colours of equal shares for 2 or 4 threads
        assert reach[0] == 1 and blocks % (2 * COLOUR_GRAIN) == 0
    else:  # in no order no block can go beside another: one block, one colour
        assert blocks == 1
