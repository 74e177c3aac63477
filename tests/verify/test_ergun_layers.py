# SPDX-License-Identifier: MIT
"""The ergun-packed-bed reference: Ergun's law applied to the bed's layers."""

import math

import numpy as np
import pytest

from fdcoupling.verify import ergun


def test_layers_hold_the_spheres_volume_and_see_a_stack_exactly():
    """Spheres stacked one diameter apart from the plate: each one-diameter layer holds one
    sphere's volume, the top layer ends at the last sphere's top."""
    d, radius = ergun.DIAMETER, 4 * ergun.DIAMETER
    x = np.zeros((5, 3))
    x[:, 2] = ergun.PLATE + d / 2 + d * np.arange(5)
    edges, eps = ergun.layer_fractions(x, radius)
    np.testing.assert_allclose(edges, ergun.PLATE + d * np.arange(6), rtol=0, atol=1e-15)
    volume = math.pi * d**3 / 6
    np.testing.assert_allclose(eps, 1 - volume / (math.pi * radius**2 * d), rtol=1e-12)
    # shifted by half a diameter: half of each sphere in each layer, the solid kept
    x[:, 2] += d / 2
    edges, eps = ergun.layer_fractions(x, radius)
    solid = np.sum((1 - eps) * np.diff(edges)) * math.pi * radius**2
    assert solid == pytest.approx(5 * volume, rel=1e-12)


def test_uniform_layers_give_the_homogeneous_pressure_drop():
    edges = np.linspace(0.0, 0.015, 16)
    eps = np.full(15, 0.43)
    u = np.array([0.002, 0.01])
    np.testing.assert_allclose(ergun.layered_ergun_pressure_drop(u, edges, eps),
                               ergun.ergun_pressure_drop(u, 0.43, 0.015), rtol=1e-12)
    # the same solid spread unevenly raises it (the drop is convex in the fraction)
    looser = eps.copy()
    looser[0], looser[1] = 0.53, 0.33
    assert np.all(ergun.layered_ergun_pressure_drop(u, edges, looser)
                  > ergun.layered_ergun_pressure_drop(u, edges, eps))
