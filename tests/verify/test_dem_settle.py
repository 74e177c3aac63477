# SPDX-License-Identifier: MIT
"""``fdcoupling bench dem-settle`` runs and its particles fall as they should."""

import numpy as np


def test_bench_dem_settle_quick_falls_freely_before_the_first_contacts():
    from fdcoupling.verify.dem_settle import bench_dem_settle, settle_scene

    n, steps = 300, 300
    start = float(settle_scene(n).particles.x[:, 2].mean())
    result = bench_dem_settle(level="quick", particles=n, steps=steps)
    m = result.metrics
    assert m["particle_steps_per_s"].value > 0
    # at rest, apart, after 300 steps of 1e-5 s: every sphere has fallen g t^2 / 2
    fallen = start - m["mean_height"].value
    np.testing.assert_allclose(fallen, 0.5 * 9.81 * (steps * 1e-5) ** 2, rtol=1e-6)
