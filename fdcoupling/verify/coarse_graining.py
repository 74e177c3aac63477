# SPDX-License-Identifier: MIT
"""``coarse-graining``: what each coarse-graining method does with particles on a mesh,
against exact properties rather than a reference code:

- the deposited volume equals the particles' volume (every method, the divided volume's
  included, particles near walls included) and the interpolation back is the deposit's
  adjoint (sum_i V_i u_i = int phi u dx), both to round-off;
- one particle spread by the Gaussian kernel or by diffusion of the same bandwidth b has
  the variance b^2 / 2 per direction, and the kernel's peak is the Gaussian's 1 / (pi b^2)
  (2D): they converge to these as the mesh is refined at fixed b;
- the centroid method's peak grows like h^-d instead (it does not converge).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.base import COARSE_GRAININGS, SMOOTH_COARSE_GRAININGS
from fdcoupling.coupling.unresolved.coarse_graining import make
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["coarse_graining"]

#: the bandwidth (the unit square's fraction) and, per level, the cells per bandwidth
BANDWIDTH = 0.15
#: every method; the particles' radius (the divided-volume method's sub-points)
METHODS = COARSE_GRAININGS
RADIUS = 0.02
_LEVELS = {"quick": (3, 6), "full": (3, 6, 12, 24)}


def _integral(mesh, integrand) -> float:
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(integrand * ufl.dx)),
                               op=MPI.SUM)


def _run(comm, cells_per_b: int) -> dict:
    """Every method on a mesh of size b / cells_per_b."""
    domain = meshing.box(comm, (0.0, 0.0), (1.0, 1.0), h=BANDWIDTH / cells_per_b)
    rng = np.random.default_rng(7)
    x = np.zeros((200, 3))
    x[:, :2] = rng.uniform(0.01, 0.99, (200, 2))
    volume = rng.uniform(1e-5, 3e-5, 200)
    radii = np.full(200, RADIUS)
    out = {}
    for name in METHODS:
        options = {"bandwidth": BANDWIDTH} if name in SMOOTH_COARSE_GRAININGS else {}
        cg = make(name, domain.mesh, **options)
        rho = cg.deposit(x, volume, radii)
        field, u = cg.field(), cg.field()
        field.x.array[:] = rho
        u.interpolate(lambda p: np.cos(2 * p[0]) * p[1])
        adjoint = abs(float(volume @ cg.interpolate(x, u.x.array, radii))
                      / _integral(domain.mesh, field * u) - 1.0)
        one = cg.deposit(np.array([[0.5, 0.5, 0.0]]), np.array([1.0]), radii[:1])
        field.x.array[:] = one
        xc = ufl.SpatialCoordinate(domain.mesh)
        out[name] = {
            "conservation": abs(float(cg.integral(rho)) / volume.sum() - 1.0),
            "adjoint": adjoint,
            "variance": _integral(domain.mesh, field * (xc[0] - 0.5) ** 2),
            "peak": comm.allreduce(float(one.max()), op=MPI.MAX),
        }
    out["dofs"] = domain.mesh.topology.index_map(2).size_global
    return out


def coarse_graining(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Conservation, adjointness, variance and convergence of the coarse-graining methods."""
    sizes = _LEVELS[level]
    runs = [_run(comm, n) for n in sizes]
    finest = runs[-1]
    metrics = {
        "conservation_error": Metric(max(r[m]["conservation"] for r in runs
                                         for m in METHODS), tolerance=1e-12, mode="max"),
        "adjoint_error": Metric(max(r[m]["adjoint"] for r in runs for m in METHODS),
                                tolerance=1e-12, mode="max"),
    }
    variance = BANDWIDTH**2 / 2
    tolerance = 0.02 if level == "quick" else 0.005
    for name in ("kernel", "diffusion"):
        metrics[f"variance_{name}"] = Metric(finest[name]["variance"], variance, tolerance)
    metrics["peak_kernel"] = Metric(finest["kernel"]["peak"], 1 / (np.pi * BANDWIDTH**2),
                                    tolerance)
    for name in METHODS:  # peak on the finest / the one before
        metrics[f"peak_ratio_{name}"] = Metric(finest[name]["peak"] / runs[-2][name]["peak"],
                                               mode="info")
    metrics["centroid_diverges"] = Metric(metrics["peak_ratio_centroid"].value, [3.0, 5.0],
                                          mode="range")
    notes = {"cells_per_bandwidth": list(sizes),
             "variance_over_b2_2": {m: [r[m]["variance"] / variance for r in runs]
                                    for m in ("kernel", "diffusion")},
             "peaks": {m: [r[m]["peak"] for r in runs] for m in METHODS}}
    return CaseResult(metrics, finest["dofs"], notes)
