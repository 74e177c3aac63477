# SPDX-License-Identifier: MIT
"""A lattice at a solid fraction fills its box to the walls at that fraction exactly."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fdcoupling.dem.packing import lattice_at_fraction, random_in_box
from fdcoupling.errors import InputError


@pytest.mark.parametrize(("lower", "upper", "d", "fraction"), [
    ((0.0, 0.0, 0.006), (0.024, 0.024, 0.026), 1e-3, 0.4),
    ((0.0, 0.0, 0.0), (0.024, 0.024, 0.02), 1e-3, 0.2),
    ((0.0, 0.0, 0.0), (0.024, 0.024, 0.02), 1e-3, 0.5),
    ((-0.01, 0.0), (0.01, 0.03), 2e-3, 0.6),
])
def test_the_lattice_fills_the_box_at_the_fraction(lower, upper, d, fraction):
    x = lattice_at_fraction(lower, upper, d, fraction, jitter=0.5, seed=3)
    lo, hi = np.asarray(lower), np.asarray(upper)
    dim = len(lo)
    plain = lattice_at_fraction(lower, upper, d, fraction)
    # across: cells of equal width from wall to wall; along the last axis: whole layers
    for i in range(dim - 1):
        axis = np.unique(plain[:, i])
        spacing = (hi[i] - lo[i]) / len(axis)
        assert np.allclose(axis, lo[i] + (np.arange(len(axis)) + 0.5) * spacing)
    layers = np.unique(plain[:, -1])
    layer = layers[1] - layers[0]
    assert layers[-1] + layer / 2 <= hi[-1] + 1e-12
    volume = np.pi * d**3 / 6 if dim == 3 else np.pi * d**2 / 4
    occupied = np.prod(hi[:-1] - lo[:-1]) * len(layers) * layer
    assert len(x) * volume / occupied == pytest.approx(fraction, rel=1e-12)
    # jittered, no two overlap and all stay inside
    assert cKDTree(x).query(x, k=2)[0][:, 1].min() >= d * (1 - 1e-12)
    assert np.all(x - d / 2 >= lo - 1e-12) and np.all(x + d / 2 <= hi + 1e-12)
    assert not np.allclose(x, plain)


@pytest.mark.parametrize(("fraction", "upper", "match"), [
    (0.6, (0.02, 0.02, 0.02), "outside"),  # above pi / 6: spheres would overlap
    (0.4, (0.02, 0.02, 0.0005), "lower than one layer"),
])
def test_what_no_lattice_holds_is_refused(fraction, upper, match):
    with pytest.raises(InputError, match=match):
        lattice_at_fraction((0.0, 0.0, 0.0), upper, 1e-3, fraction)


@pytest.mark.parametrize("dim", [2, 3])
def test_random_positions_come_back_in_space_order(dim):
    """Neighbours in space are neighbours in memory (what the DEM's threads need): the
    cells of 2 radius walk the box first axis slowest, and no two spheres overlap."""
    lower, upper, radius = (0.0,) * dim, (0.03,) * (dim - 1) + (0.06,), 1e-3
    x = random_in_box(800 if dim == 3 else 200, radius, lower, upper, seed=7)
    cells = np.floor((x - x.min(axis=0)) / (2 * radius)).astype(int)
    keys = [tuple(c) for c in cells]
    assert keys == sorted(keys)
    assert len(cKDTree(x).query_pairs(2 * radius * (1 - 1e-12))) == 0
    # the same seed, the same placement in the same order
    again = random_in_box(len(x), radius, lower, upper, seed=7)
    np.testing.assert_array_equal(x, again)
