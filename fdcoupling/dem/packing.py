# SPDX-License-Identifier: MIT
"""Initial particle placements: random non-overlapping in a box, and lattices (of a given
spacing, or filling a box at a given solid fraction)."""

from __future__ import annotations

import numpy as np

from fdcoupling.errors import InputError

__all__ = ["lattice", "lattice_at_fraction", "random_in_box", "random_positions", "space_order"]


def random_positions(n: int, radius: float, lower, upper, rng: np.random.Generator, *,
                     gap: float = 0.0, others: np.ndarray | None = None,
                     other_radii: np.ndarray | None = None, max_tries: int = 200) -> np.ndarray:
    """Up to ``n`` centres, uniformly random in the box (the spheres inside it), no two
    closer than 2 radius + gap and none closer than radius + r_j + gap to ``others`` (radii
    ``other_radii``).

    Random sequential addition in vectorised batches: each batch of candidates is tested
    against the placed and the other particles by k-d trees, and of two candidates of one
    batch that overlap the later is dropped. At most ``max_tries`` x n candidates are drawn;
    fewer than n come back when the box cannot take more (random addition jams near a solid
    fraction of 0.38 in 3D).

    The centres come back in the order of a grid of cells of 2 radius + gap (first axis
    slowest), not in the order drawn: neighbours in space are then near in memory, which
    the DEM's loops read pair by pair (on two threads the random order cost up to 2x per
    step, docs/performance.md).
    """
    from scipy.spatial import cKDTree

    lo = np.asarray(lower, float) + radius
    hi = np.asarray(upper, float) - radius
    dim = len(lo)
    if n <= 0 or np.any(hi < lo):
        return np.zeros((0, dim))
    dmin = 2.0 * radius + gap
    fixed = None
    if others is not None and len(others):
        others = np.asarray(others, float)[:, :dim]
        other_radii = np.broadcast_to(np.asarray(other_radii, float), (len(others),))
        fixed = (cKDTree(others), other_radii, radius + float(other_radii.max()) + gap)
    placed = np.zeros((0, dim))
    tries, budget = 0, max_tries * n
    while len(placed) < n and tries < budget:
        m = int(min(budget - tries, max(1024, 2 * (n - len(placed)))))
        c = rng.uniform(lo, hi, size=(m, dim))
        tries += m
        ok = np.ones(m, dtype=bool)
        if fixed is not None:
            tree, radii, reach = fixed
            near = cKDTree(c).sparse_distance_matrix(tree, reach, output_type="ndarray")
            touching = near["v"] < radius + radii[near["j"]] + gap
            ok[near["i"][touching]] = False
        if len(placed):
            distance, _ = cKDTree(placed).query(c, k=1, distance_upper_bound=dmin)
            ok &= distance >= dmin
        c = c[ok]
        clash = cKDTree(c).query_pairs(dmin, output_type="ndarray")
        keep = np.ones(len(c), dtype=bool)
        keep[clash[:, 1]] = False  # i < j: the later of each overlapping pair goes
        placed = np.vstack([placed, c[keep][: n - len(placed)]])
    return placed[space_order(placed, max(dmin, 1e-300))]


def space_order(x: np.ndarray, cell: float) -> np.ndarray:
    """The permutation that orders points by the cells of size ``cell`` they are in (first
    axis slowest, then the next; within a cell as given)."""
    if len(x) < 2:
        return np.arange(len(x))
    cells = np.floor((x - x.min(axis=0)) / cell).astype(np.int64)
    return np.lexsort(cells.T[::-1])


def random_in_box(n: int, radius: float, lower, upper, *, seed: int = 0, gap: float = 0.0,
                  max_tries: int = 200) -> np.ndarray:
    """``n`` centres, uniformly random, no two closer than 2 radius + gap, inside the box
    (:func:`random_positions`: 1e5 spheres in about a second). Raises InputError when the
    box cannot take n particles."""
    if np.any(np.asarray(upper, float) - np.asarray(lower, float) < 2 * radius):
        raise InputError(f"random_in_box: the box {lower}..{upper} is smaller than a particle")
    pts = random_positions(n, radius, lower, upper, np.random.default_rng(seed), gap=gap,
                           max_tries=max_tries)
    if len(pts) < n:
        raise InputError(f"random_in_box: only {len(pts)} of {n} particles fit without "
                         f"overlap after {max_tries * n} tries; use a larger box or fewer "
                         "particles")
    return pts


def lattice(lower, upper, spacing: float) -> np.ndarray:
    """Centres of a simple cubic (square in 2D) lattice filling the box."""
    axes = [np.arange(a + spacing / 2, b - spacing / 2 + 1e-12, spacing)
            for a, b in zip(lower, upper, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))


def lattice_at_fraction(lower, upper, diameter: float, solid_fraction: float, *,
                        jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """Centres of spheres (disks in 2D) of ``diameter`` on a rectangular lattice that fills
    the box across (the first axes, each cell as wide as the box divided evenly) at
    ``solid_fraction`` exactly, in layers along the last axis up to its upper bound: a
    uniform bed whose solid fraction is the asked one to the box's walls (a lattice of a
    given spacing leaves a gap of up to a spacing at each wall: 0.63 instead of 0.6 for
    21 beads across 24 diameters). ``jitter`` in [0, 1]: each centre moved at random by
    up to that fraction of half the gap along each axis (no two touch).

    Raises:
        InputError: a fraction no such lattice reaches without overlap (above pi / 6 in 3D,
            pi / 4 in 2D), or a box narrower than one spacing.
    """
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    dim = len(lo)
    volume = np.pi * diameter**3 / 6 if dim == 3 else np.pi * diameter**2 / 4
    if not 0.0 < solid_fraction <= volume / diameter**dim:
        raise InputError(f"lattice_at_fraction: solid fraction {solid_fraction:g} is outside "
                         f"(0, {volume / diameter**dim:.4g}] (spheres on a lattice that "
                         "touch at most)")
    extent = hi - lo
    across = np.maximum(1, np.round(extent[:-1] / (volume / solid_fraction) ** (1 / dim)))
    spacing = extent[:-1] / across
    layer = volume / (solid_fraction * np.prod(spacing))  # the last axis' spacing
    while np.any(spacing < diameter) or layer < diameter:  # flatter cells: fewer across
        if layer < diameter:
            across = across + 1
        else:
            across = np.maximum(1, across - (spacing < diameter))
        spacing = extent[:-1] / across
        layer = volume / (solid_fraction * np.prod(spacing))
        if np.any(across > extent[:-1] / diameter):
            raise InputError(f"lattice_at_fraction: the box {list(lower)}..{list(upper)} "
                             f"cannot hold a lattice of d = {diameter:g} at solid fraction "
                             f"{solid_fraction:g}")
    layers = int(np.floor(extent[-1] / layer + 1e-9))
    if layers < 1:
        raise InputError(f"lattice_at_fraction: the box {list(lower)}..{list(upper)} is "
                         f"lower than one layer ({layer:.4g})")
    axes = [lo[i] + (np.arange(int(across[i])) + 0.5) * spacing[i] for i in range(dim - 1)]
    axes.append(lo[-1] + (np.arange(layers) + 0.5) * layer)
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    if jitter:
        gaps = np.r_[spacing, layer] - diameter
        x += np.random.default_rng(seed).uniform(-jitter, jitter, x.shape) * gaps / 2
    return x
