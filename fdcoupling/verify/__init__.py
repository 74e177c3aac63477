# SPDX-License-Identifier: MIT
"""Published reference cases (``fdcoupling verify``) and cost studies (``fdcoupling bench``).

A case is a function ``case(comm, level, out) -> CaseResult`` registered here by name and
imported only when it runs, so listing the cases imports no solver.
"""

from __future__ import annotations

import importlib
import typing
from functools import cache

from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["BENCHES", "CASES", "CaseResult", "Metric", "get", "references"]


class Entry(typing.NamedTuple):
    target: str  # "module:function"
    summary: str

    def load(self) -> typing.Callable[..., CaseResult]:
        module, func = self.target.split(":")
        return getattr(importlib.import_module(module), func)


CASES: dict[str, Entry] = {
    "dfg-2d-1": Entry("fdcoupling.verify.dfg:dfg_2d_1",
                      "DFG cylinder, steady Re = 20: C_D, C_L, Delta p (Schäfer & Turek 1996)"),
    "dfg-2d-2": Entry("fdcoupling.verify.dfg:dfg_2d_2",
                      "DFG cylinder, periodic Re = 100: C_D,max, C_L,max, Strouhal number"),
    "cavity": Entry("fdcoupling.verify.cavity:cavity",
                    "lid-driven cavity, Re = 100 and 1000, against Ghia et al. (1982)"),
    "taylor-green": Entry("fdcoupling.verify.taylor_green:taylor_green",
                          "2D Taylor-Green vortex: convergence orders in space and time"),
    "stokes-drag-2d": Entry("fdcoupling.verify.stokes_drag:stokes_drag_2d",
                            "resolved cylinder translating/rotating in a cylinder: exact drag "
                            "and torque"),
    "stokes-drag-3d": Entry("fdcoupling.verify.stokes_drag:stokes_drag_3d",
                            "resolved sphere in a box carrying the exact Stokes flow: drag"),
    "added-mass": Entry("fdcoupling.verify.added_mass:added_mass",
                        "disk or sphere released from rest in a closed round container: "
                        "its added mass against potential flow's (exact)"),
    "ten-cate": Entry("fdcoupling.verify.ten_cate:ten_cate",
                      "sphere settling in a box, case E1 (ten Cate et al. 2002): u_max"),
    "settling-disk-2d": Entry("fdcoupling.verify.settling_disk:settling_disk_2d",
                              "disk settling in a W = 4 d channel, density ratio 1.5 (Wachs "
                              "2009): terminal Re, migration to the centre line"),
    "density-ratio": Entry("fdcoupling.verify.settling_disk:density_ratio",
                           "disk in a channel at Ga = 1, density ratio 0.5 ... 1000: terminal "
                           "velocity against Faxén's confined Stokes drag; neutral at rest"),
    "vans-mms": Entry("fdcoupling.verify.vans:vans_mms",
                      "volume-averaged Navier-Stokes, variable fluid fraction: spatial orders "
                      "against a manufactured solution"),
    "coarse-graining": Entry("fdcoupling.verify.coarse_graining:coarse_graining",
                             "unresolved coupling's coarse graining (centroid, kernel, "
                             "diffusion): conservation, adjoint, variance, convergence"),
    "single-particle-unresolved": Entry(
        "fdcoupling.verify.single_particle_unresolved:single_particle_unresolved",
        "one unresolved sphere settling through cells of 10 to 2/3 diameters (Lethe's "
        "scene, Di Felice drag): terminal velocity against the closure's force balance"),
    "ergun-packed-bed": Entry(
        "fdcoupling.verify.ergun:ergun_packed_bed",
        "gas through a poured bed of 10 000 spheres, inlet ramped through minimum "
        "fluidisation (CFDEM ErgunTestMPI): pressure drop against Ergun, then the weight"),
    "hindered-settling": Entry(
        "fdcoupling.verify.hindered_settling:hindered_settling",
        "a homogeneous suspension (phi 0.05 ... 0.3) settling between slip walls: mean "
        "settling velocity against Richardson & Zaki (1954)"),
    "richardson-zaki": Entry(
        "fdcoupling.verify.richardson_zaki:richardson_zaki",
        "a liquid-fluidised bed of alumina spheres (Lethe's particles) between slip walls: "
        "bed fluid fraction from particles and pressure slope against Richardson & Zaki"),
    "dkt-2d": Entry("fdcoupling.verify.dkt:dkt_2d",
                    "two disks drafting, kissing and tumbling (Glowinski et al. 2001): "
                    "kiss and tumble times, trajectories"),
    "dkt-2d-adaptive": Entry("fdcoupling.verify.dkt:dkt_2d_adaptive",
                             "the DKT with dynamic refinement around the disks against the "
                             "static path-refined mesh: kiss and tumble times, dofs, cost"),
    "hybrid-buoyancy": Entry("fdcoupling.verify.hybrid_buoyancy:hybrid_buoyancy",
                             "a resolved sphere held in a fluidised bed of unresolved spheres: "
                             "its force against the bed's bulk density rho_bulk g V"),
    "hybrid-intruder": Entry("fdcoupling.verify.hybrid_buoyancy:hybrid_intruder",
                             "a free resolved sphere in a fluidised bed: lighter than its bulk "
                             "density it rises, heavier it sinks"),
}

BENCHES: dict[str, Entry] = {
    "cavity": Entry("fdcoupling.verify.cavity:bench_cavity",
                    "lid-driven cavity Re = 1000: dofs, wall time and error vs resolution"),
    "dem-settle": Entry("fdcoupling.verify.dem_settle:bench_dem_settle",
                        "5000 spheres settling in a box (Hertz-Mindlin): "
                        "particle-steps per second"),
    "fluidized-bed": Entry("fdcoupling.verify.fluidized_bed:bench_fluidized_bed",
                           "Lethe's liquid-solid fluidised bed (72 400 alumina spheres): "
                           "core-seconds per simulated second, fluid fraction vs "
                           "Richardson-Zaki"),
    "goldschmidt": Entry("fdcoupling.verify.goldschmidt:bench_goldschmidt",
                         "OpenFOAM's DPMFoam tutorial bed (24 750 glass beads in air): "
                         "core-seconds per simulated second, pressure drop vs weight"),
    "particle-count": Entry("fdcoupling.verify.particle_count:bench_particle_count",
                            "10, 100 and 500 resolved disks in one box and mesh: wall time "
                            "per step split into fluid, forcing and DEM, forcing per particle"),
    "scaling": Entry("fdcoupling.verify.scaling:bench_scaling",
                     "ten Cate's 3D sphere at d/h = 8 on 1, 2, ... ranks: wall time per step, "
                     "speed-up, efficiency, solver iterations, memory per rank"),
    "ten-cate": Entry("fdcoupling.verify.ten_cate:ten_cate",
                      "ten Cate E1: core-seconds, dofs and u_max error at the level's resolution"),
}


def get(name: str, registry: dict[str, Entry]) -> Entry:
    """The entry called ``name``, or an error that lists the known names."""
    from fdcoupling.errors import InputError

    if name not in registry:
        raise InputError(f"unknown case {name!r}; known: {', '.join(sorted(registry))}")
    return registry[name]


@cache
def references() -> dict:
    """The reference values of ``fdcoupling/data/references.toml``."""
    from fdcoupling.data import load_toml

    return load_toml("references.toml")
