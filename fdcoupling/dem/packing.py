# SPDX-License-Identifier: MIT
"""Initial particle placements: random non-overlapping in a box, and lattices."""

from __future__ import annotations

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["lattice", "random_in_box"]


def random_in_box(n: int, radius: float, lower, upper, *, seed: int = 0, gap: float = 0.0,
                  max_tries: int = 200) -> np.ndarray:
    """``n`` centres, uniformly random, no two closer than 2 radius + gap, inside the box.

    Random sequential addition with a background grid (cell = 2 r + gap), so the cost is
    proportional to n. Raises InputError when the box cannot take n particles.
    """
    lo = np.asarray(lower, float) + radius
    hi = np.asarray(upper, float) - radius
    dim = len(lo)
    if np.any(hi <= lo):
        raise InputError(f"random_in_box: the box {lower}..{upper} is smaller than a particle")
    rng = np.random.default_rng(seed)
    dmin = 2 * radius + gap
    shape = np.maximum(1, np.floor((hi - lo) / dmin).astype(int))
    cell = (hi - lo) / shape
    grid: dict[tuple, list[int]] = {}
    pts = np.empty((n, dim))
    count, tries = 0, 0
    budget = max_tries * n
    while count < n and tries < budget:
        batch = rng.uniform(lo, hi, size=(min(4096, n - count + 64), dim))
        for c in batch:
            tries += 1
            key = tuple(np.minimum((c - lo) // cell, shape - 1).astype(int))
            ok = True
            for off in np.ndindex(*([3] * dim)):
                nb = tuple(k + o - 1 for k, o in zip(key, off, strict=True))
                for j in grid.get(nb, ()):
                    if np.sum((pts[j] - c) ** 2) < dmin * dmin:
                        ok = False
                        break
                if not ok:
                    break
            if ok:
                pts[count] = c
                grid.setdefault(key, []).append(count)
                count += 1
                if count == n:
                    break
    if count < n:
        raise InputError(f"random_in_box: only {count} of {n} particles fit without overlap "
                         f"after {tries} tries; use a larger box or fewer particles")
    return pts


def lattice(lower, upper, spacing: float) -> np.ndarray:
    """Centres of a simple cubic (square in 2D) lattice filling the box."""
    axes = [np.arange(a + spacing / 2, b - spacing / 2 + 1e-12, spacing)
            for a, b in zip(lower, upper, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
