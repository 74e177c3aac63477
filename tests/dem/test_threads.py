# SPDX-License-Identifier: MIT
"""The DEM's threaded loops give the same trajectory, bit for bit, on any thread count."""

import numpy as np
import pytest

from fdcoupling.dem import DEM, Material, Models, Particles, box_walls
from fdcoupling.dem.packing import random_in_box
from fdcoupling.dem.threads import default_threads, max_threads
from fdcoupling.errors import InputError

LOWER, UPPER = (-0.02, -0.02, 0.0), (0.02, 0.02, 0.04)


def settle(threads: int, steps: int = 3000, kernels_of: int | None = None) -> DEM:
    """The bed after ``steps`` on ``threads`` threads, with the kernels a DEM of
    ``kernels_of`` threads compiles (serial for one, threaded above)."""
    x = random_in_box(600, 1.5e-3, LOWER, UPPER, seed=3)
    v = np.random.default_rng(4).normal(0.0, 0.3, x.shape)
    particles = Particles.create(x, 1.5e-3, 2500.0, velocities=v)
    dem = DEM(particles, [Material(5e6, 0.3, 0.5, 0.5, rolling_friction=0.1)],
              walls=box_walls(LOWER, UPPER), models=Models(rolling=True), dt=2e-5,
              skin=3e-4, threads=kernels_of or threads)
    dem.threads = threads
    dem.run(steps)
    return dem


@pytest.mark.skipif(max_threads() < 2, reason="numba may use one thread only here")
def test_the_threaded_kernels_give_the_same_trajectory_on_any_thread_count():
    one, two = settle(1, kernels_of=2), settle(2)
    assert one.contacts > 200  # a bed with walls, friction and rolling, not a free fall
    for name in ("x", "v", "omega"):
        np.testing.assert_array_equal(getattr(one.particles, name),
                                      getattr(two.particles, name))
    np.testing.assert_array_equal(one.wall_force, two.wall_force)
    np.testing.assert_array_equal(one.pair_history, two.pair_history)
    assert one.stats.builds == two.stats.builds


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
