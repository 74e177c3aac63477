# SPDX-License-Identifier: MIT
"""What the measured trade says about a scene: ``fdcoupling check --target-error``.

The model: the drag error of a resolved particle falls as C (d/h)^-p with the cells per
diameter d/h, and the cost of a run grows as (d/h)^q; C, p and q are fitted to the
baseline runs of ``fdcoupling study tradeoff`` (stokes-drag-2d for 2D scenes,
stokes-drag-3d for 3D) and shipped in ``data/tradeoff_fit.toml`` with the date of the
study. For moving particles a time-step term is added: the settling sphere's u_max error
grows by ``slope`` dt / tau (tau = rho_p d^2 / 18 mu), fitted to ten Cate E1 at one
resolution and several dt (the ``[time-step]`` table). The stability warnings are the
measured limits of ``fdcoupling study stability`` and of the verification cases (docs:
Accuracy and cost).

Unresolved scenes get the measured error of the coupling itself (a sphere's terminal
velocity against its closure's force balance, by coarse-graining method and d/h:
``data/unresolved_accuracy.toml``); the closure's own error against experiments is a
property of the correlation and is stated beside it, not predicted.
"""

from __future__ import annotations

import numpy as np

from fdcoupling.coupling.base import MIN_CELLS_PER_DIAMETER, SMOOTH_COARSE_GRAININGS
from fdcoupling.data import load_toml

__all__ = ["advise", "load_fit", "nominal_h", "parse_target"]

def nominal_h(domain: dict) -> float:
    """The finest mesh size a scene asks for (as the study's d/h counts it)."""
    sizes = [domain["h"]] if domain["h"] is not None else []
    if domain["n"] is not None and domain["lower"] is not None:
        sizes.append(min((u - lo) / k for lo, u, k in
                         zip(domain["lower"], domain["upper"], domain["n"], strict=True)))
    sizes += [r["h"] for r in domain["refine"]]
    if domain["refine_path"] is not None:
        sizes.append(domain["refine_path"]["h"])
    if domain.get("h_cylinder") is not None:
        sizes.append(domain["h_cylinder"])
    return min(sizes) if sizes else float("nan")


def load_fit() -> dict:
    """The fitted model (``data/tradeoff_fit.toml``)."""
    return load_toml("tradeoff_fit.toml")


def parse_target(text: str) -> float:
    """``"5%"`` or ``"0.05"`` -> 0.05."""
    from fdcoupling.errors import InputError

    try:
        value = float(text[:-1]) / 100 if text.endswith("%") else float(text)
    except ValueError:
        raise InputError(f"--target-error: expected a number or a percentage (5%), got "
                         f"{text!r}") from None
    if not 0 < value < 1:
        raise InputError(f"--target-error: must lie between 0 and 100 %, got {text!r}")
    return value


def advise(sim, target: float) -> list[str]:
    """Lines of advice for the planned simulation ``sim`` and a target drag error."""
    plan = sim.plan()
    scene = sim.scene
    lines = []
    if sim.particles is None or not scene.has_fluid:
        return ["no resolved particles in a fluid: the target error applies to nothing here"]
    if plan.mode == "unresolved":
        return _unresolved(sim, target)
    if plan.mode == "hybrid":
        lines.append("hybrid: the target error is the resolved particles' drag error; the "
                     "unresolved ones' accuracy is their closure's")
    fit = load_fit()
    case = "stokes-drag-2d" if plan.dim == 2 else "stokes-drag-3d"
    model = fit[case]
    c, p, q = model["error_C"], model["error_order"], model["cost_exponent"]
    radius = (sim.particles.radius[plan.resolved] if plan.mode == "hybrid"
              else sim.particles.radius)
    d = 2 * float(radius.min())
    now = d / nominal_h(scene.data["domain"])
    needed = max((c / target) ** (1.0 / p), MIN_CELLS_PER_DIAMETER)
    lines.append(f"model ({case}, fitted {model['date']} on d/h = {model['d_over_h']}): drag "
                 f"error = {c:.3g} (d/h)^-{p:.2f}, cost ~ (d/h)^{q:.2f}")
    lines.append(f"this scene: d/h = {now:.3g} (its finest mesh size h) -> predicted drag "
                 f"error {c * now**-p:.2%}")
    lo, hi = min(model["d_over_h"]), max(model["d_over_h"])
    beyond = "" if lo <= needed <= hi else (f" (outside the measured range {lo}-{hi}: an "
                                            "extrapolation)")
    floor = (" (the smallest the forcing accepts)" if needed == MIN_CELLS_PER_DIAMETER
             else "")
    if needed <= now:
        lines.append(f"target {target:.1%}: met; the cheapest resolution for it is d/h = "
                     f"{needed:.3g}{floor} (h = {d / needed:.3g} m near the particles), about "
                     f"{(needed / now) ** q:.2g} x this scene's cost{beyond}")
    else:
        lines.append(f"target {target:.1%}: needs d/h = {needed:.3g}: set the refined h to "
                     f"{d / needed:.3g} m (domain.refine_path.h or domain.refine[].h), about "
                     f"{(needed / now) ** q:.2g} x this scene's cost{beyond}")
    lines += _time_step(sim, fit.get("time-step"), target)
    lines += warnings(sim)
    return lines


def _unresolved(sim, target: float) -> list[str]:
    """The coupling's measured error for this scene's method and d/h, and what meets the
    target."""
    from fdcoupling.coupling.unresolved.fields import equivalent_cell_size

    coupling = sim.scene.data["coupling"]
    method = coupling["coarse_graining"]
    d = 2 * float(sim.particles.radius.max())
    now = d / equivalent_cell_size(sim.plan().domain.mesh)
    tables = load_toml("unresolved_accuracy.toml")
    single, mapped = tables["single-particle-unresolved"], tables["stability-map"]
    table = single if method in single else mapped
    sizes = np.asarray(table["d_over_h"], float)
    errors = np.abs(np.asarray(table[method], float))
    # the error at this d/h: interpolated in log d/h inside the measured range, the
    # nearest measurement outside it (said so)
    error = float(np.interp(np.log(now), np.log(sizes), errors))
    source = ("single-particle-unresolved" if table is single else "the stability map")
    inside = sizes.min() <= now <= sizes.max()
    lines = [f"unresolved ({source}, measured {table['date']} on d/h = "
             f"{', '.join(f'{s:g}' for s in sizes)}, b = {table['bandwidth_diameters']:g} d "
             f"for the smooth methods): the coupling's own error, a sphere's terminal "
             f"velocity against its closure's force balance",
             f"this scene: {method}, d/h = {now:.3g} -> about {error:.2%}"
             + ("" if inside else " (outside the measured range: the nearest measurement)")]
    floor = float(np.max(np.abs(single["diffusion"])))
    if error <= target:
        lines.append(f"target {target:.1%}: met by the coupling")
    elif method not in SMOOTH_COARSE_GRAININGS:
        lines.append(f"target {target:.1%}: not met: {method} puts a particle's volume into "
                     "cells smaller than it; set coupling.coarse_graining = \"diffusion\" "
                     f"(within {floor:.2%} from d/h = 0.1 to 1.5) or coarsen the mesh")
    else:
        lines.append(f"target {target:.1%}: below what was measured for the coupling "
                     f"(diffusion: {floor:.2%} at every d/h from 0.1 to 1.5)")
    lines.append(f"the drag closure ({coupling['drag']}) adds its own error against "
                 "experiments, which this does not predict (measured here: Di Felice 2-5 % "
                 "above Richardson-Zaki in hindered settling; the beds in "
                 "docs/verification.md)")
    return lines


def _time_step(sim, model: dict | None, target: float) -> list[str]:
    """The time-step part of the error of moving particles, and the dt for the target."""
    steps = sim.plan().steps
    if model is None or sim.fixed is None or sim.fixed.all() or not steps.tau:
        return []
    slope, ratio = model["slope"], steps.dt / steps.tau
    lines = [f"time step ({model['case']}, fitted {model['date']} at d/h = "
             f"{model['d_over_h']:g}, dt / tau = {model['dt_over_tau']}): the error of a "
             f"moving particle grows by {slope:.3g} dt / tau; this scene: dt / tau = "
             f"{ratio:.3g} -> about {slope * ratio:.2%} more"]
    # half of the target for the time step, half for the resolution
    dt_needed = 0.5 * target / slope * steps.tau
    lo, hi = min(model["dt_over_tau"]), max(model["dt_over_tau"])
    beyond = ("" if lo <= dt_needed / steps.tau <= hi
              else f" (outside the measured dt / tau = {lo:.3g}-{hi:.3g}: an extrapolation)")
    if dt_needed < steps.dt:
        lines.append(f"target {target:.1%}: keep the time-step part below half of it: set "
                     f"numerics.dt <= {dt_needed:.3g} s (dt / tau <= "
                     f"{dt_needed / steps.tau:.3g}), about {steps.dt / dt_needed:.2g} x this "
                     f"scene's steps{beyond}")
    else:
        lines.append(f"target {target:.1%}: the time step is fine (dt <= {dt_needed:.3g} s keeps "
                     "its part below half the target)")
    return lines


def warnings(sim) -> list[str]:
    """The scene's settings that lie where the measured map says unstable or inaccurate."""
    plan = sim.plan()
    out = []
    steps = plan.steps
    if sim.particles is None or sim.fixed is None or sim.fixed.all() or not sim.scene.has_fluid:
        return out
    ratio = float(sim.particles.density.min()) / sim.scene.data["fluid"]["density"]
    vm = getattr(sim, "virtual_mass", None)
    if vm is not None and ratio < 1.0 and vm < 1.0 / ratio**2:
        out.append(f"warning: density ratio {ratio:.3g} with virtual mass {vm:.3g} < 1/r^2 = "
                   f"{1 / ratio**2:.3g}: unstable in the map (r = 0.5 oscillated with 2 and 3)")
    if steps.tau is not None and steps.dt > 0.5 * steps.tau:
        out.append(f"warning: dt = {steps.dt:.3g} s > tau / 2 = {0.5 * steps.tau:.3g} s: at "
                   "dt = tau the map's disk (r = 2, Ga = 1) oscillated")
    if steps.dt_viscous is not None and steps.dt > steps.dt_viscous:
        out.append("warning: nu dt / h^2 > 10: inaccurate in the map (terminal velocity +42 % "
                   "at 43)")
    if steps.dt_cfl is not None and steps.velocity_scale:
        cfl = steps.dt * steps.velocity_scale / steps.h_min
        if cfl > 1.0:
            out.append(f"warning: estimated CFL {cfl:.2g} > 1: the semi-implicit scheme is "
                       "stable there but wrong for unsteady flow (DFG 2D-2: C_D,max 5 for 3.23)")
    if sim.scene.data["numerics"]["implicit_drag"] == 0.0:
        out.append("warning: numerics.implicit_drag = 0 (explicit particle update): a disk "
                   "released 0.02 d from a wall oscillated with a growing amplitude, and "
                   "r = 1.1 at Ga = 1 was unstable")
    if not out:
        out.append("no setting of this scene lies in an unstable or inaccurate region of the "
                   "measured map")
    return out
