# SPDX-License-Identifier: MIT
"""``ergun-packed-bed``: gas through a bed of spheres, fixed below minimum fluidisation and
carried above it (CFDEM's ``ErgunTestMPI``: cylinder R = 13.85 mm, 10 000 spheres
d = 1 mm, rho_p = 2000 kg/m^3, Hertz E = 5 MPa, Poisson 0.45, e = 0.3, friction 0.5; gas
rho = 10 kg/m^3, nu = 1.5e-4 m^2/s; inlet velocity ramped from 0.002 to 0.02 m/s).

The bed is poured and settled by the DEM alone, as users prepare beds for the peers, onto
the inlet (a DEM wall there). The inlet prescribes the interstitial velocity of VANS, the
superficial one divided by the bed's fluid fraction. The fluid then raises the superficial
velocity in plateaus (each held until the pressure drop is steady, its last steps
sampled) with the particles free (Gidaspow drag, model A); the superficial velocity U is
the flux that reaches the outlet. As in CFDEM's tutorial, the fluid slips along the
column's wall and the particles' volume goes to the cells they cut (divided-volume coarse
graining): the wall's no-slip layer in a packed bed is about sqrt(k) thick (0.04 d), far
below a cell, and the 15-diameter bed's end layers (the looser one on the plate, the top)
would be spread over a bandwidth by a smoothing one. References:

- below minimum fluidisation, the pressure drop of Ergun (1952), applied to the bed's
  measured fluid fraction in layers of one diameter (:func:`layer_fractions`): dp = sum
  over the layers of dz [150 mu U (1 - eps)^2 / (eps^3 d^2) + 1.75 rho U^2 (1 - eps) /
  (eps^3 d)]; beside it Ergun for a homogeneous bed at the fraction of the bed's middle
  (centres between 20 and 80 % of its height) and the middle's own gradient against it;
- above it, the bed's buoyant weight per cross-section, N (rho_p - rho) V_p g / A;
- the minimum fluidisation velocity where the two meet (Ergun over the layers against the
  intersection of the measured packed-bed line and plateau), with the Wen & Yu (1966)
  correlation Re_mf = sqrt(33.7^2 + 0.0408 Ar) - 33.7 beside it.

The quick level is the same column with 3 000 spheres in a narrower tube (R = 8 mm).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fdcoupling import meshing
from fdcoupling._dolfinx import MPI, dolfinx, ufl
from fdcoupling.coupling.unresolved.fields import PhaseFields
from fdcoupling.coupling.unresolved.step import UnresolvedStep
from fdcoupling.dem import DEM, Material, Particles
from fdcoupling.dem.packing import lattice
from fdcoupling.dem.walls import Cylinder, Plane, Walls
from fdcoupling.fluid import Outflow, ProjectionSolver, Slip, Velocity
from fdcoupling.verify.beds import BandGradient
from fdcoupling.verify.report import CaseResult, Metric, cores, write_csv

__all__ = ["ergun_packed_bed", "ergun_pressure_drop", "layer_fractions",
           "layered_ergun_pressure_drop", "plot_pressure_drop", "wen_yu_minimum_fluidisation"]

DIAMETER, PARTICLE_DENSITY = 1e-3, 2000.0
FLUID_DENSITY, KINEMATIC_VISCOSITY = 10.0, 1.5e-4
GRAVITY = 9.81
MATERIAL = Material(young=5e6, poisson=0.45, restitution=0.3, friction=0.5)
HEIGHT = 0.0553
#: the bed's floor: the inlet
PLATE = 0.0
#: the superficial velocity the ramp starts at
U_START = 0.002
#: CFDEM's (``voidFractionModel divided``): each sphere's volume to the cells it cuts
COARSE_GRAINING = "divided-volume"
#: the layers in which the bed's measured fluid fraction enters Ergun's law: a diameter, the
#: scale of a packing's porosity (thinner layers resolve the ordering next to the plate,
#: which the law does not describe)
LAYER = DIAMETER
#: per level: column radius, particles, fluid cell size, fluid step, the superficial
#: velocity the ramp ends at, its plateaus, the steps each is held (the last three
#: sampled) and the steps the last is held (its second half averaged)
_LEVELS = {"quick": (0.008, 3000, 0.002, 1e-3, 0.03, 6, 15, 30),
           "full": (0.01385, 10000, 0.002, 1e-3, 0.025, 12, 30, 300)}


def ergun_pressure_drop(velocity, eps: float, length: float) -> np.ndarray:
    """Ergun's pressure drop over a bed of ``length`` at superficial ``velocity``."""
    mu = FLUID_DENSITY * KINEMATIC_VISCOSITY
    u = np.asarray(velocity, dtype=float)
    return length * (150.0 * mu * u * (1 - eps) ** 2 / (eps**3 * DIAMETER**2)
                     + 1.75 * FLUID_DENSITY * u**2 * (1 - eps) / (eps**3 * DIAMETER))


def layer_fractions(x: np.ndarray, radius: float, layer: float = LAYER
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The bed's fluid fraction in horizontal layers of thickness ``layer`` from the plate
    to the top of its highest sphere (the last layer thinner): the spheres' exact volume
    between each layer's planes (spherical caps) over the column's. Returns the layers'
    edges and fractions."""
    r = DIAMETER / 2
    z = x[:, 2] - PLATE
    top = float(z.max()) + r
    edges = np.append(np.arange(0.0, top - 1e-9 * layer, layer), top)
    cap = np.clip(edges[:, None] - (z[None, :] - r), 0.0, 2 * r)  # below each plane
    below = np.sum(math.pi * cap**2 * (3 * r - cap) / 3, axis=1)
    return edges, 1.0 - np.diff(below) / (math.pi * radius**2 * np.diff(edges))


def layered_ergun_pressure_drop(velocity, edges: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """Ergun's pressure drop summed over the bed's layers, each at its own fluid fraction
    (:func:`layer_fractions`)."""
    u = np.atleast_1d(np.asarray(velocity, dtype=float))
    return np.sum(ergun_pressure_drop(u[:, None], eps[None, :], np.diff(edges)[None, :]),
                  axis=1)


def plot_pressure_drop(out: Path, velocity, dp, edges, layers, eps: float, length: float,
                       weight: float) -> None:
    """The plateaus' pressure drop against the superficial velocity, with Ergun over the
    bed's layers, Ergun for the homogeneous bed and the bed's weight
    (``ergun_packed_bed.png``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    u = np.linspace(0.0, float(np.max(velocity)), 200)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(1e3 * u, layered_ergun_pressure_drop(u, edges, layers), "--",
            label="Ergun over the bed's layers")
    ax.plot(1e3 * u, ergun_pressure_drop(u, eps, length), ":",
            label=f"Ergun, homogeneous (eps {eps:.3f}, L {1e3 * length:.1f} mm)")
    ax.axhline(weight, color="k", lw=0.8, label="bed weight")
    ax.plot(1e3 * np.asarray(velocity), dp, "o", ms=4, label="fdcoupling (plateaus)")
    ax.set(xlabel="superficial velocity U (mm/s)", ylabel="pressure drop (Pa)",
           ylim=(0, 1.4 * weight))
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "ergun_packed_bed.png", dpi=120)
    plt.close(fig)


def wen_yu_minimum_fluidisation() -> float:
    """U_mf of Wen & Yu (1966)."""
    mu = FLUID_DENSITY * KINEMATIC_VISCOSITY
    archimedes = (FLUID_DENSITY * (PARTICLE_DENSITY - FLUID_DENSITY) * GRAVITY
                  * DIAMETER**3 / mu**2)
    reynolds = math.sqrt(33.7**2 + 0.0408 * archimedes) - 33.7
    return reynolds * mu / (FLUID_DENSITY * DIAMETER)


def _settled_bed(radius: float, n: int) -> DEM:
    """``n`` spheres poured into the column and settled on the plate (DEM only)."""
    r = DIAMETER / 2
    # a jittered cubic lattice (solid fraction 0.34) above the plate, inside the cylinder
    spacing = 1.15 * DIAMETER
    side = radius - r
    inside = side - 0.1 * DIAMETER
    height = n * spacing**3 / (0.9 * math.pi * inside**2)
    x = lattice((-side - r, -side - r, PLATE), (side + r, side + r, PLATE + height), spacing)
    x = x[np.hypot(x[:, 0], x[:, 1]) <= inside]
    x = x[np.argsort(x[:, 2], kind="stable")][:n]
    if len(x) < n or x[:, 2].max() + r > HEIGHT:
        raise RuntimeError(f"ergun-packed-bed: {n} particles do not fit the column")
    x += np.random.default_rng(5).uniform(-0.07, 0.07, x.shape) * DIAMETER
    walls = Walls(planes=[Plane((0, 0, PLATE), (0, 0, 1)), Plane((0, 0, HEIGHT), (0, 0, -1))],
                  cylinders=[Cylinder((0, 0, 0), (0, 0, 1), radius)])
    # the packing is the case's input: settled on one thread in the order placed, so that
    # the DEM's speed knobs (its sort in space, threads: other summation orders) do not
    # change which packing is judged; six packings of this lattice were 1.6-5.0 % from
    # Ergun's pressure drop (docs/verification.md)
    dem = DEM(Particles.create(x, r, PARTICLE_DENSITY), [MATERIAL], walls=walls,
              gravity=(0.0, 0.0, -GRAVITY), fluid_density=FLUID_DENSITY, threads=1,
              sort_interval=0)
    fall = math.sqrt(2 * (x[:, 2].max() - PLATE) / GRAVITY)
    dem.run(int((fall + 0.1) / dem.dt))
    return dem


def _bed_fraction(x: np.ndarray, radius: float) -> tuple[float, float, float]:
    """The fluid fraction of the bed's middle (centres between 20 % and 80 % of the
    highest), the bed height that holds all particles at that fraction, and the top of
    the highest particle."""
    z = x[:, 2] - PLATE
    top = float(z.max()) + DIAMETER / 2
    volume = math.pi * DIAMETER**3 / 6
    area = math.pi * radius**2
    middle = np.count_nonzero((z > 0.2 * top) & (z < 0.8 * top))
    eps = 1.0 - middle * volume / (area * 0.6 * top)
    return eps, len(x) * volume / (area * (1.0 - eps)), top


def ergun_packed_bed(comm: MPI.Comm, level: str = "quick", out: Path | None = None
                     ) -> CaseResult:
    """Pressure drop against Ergun below U_mf and the bed weight above it."""
    radius, n, h, dt, u_end, plateaus, hold, final_hold = _LEVELS[level]
    dem = _settled_bed(radius, n)
    eps, length, top = _bed_fraction(dem.particles.x, radius)
    edges, layers = layer_fractions(dem.particles.x, radius)
    domain = meshing.tube(comm, radius, HEIGHT, h)
    ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags)
    # the faceted cross-section of the mesh (a few % under pi R^2 on coarse meshes)
    area = comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(
        1.0 * ds(domain.facet_tag("inlet")))), op=MPI.SUM)
    weight = n * (PARTICLE_DENSITY - FLUID_DENSITY) * math.pi * DIAMETER**3 / 6 * GRAVITY / area
    u_mf = brentq(lambda u: float(layered_ergun_pressure_drop(u, edges, layers)[0]) - weight,
                  1e-6, 1.0)

    fields = PhaseFields(domain.mesh, DIAMETER, coarse_graining=COARSE_GRAINING)
    speed = [U_START]
    inlet = Velocity("inlet", lambda x, t: np.vstack([np.zeros((2, x.shape[1])),
                                                      np.full(x.shape[1], speed[0])]))
    solver = ProjectionSolver(domain, [inlet, Slip("wall"), Outflow("outlet")],
                              density=FLUID_DENSITY,
                              viscosity=FLUID_DENSITY * KINEMATIC_VISCOSITY, dt=dt,
                              elements="P1/P1", volume_averaging=fields.volume_averaging,
                              petsc_options_prefix="fdc_ergun_")
    step = UnresolvedStep(solver, dem, fields, drag="gidaspow")
    p_in = dolfinx.fem.form(solver.p * ds(domain.facet_tag("inlet")))
    band = BandGradient(domain.mesh, solver.p)
    low, high = PLATE + 0.2 * top, PLATE + 0.8 * top
    # the superficial velocity that reaches the bed (the no-slip rim of the inlet takes a
    # share of the prescribed one on a coarse mesh): the flux through the outlet
    flux = dolfinx.fem.form(fields.fraction * solver.u[2] * ds(domain.facet_tag("outlet")))
    rows, history = [], []
    speeds = np.linspace(U_START, u_end, plateaus)
    for k, superficial in enumerate(speeds):
        speed[0] = superficial / eps
        # the last plateau is held until the expanding bed has shed its start-up (the
        # pressure overshoot of a bed lifted against its wall friction)
        for _ in range(hold if k < len(speeds) - 1 else final_hold):
            step.step()
            dp, q = (comm.allreduce(dolfinx.fem.assemble_scalar(f), op=MPI.SUM) / area
                     for f in (p_in, flux))
            history.append((solver.t, q, dp, float(np.mean(dem.particles.x[:, 2])), speed[0],
                            -band(low, high)))
        rows.append(np.mean(history[-3:], axis=0))
    fluidised = np.array(history[-final_hold // 2:])
    rows = np.array(rows)
    u, dp, slope = rows[:, 1], rows[:, 2], rows[:, 5]
    below = u < 0.8 * u_mf
    ergun = layered_ergun_pressure_drop(u, edges, layers)
    homogeneous = ergun_pressure_drop(u, eps, length)
    full = level == "full"

    def worst(ratio):  # the signed error of largest size over the packed-bed plateaus
        errors = ratio[below] - 1.0
        return float(errors[np.argmax(np.abs(errors))]) if len(errors) else math.nan

    metrics = {
        "dp_ergun_error": Metric(abs(worst(dp / ergun)), tolerance=0.05, mode="max"),
        "dp_ergun_signed_error": Metric(worst(dp / ergun), mode="info"),
        # the bed taken as homogeneous at its middle's fraction (its looser layer on the
        # plate and its top counted as the middle: Ergun's drop 6.6 % higher)
        "dp_ergun_homogeneous_error": Metric(worst(dp / homogeneous), mode="info"),
        # inside the bed (centres between 20 and 80 % of its height), as pressure taps in
        # a bed's middle measure it, against Ergun at the middle's fraction
        "dp_slope_ergun_error": Metric(worst(slope * length / homogeneous), mode="info"),
        "fluid_fraction": Metric(eps, mode="info"),
        "bed_height": Metric(length, mode="info", unit="m"),
        "u_mf_ergun": Metric(u_mf, mode="info", unit="m/s"),
        "u_mf_wen_yu": Metric(wen_yu_minimum_fluidisation(), mode="info", unit="m/s"),
    }
    # the quick column (R = 8 d) lifts its bed as a plug rubbing the wall, in plateaus too
    # short to settle: there the weight and U_mf are reported, not checked
    judged = {} if full else {"mode": "info"}
    # U_mf as experiments define it: where the packed bed's line (Ergun's shape scaled to
    # the measured points below) meets the fluidised plateau (nan without samples on both
    # sides: fails)
    above = bool(fluidised[:, 1].min() > 1.25 * u_mf)
    plateau = float(np.mean(fluidised[:, 2])) if above else math.nan
    metrics["dp_over_weight"] = Metric(plateau, weight, **({"tolerance": 0.03} | judged))
    u_mf_measured = math.nan
    if np.any(below) and np.isfinite(plateau):
        scale = float(np.mean(dp[below] / ergun[below]))
        u_mf_measured = brentq(lambda v: scale * float(layered_ergun_pressure_drop(
            v, edges, layers)[0]) - plateau, 1e-6, 1.0)
    metrics["u_mf"] = Metric(u_mf_measured, u_mf, **({"tolerance": 0.10} | judged),
                             unit="m/s")
    write_csv(comm, out, "ergun_packed_bed.csv", np.column_stack([rows, ergun, homogeneous]),
              "t,U,dp,mean_height,U_inlet,dpdz_middle,dp_ergun,dp_ergun_homogeneous")
    write_csv(comm, out, "ergun_packed_bed_layers.csv",
              np.column_stack([edges[:-1], edges[1:], layers]), "z_low,z_high,fluid_fraction")
    write_csv(comm, out, "ergun_packed_bed_history.csv", history,
              "t,U,dp,mean_height,U_inlet,dpdz_middle")
    if out is not None and comm.rank == 0:
        plot_pressure_drop(Path(out), u, dp, edges, layers, eps, length, weight)
    times = step.times
    wall = times.dem + times.fluid + times.forcing
    metrics["core_s_per_simulated_s"] = Metric(wall * cores(comm, dem) / solver.t, mode="info",
                                               unit="s/s")
    for part, share in times.shares().items():
        metrics[f"share_{part}"] = Metric(share, mode="info")
    notes = {"particles": n, "bed_weight_Pa": weight, "samples_below": int(below.sum()),
             "fluidised_superficial_velocity": float(fluidised[:, 1].mean())}
    return CaseResult(metrics, solver.num_dofs, notes)
