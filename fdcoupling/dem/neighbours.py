# SPDX-License-Identifier: MIT
"""Neighbour search: a cell (bin) list builds a Verlet list with a skin.

A pair (i, j) is listed when |x_i - x_j| < r_i + r_j + reach, where reach is the skin plus
the range of any far-field law. The list stays valid until some particle has moved more
than skin / 2 since the build (Verlet 1967; docs/method.md, "DEM"): N = s / (2 v_max dt)
steps at best.
Brute force (:func:`brute_force_pairs`) is the test oracle only.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["bin_grid", "brute_force_pairs", "build_pairs", "pair_block_rows", "pair_blocks",
           "pair_keys", "renumber_pairs", "transfer_history"]


@numba.njit(cache=True)
def bin_points(x, cell, lo, n):
    """Counting sort of points into the cells of a grid (cell sizes ``cell[d]``, ``n[d]``
    cells from ``lo``). Returns (cell of each point, start of each cell in ``order``,
    order): the points of cell c are order[start[c]:start[c + 1]]."""
    ncell = n[0] * n[1] * n[2]
    idx = np.empty(x.shape[0], dtype=np.int64)
    start = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(x.shape[0]):
        c = 0
        for d in range(3):
            k = min(max(int((x[i, d] - lo[d]) / cell[d]), 0), n[d] - 1)
            c = c * n[d] + k
        idx[i] = c
        start[c + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    order = np.empty(x.shape[0], dtype=np.int64)
    fill = start[:-1].copy()
    for i in range(x.shape[0]):
        order[fill[idx[i]]] = i
        fill[idx[i]] += 1
    return idx, start, order


@numba.njit(cache=True)
def _neighbours_of(i, x, r, xs, rs, reach, idx, start, order, n, out, base, room):
    """The particles j > i within reach of particle i, in the order of the cells around
    it, into ``out[base:base + room]`` (as many as fit); returns how many there are.
    ``xs``, ``rs``: positions and radii in cell order (a cell's candidates are read from
    consecutive memory; the three cells of a column of the stencil are one run)."""
    c = idx[i]
    cz = c % n[2]
    cy = (c // n[2]) % n[1]
    cx = c // (n[1] * n[2])
    xi, yi, zi, ri = x[i, 0], x[i, 1], x[i, 2], r[i] + reach
    found = 0
    for ax in range(max(cx - 1, 0), min(cx + 2, n[0])):
        for ay in range(max(cy - 1, 0), min(cy + 2, n[1])):
            column = (ax * n[1] + ay) * n[2]
            for s in range(start[column + max(cz - 1, 0)], start[column + min(cz + 2, n[2])]):
                j = order[s]
                dx = xi - xs[s, 0]
                dy = yi - xs[s, 1]
                dz = zi - xs[s, 2]
                lim = ri + rs[s]
                # one branch, taken rarely: "j > i" alone would be a coin toss per candidate
                if (j > i) & (dx * dx + dy * dy + dz * dz < lim * lim):
                    if found < room:
                        out[base + found] = j
                    found += 1
    return found


@numba.njit(cache=True)
def _in_cell_order(x, r, order):
    """Positions and radii in the order of the bins."""
    xs = np.empty((x.shape[0], 3))
    rs = np.empty(x.shape[0])
    for s in range(x.shape[0]):
        xs[s, 0], xs[s, 1], xs[s, 2] = x[order[s], 0], x[order[s], 1], x[order[s], 2]
        rs[s] = r[order[s]]
    return xs, rs


@numba.njit(cache=True, parallel=True)
def _pairs(x, r, reach, cell, lo, n, cap):
    """Each particle's partners into its own row of slots, then the rows packed in
    particle order: the same list, in the same order, on any number of threads. Returns
    (i, j, the most partners of a particle); empty lists when that exceeds ``cap``."""
    idx, start, order = bin_points(x, np.full(3, cell), lo, n)
    xs, rs = _in_cell_order(x, r, order)
    m = x.shape[0]
    slots = np.empty(m * cap, dtype=np.int64)
    offset = np.zeros(m + 1, dtype=np.int64)
    for i in numba.prange(m):
        offset[i + 1] = _neighbours_of(i, x, r, xs, rs, reach, idx, start, order, n, slots,
                                       i * cap, cap)
    most = 0
    for i in range(m):
        most = max(most, offset[i + 1])
        offset[i + 1] += offset[i]
    if most > cap:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), most
    pi = np.empty(offset[m], dtype=np.int64)
    pj = np.empty(offset[m], dtype=np.int64)
    for i in numba.prange(m):
        for k in range(offset[i + 1] - offset[i]):
            pi[offset[i] + k] = i
            pj[offset[i] + k] = slots[i * cap + k]
    return pi, pj, most


@numba.njit(cache=True)
def _extent(x):
    """The lower and upper corner of the points' bounding box (numpy's reductions along the
    first axis of an (n, 3) array took 0.2 ms for 5000 points, a compiled loop 10 us)."""
    lo = x[0].copy()
    hi = x[0].copy()
    for i in range(1, x.shape[0]):
        for d in range(x.shape[1]):
            lo[d] = min(lo[d], x[i, d])
            hi[d] = max(hi[d], x[i, d])
    return lo, hi


def bin_grid(x: np.ndarray, r: np.ndarray, reach: float) -> tuple[np.ndarray, float, np.ndarray]:
    """The bins of a pair search: lower corner, bin size (at least one contact reach) and
    bins per direction, at most about 32 per particle (tiny particles far apart would
    otherwise ask for 1024^3 bins, 8 GB of bin starts; larger bins only cost more distance
    tests)."""
    lo, hi = _extent(x)
    lo -= 1e-12
    span = hi - lo
    cell = max(2.0 * float(r.max()) + reach, 1e-300)
    bins = 32 * len(x) + 1000
    with np.errstate(all="ignore"):
        while np.prod(np.maximum(1.0, np.floor(span / cell))) > bins:
            cell *= 1.5
    return lo, cell, np.maximum(1, np.minimum(np.floor(span / cell).astype(np.int64), 1024))


def build_pairs(x: np.ndarray, r: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs i < j closer than r_i + r_j + reach, by binning into cells; i ascends."""
    if len(x) < 2:
        empty = np.empty(0, dtype=np.int64)
        return empty, empty
    lo, cell, n = bin_grid(x, r, reach)
    global _partners
    if _partners <= MAX_PARTNERS:
        pi, pj, most = _pairs(x, r, reach, cell, lo, n, _partners)
        if most <= _partners:
            return pi, pj
        _partners = int(1.5 * most)  # rows too short: once more with rows that fit
        if _partners <= MAX_PARTNERS:
            return _pairs(x, r, reach, cell, lo, n, _partners)[:2]
    # a particle with many partners (a large one among small ones) would make every row
    # that long: one serial pass into a flat buffer instead
    capacity = 8 * len(x)
    while True:
        pi = np.empty(capacity, dtype=np.int64)
        pj = np.empty(capacity, dtype=np.int64)
        total = _pairs_flat(x, r, reach, cell, lo, n, pi, pj)
        if total <= capacity:
            return pi[:total].copy(), pj[:total].copy()
        capacity = total


#: the row length of the partner slots (grown when a particle has more partners)
_partners = 16
#: longer rows than this are not allocated (:func:`_pairs_flat` instead)
MAX_PARTNERS = 64


@numba.njit(cache=True)
def _pairs_flat(x, r, reach, cell, lo, n, pi, pj):
    """The pairs in the order of :func:`_pairs`, serial, into flat buffers (as many as fit);
    returns how many there are."""
    idx, start, order = bin_points(x, np.full(3, cell), lo, n)
    xs, rs = _in_cell_order(x, r, order)
    total = 0
    for i in range(x.shape[0]):
        found = _neighbours_of(i, x, r, xs, rs, reach, idx, start, order, n, pj, total,
                               max(pj.shape[0] - total, 0))
        for k in range(total, min(total + found, pi.shape[0])):
            pi[k] = i
        total += found
    return total


@numba.njit(cache=True)
def _by_particle(ends, n):
    """Counting sort of pair ends: start (n + 1) and the pairs of each particle, ascending."""
    start = np.zeros(n + 1, dtype=np.int64)
    for k in range(ends.shape[0]):
        start[ends[k] + 1] += 1
    for p in range(n):
        start[p + 1] += start[p]
    fill = start[:-1].copy()
    pairs = np.empty(ends.shape[0], dtype=np.int64)
    for k in range(ends.shape[0]):
        pairs[fill[ends[k]]] = k
        fill[ends[k]] += 1
    return start, pairs


#: at most this share of the pairs is left to the serial pass of :func:`pair_blocks`
FAR_SHARE = 0.01
#: each of the two colours of :func:`pair_blocks` holds a multiple of this many blocks when
#: there are enough rows, so that 2 or 4 threads get equal shares of a colour
COLOUR_GRAIN = 4


def pair_block_rows(pi: np.ndarray, pj: np.ndarray, n: int) -> int:
    """Rows per block of :func:`pair_blocks`: at least the row distance j - i that all but
    FAR_SHARE of the pairs stay within (so that their second particle lies in the same or
    the next block, and the blocks fall into two colours), then widened until each colour
    holds a multiple of COLOUR_GRAIN blocks (or of 1 when there are fewer). A colour whose
    blocks do not divide among the threads waits for its largest share: 5 blocks on 2
    threads take the time of 3. Depends on the pairs alone, not on the thread count."""
    if n < 2 or len(pi) == 0:
        return max(n, 1)
    span = pj - pi
    keep = min(len(span) - 1, int(math.ceil((1.0 - FAR_SHARE) * len(span))) - 1)
    least = int(np.partition(span, keep)[keep]) + 1
    blocks = n // least
    grain = 2 * COLOUR_GRAIN if blocks >= 2 * COLOUR_GRAIN else 2
    blocks = max(1, blocks - blocks % grain)
    return -(-n // blocks)


def pair_blocks(pi: np.ndarray, pj: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
    """The pairs in blocks of their first particle's row, for a threaded pair loop without
    write conflicts: (block_start, block_pairs, far, reach). The pairs of block b (rows
    b B … with B = :func:`pair_block_rows`) are ``block_pairs[block_start[b]:block_start[b +
    1]]`` in ascending order; each reaches at most ``reach[0]`` blocks ahead with its second
    particle (the smallest reach that leaves at most FAR_SHARE of the pairs out: 1 with B
    from the pairs), so blocks reach + 1 apart share no particle; ``far``: the others,
    ascending. Particles sorted in space keep B near the rows of one slab of cells."""
    rows = pair_block_rows(pi, pj, n)
    first = pi // rows
    ahead = pj // rows - first
    counts = np.bincount(ahead, minlength=1)
    beyond = len(pi) - np.cumsum(counts)  # pairs reaching farther than each reach
    reach = int(np.argmax(beyond <= FAR_SHARE * len(pi)))
    near = ahead <= reach
    start, order = _by_particle(first[near], (n + rows - 1) // rows)
    return (start, np.flatnonzero(near)[order], np.flatnonzero(~near),
            np.array([reach], dtype=np.int64))


def brute_force_pairs(x: np.ndarray, r: np.ndarray, reach: float) -> set[tuple[int, int]]:
    """The O(N^2) oracle: the same pairs as a set."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    lim = r[:, None] + r[None, :] + reach
    i, j = np.nonzero(np.triu(d < lim, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def transfer_history(old_rows: np.ndarray, old_keys: np.ndarray, old_hist: np.ndarray,
                     new_rows: np.ndarray, new_keys: np.ndarray, n: int) -> np.ndarray:
    """Carry the per-pair history to a new list, matching pairs by their permanent key.

    A pair is looked for among the old pairs of its first particle (``rows``: its row, of
    ``n``): the old pairs' rows are those of the new list (a DEM that renumbers its
    particles renumbers its old pairs too, :func:`renumber_pairs`), so no sort of the keys
    is needed (sorting them took 0.5 ms of a 3 ms rebuild at 5000 spheres).
    """
    start, order = _by_particle(old_rows, n)
    return _transfer(start, order, old_keys, old_hist, new_rows, new_keys)


@numba.njit(cache=True)
def _transfer(start, order, old_keys, old_hist, new_rows, new_keys):
    new_hist = np.zeros((new_keys.shape[0], old_hist.shape[1]))
    for k in range(new_keys.shape[0]):
        row = new_rows[k]
        for e in range(start[row], start[row + 1]):
            old = order[e]
            if old_keys[old] == new_keys[k]:
                for c in range(old_hist.shape[1]):
                    new_hist[k, c] = old_hist[old, c]
                break
    return new_hist


def pair_keys(ids: np.ndarray, pi: np.ndarray, pj: np.ndarray) -> np.ndarray:
    """A permanent key per pair from the particles' ids (independent of array order)."""
    a, b = ids[pi], ids[pj]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    return lo * np.int64(2**31) + hi


def renumber_pairs(rows: np.ndarray, pi: np.ndarray, pj: np.ndarray,
                   history: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs of particles renumbered ``rows[old row]``, each again with i < j, in the
    same sequence. Where that swaps a pair's ends its history changes sign: the tangential
    spring of i against j is minus that of j against i (every column flips: the history is
    that spring alone; a scalar added to it would have to keep its sign)."""
    return _renumber(rows, pi, pj, history)


@numba.njit(cache=True)
def _renumber(rows, pi, pj, history):
    a = np.empty_like(pi)
    b = np.empty_like(pj)
    new = np.empty_like(history)
    for k in range(pi.shape[0]):
        i, j = rows[pi[k]], rows[pj[k]]
        sign = 1.0
        if i > j:
            i, j, sign = j, i, -1.0
        a[k], b[k] = i, j
        for c in range(history.shape[1]):
            new[k, c] = sign * history[k, c]
    return a, b, new
