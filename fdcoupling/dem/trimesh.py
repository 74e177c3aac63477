# SPDX-License-Identifier: MIT
"""Triangulated walls: a surface of triangles (from an STL file or a gmsh mesh boundary)
that particles collide with, under the same contact laws as planes.

Candidates (particle, triangle) are found with a cell list over the triangles' bounding
boxes, rebuilt with the particles' Verlet list. Per particle, the touching candidates are
taken nearest first, and one whose closest point lies in the tangent plane of a contact
already taken is dropped: an edge or vertex shared with a face that already carries the
contact (flat or convex parts of the surface) counts once, while faces meeting in a
concave corner each push.
"""

from __future__ import annotations

import typing
from collections.abc import Sequence
from pathlib import Path

import numba
import numpy as np

from fdcoupling.dem.neighbours import bin_points
from fdcoupling.errors import InputError

__all__ = ["TriangleMesh", "closest_point_on_triangle", "closest_points", "select_contacts",
           "triangle_candidates"]


class TriangleMesh(typing.NamedTuple):
    """A triangulated wall moving with constant ``velocity``."""

    vertices: np.ndarray  # (V, 3)
    triangles: np.ndarray  # (T, 3) vertex indices
    velocity: Sequence[float] = (0.0, 0.0, 0.0)
    material: int = 0
    name: str = ""

    @classmethod
    def from_file(cls, path: str | Path, *, scale: float = 1.0, velocity=(0.0, 0.0, 0.0),
                  material: int = 0, name: str = "") -> TriangleMesh:
        """Read the triangles of an STL, gmsh ``.msh`` or any file meshio reads."""
        import meshio

        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: wall mesh file not found")
        try:
            mesh = meshio.read(path)
        except (Exception, SystemExit) as exc:  # meshio raises many kinds, or exits
            why = "no reader of meshio took it" if isinstance(exc, SystemExit) else exc
            raise InputError(f"{path}: cannot read it as a surface mesh ({why})") from None
        tris = [c.data for c in mesh.cells if c.type == "triangle"]
        if not tris:
            raise InputError(f"{path}: no triangles in it (cell types: "
                             f"{', '.join(c.type for c in mesh.cells)})")
        pts = np.zeros((len(mesh.points), 3))
        pts[:, : mesh.points.shape[1]] = mesh.points
        return cls(pts * scale, np.concatenate(tris).astype(np.int64), tuple(velocity),
                   material, name or path.stem)


@numba.njit(cache=True, inline="always")
def closest_point_on_triangle(p, a, b, c):
    """Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5)."""
    ab = b - a
    ac = c - a
    ap = p - a
    d1 = ab @ ap
    d2 = ac @ ap
    if d1 <= 0.0 and d2 <= 0.0:
        return a
    bp = p - b
    d3 = ab @ bp
    d4 = ac @ bp
    if d3 >= 0.0 and d4 <= d3:
        return b
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        return a + (d1 / (d1 - d3)) * ab
    cp = p - c
    d5 = ab @ cp
    d6 = ac @ cp
    if d6 >= 0.0 and d5 <= d6:
        return c
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        return a + (d2 / (d2 - d6)) * ac
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)
    denom = 1.0 / (va + vb + vc)
    return a + ab * (vb * denom) + ac * (vc * denom)


@numba.njit(cache=True)
def _candidates(x, r, reach, verts, tris, lo, cell, n, out_p, out_t):
    """(particle, triangle) pairs whose inflated triangle box holds the particle centre."""
    box_lo = np.empty((tris.shape[0], 3))
    box_hi = np.empty((tris.shape[0], 3))
    for t in range(tris.shape[0]):
        for d in range(3):
            v0, v1, v2 = verts[tris[t, 0], d], verts[tris[t, 1], d], verts[tris[t, 2], d]
            box_lo[t, d] = min(v0, v1, v2)
            box_hi[t, d] = max(v0, v1, v2)
    _, start, order = bin_points(x, cell, lo, n)
    total = 0
    for t in range(tris.shape[0]):
        k0 = np.empty(3, dtype=np.int64)
        k1 = np.empty(3, dtype=np.int64)
        for d in range(3):
            k0[d] = min(max(int((box_lo[t, d] - reach - lo[d]) / cell[d]), 0), n[d] - 1)
            k1[d] = min(max(int((box_hi[t, d] + reach - lo[d]) / cell[d]), 0), n[d] - 1)
        for a in range(k0[0], k1[0] + 1):
            for b in range(k0[1], k1[1] + 1):
                for cz in range(k0[2], k1[2] + 1):
                    cc = (a * n[1] + b) * n[2] + cz
                    for s in range(start[cc], start[cc + 1]):
                        i = order[s]
                        inside = True
                        for d in range(3):
                            if (x[i, d] < box_lo[t, d] - r[i] - reach
                                    or x[i, d] > box_hi[t, d] + r[i] + reach):
                                inside = False
                        if inside:
                            if total < out_p.shape[0]:
                                out_p[total] = i
                                out_t[total] = t
                            total += 1
    return total


def triangle_candidates(x, r, reach, verts, tris):
    """All (particle, triangle) candidate pairs, sorted by particle."""
    if len(x) == 0 or len(tris) == 0:
        e = np.empty(0, np.int64)
        return e, e
    lo = np.minimum(x.min(axis=0), verts.min(axis=0)) - 1e-12
    hi = np.maximum(x.max(axis=0), verts.max(axis=0))
    size = 2 * float(r.max()) + reach
    n = np.maximum(1, np.minimum(np.floor((hi - lo) / size).astype(np.int64), 256))
    cell = np.maximum((hi - lo) / n, 1e-300)
    cap = max(16, 4 * len(x))
    while True:
        out_p = np.empty(cap, np.int64)
        out_t = np.empty(cap, np.int64)
        total = _candidates(x, r, reach, verts, tris, lo, cell, n, out_p, out_t)
        if total <= cap:
            break
        cap = total
    order = np.lexsort((out_t[:total], out_p[:total]))
    return out_p[:total][order], out_t[:total][order]


@numba.njit(cache=True)
def closest_points(x, cand_p, cand_t, verts, tris):
    """Closest point on the candidate triangle and its distance, per candidate."""
    cp = np.empty((len(cand_p), 3))
    dist = np.empty(len(cand_p))
    for k in range(len(cand_p)):
        t = cand_t[k]
        q = closest_point_on_triangle(x[cand_p[k]], verts[tris[t, 0]], verts[tris[t, 1]],
                                      verts[tris[t, 2]])
        cp[k] = q
        dist[k] = np.sqrt(np.sum((x[cand_p[k]] - q) ** 2))
    return cp, dist


@numba.njit(cache=True)
def select_contacts(x, r, cand_p, cp, dist):
    """Which candidates are contacts (see the module docstring)."""
    keep = np.zeros(len(cand_p), dtype=np.bool_)
    start = 0
    while start < len(cand_p):
        i = cand_p[start]
        end = start
        while end < len(cand_p) and cand_p[end] == i:
            end += 1
        tol = 1e-6 * r[i]
        done = np.zeros(end - start, dtype=np.bool_)
        while True:
            best, k = np.inf, -1
            for kk in range(start, end):
                if not done[kk - start] and dist[kk] < best:
                    best, k = dist[kk], kk
            if k < 0 or best >= r[i]:
                break
            done[k - start] = True
            ok = True
            for a in range(start, end):
                if keep[a]:
                    n = x[i] - cp[a]
                    n /= max(np.sqrt(np.sum(n * n)), 1e-300)
                    if abs(np.sum((cp[k] - cp[a]) * n)) < tol:
                        ok = False
                        break
            keep[k] = ok
        start = end
    return keep
