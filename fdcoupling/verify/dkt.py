# SPDX-License-Identifier: MIT
"""Drafting, kissing and tumbling of two disks (Glowinski, Pan, Hesla, Joseph & Périaux 2001,
J. Comput. Phys. 169:363; after Fortes, Joseph & Lundgren 1987).

Channel (0, 2) x (0, 8) cm, disks d = 0.2 cm, rho_p = 1.01 g/cm^3, fluid rho = 1 g/cm^3,
nu = 0.01 cm^2/s, g = 981 cm/s^2 (cgs, as in the paper), released at rest at (0.999, 7.2)
and (1, 6.8): the upper disk falls in the wake of the lower one (drafting), catches it up
(kissing) and the pair turns over (tumbling). The case reports when they kiss (gap below
5 % of d) and tumble (the upper disk passes below the lower one) and plots both tracks;
it passes when the three happen, in that order, within t_end.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.coupling.base import COUPLING_ITERATIONS, COUPLING_TOLERANCE
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["adaptive_scene", "analyse", "dkt_2d", "dkt_scene", "plot_tracks", "run_scene"]

D = 0.2


def dkt_scene(d_over_h: float = 8.0, t_end: float = 0.6, *,
              coupling_iterations: int = COUPLING_ITERATIONS,
              coupling_tolerance: float = COUPLING_TOLERANCE) -> dict:
    """The DKT scene (the layout of ``demos/scenes/dkt_2d.toml``), strongly coupled where
    ``coupling_iterations`` > 1."""
    h = D / d_over_h
    return {
        "gravity": [0.0, -981.0],
        "scene": {"description": "DKT of two disks, Glowinski et al. 2001 (cgs units)"},
        "domain": {"builder": "box", "lower": [0.0, 0.0], "upper": [2.0, 8.0], "h": 4 * h,
                   "refine_path": {"start": [1.0, 7.5], "end": [1.0, 3.0], "radius": 0.8,
                                   "h": h, "transition": 0.3}},
        "fluid": {"density": 1.0, "viscosity": 0.01},
        "materials": {"disk": {"young": 1e5, "poisson": 0.3, "restitution": 0.5,
                               "friction": 0.1}},
        "particles": [{"radius": D / 2, "density": 1.01,
                       "positions": [[0.999, 7.2], [1.0, 6.8]]}],
        # the runner's defaults (virtual mass 1, implicit drag 1); until the inner fluid's
        # momentum change was taken on fixed points the pair needed virtual mass 2 and an
        # explicit update
        "numerics": {"t_end": t_end, "coupling_iterations": coupling_iterations,
                     "coupling_tolerance": coupling_tolerance},
        "output": {"fields_every": 0.02, "checkpoint_every": 0.0},
    }


def analyse(track: np.ndarray) -> dict:
    """Kiss and tumble times from a track (rows t, id, x, y, ... of tracks.csv)."""
    t = np.unique(track[:, 0])
    upper = track[track[:, 1] == 0]
    lower = track[track[:, 1] == 1]
    n = min(len(upper), len(lower))
    upper, lower, t = upper[:n], lower[:n], t[:n]
    gap = np.hypot(upper[:, 2] - lower[:, 2], upper[:, 3] - lower[:, 3]) - D
    kissed = np.nonzero(gap < 0.05 * D)[0]
    tumbled = np.nonzero(upper[:, 3] < lower[:, 3])[0]
    # drafting: before the kiss the trailing (upper) disk falls faster than the leading one
    before = slice(1, kissed[0] if len(kissed) else n)
    drafting = bool(np.mean(-upper[before, 6]) > np.mean(-lower[before, 6]))
    return {"t_kiss": float(t[kissed[0]]) if len(kissed) else None,
            "t_tumble": float(t[tumbled[0]]) if len(tumbled) else None,
            "min_gap_over_d": float(gap.min() / D), "drafting": drafting}


def plot_tracks(out: Path, track: np.ndarray, result: dict) -> None:
    """Both trajectories (x, y) and the vertical positions against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(7, 4.5))
    for pid, name in ((0, "upper at start"), (1, "lower at start")):
        rows = track[track[:, 1] == pid]
        ax[0].plot(rows[:, 2], rows[:, 3], label=name)
        ax[1].plot(rows[:, 0], rows[:, 3], label=name)
    for key, style in (("t_kiss", "--"), ("t_tumble", ":")):
        if result[key] is not None:
            ax[1].axvline(result[key], ls=style, c="k", lw=0.8, label=key.removeprefix("t_"))
    ax[0].set(xlabel="x (cm)", ylabel="y (cm)", xlim=(0, 2), aspect="equal")
    ax[1].set(xlabel="t (s)", ylabel="y (cm)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "dkt_2d_trajectories.png", dpi=120)
    plt.close(fig)


#: level -> (d/h, t_end)
_LEVELS = {"quick": (5.0, 2.6), "full": (10.0, 3.0)}


def run_scene(comm: MPI.Comm, doc: dict, name: str) -> tuple[np.ndarray, dict, str | None]:
    """Run a DKT scene; its track, summary (what is known on a failure) and the failure."""
    from fdcoupling.errors import SimulationError
    from fdcoupling.scene import Scene, Simulation

    failure = None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(comm.bcast(tmp if comm.rank == 0 else None))
        sim = Simulation(Scene.from_dict(doc, name), comm, out=folder, quiet=True)
        try:
            summary = sim.run()
        except SimulationError as err:  # report what happened up to the failure
            failure = str(err)
            summary = {"core_s": float("nan"), "dofs": sim.plan().dofs, "dt": sim.plan().steps.dt,
                       "steps": sim.steps_done}
        summary["remeshes"] = sim.following.remeshes if sim.following is not None else 0
        summary["remesh_s"] = sim.coupled.times.remesh if sim.coupled is not None else 0.0
        track = (np.loadtxt(folder / "tracks.csv", delimiter=",", skiprows=1, ndmin=2)
                 if comm.rank == 0 else None)
    return comm.bcast(track, root=0), summary, failure


def _passes(summary: dict) -> float:
    """Fluid passes per step: 1 partitioned."""
    return summary.get("strong_coupling", {}).get("passes_per_step", 1.0)


def _quiet_output(doc: dict) -> dict:
    doc["output"] = {"fields_every": 0.0, "particles_every": 0.0, "checkpoint_every": 0.0,
                     "plots": False}
    return doc


def dkt_2d(comm: MPI.Comm, level: str = "quick", out: Path | None = None,
           coupling_iterations: int = COUPLING_ITERATIONS,
           coupling_tolerance: float = COUPLING_TOLERANCE) -> CaseResult:
    """Drafting, kissing and tumbling happen in that order; their times are reported
    (``coupling_iterations`` > 1: each step strongly coupled)."""
    d_over_h, t_end = _LEVELS[level]
    doc = dkt_scene(d_over_h, t_end, coupling_iterations=coupling_iterations,
                    coupling_tolerance=coupling_tolerance)
    track, summary, failure = run_scene(comm, _quiet_output(doc), "dkt-2d")
    result = analyse(track)
    order = (result["drafting"] and result["t_kiss"] is not None
             and result["t_tumble"] is not None and result["t_kiss"] < result["t_tumble"])
    metrics = {
        "dkt_in_order": Metric(float(order), 1.0, 0.0, mode="abs"),
        # the run must also reach t_end (the coupling of touching disks can blow up)
        "t_reached": Metric(float(track[-1, 0]), [t_end * (1 - 1e-9), 2 * t_end], mode="range",
                            unit="s"),
        "t_kiss": Metric(result["t_kiss"] if result["t_kiss"] is not None else float("nan"),
                         mode="info", unit="s"),
        "t_tumble": Metric(result["t_tumble"] if result["t_tumble"] is not None
                           else float("nan"), mode="info", unit="s"),
        "min_gap_over_d": Metric(result["min_gap_over_d"], mode="info"),
        "d_over_h": Metric(d_over_h, mode="info"),
        "coupling_lag": Metric(summary.get("coupling_lag", {}).get("median", float("nan")),
                               mode="info"),
        "passes_per_step": Metric(_passes(summary), mode="info"),
        "core_seconds": Metric(summary["core_s"], mode="info", unit="s"),
    }
    if out is not None and comm.rank == 0:
        plot_tracks(Path(out), track, result)
    notes = {"t_end": t_end, "dt": summary["dt"], "steps": summary["steps"]}
    if failure:
        notes["failure"] = failure
    return CaseResult(metrics, summary["dofs"], notes)


#: level -> (d/h, t_end) of the static-against-dynamic comparison (the quick level stops
#: after the kiss, at 1.29 s and 1.31 s)
_ADAPTIVE_LEVELS = {"quick": (5.0, 1.45), "full": (10.0, 3.0)}
#: the dynamic run's base mesh: this many times the refined size, the static mesh's
#: background (4 h), so that the two meshes differ only in where they are fine (and, where
#: the mesh is re-made by bisection, two bisections of gmsh's triangles reach h exactly)
_BASE_FACTOR = 4.0
#: level -> the largest kiss and tumble time differences, in time steps: the issue's one
#: step at the full level; two at the quick level (d/h = 5, coarse far from the disks,
#: where the dynamic mesh made anew by gmsh kisses one step early: docs/verification.md),
#: which ends before the tumble
_ADAPTIVE_TOLERANCE = {"quick": (2.0, None), "full": (1.0, 1.0)}


def adaptive_scene(d_over_h: float, t_end: float, dt: float | None, **coupling) -> dict:
    """The DKT scene on a coarse base mesh refined around the disks as they move (``dt``
    None: the runner's CFL step; ``coupling``: :func:`dkt_scene`'s)."""
    doc = _quiet_output(dkt_scene(d_over_h, t_end, **coupling))
    domain = doc["domain"]
    del domain["refine_path"]
    domain["h"] = _BASE_FACTOR * D / d_over_h
    domain["adapt"] = {"cells_per_diameter": d_over_h}
    if dt is not None:
        doc["numerics"]["dt"] = dt
    return doc


def dkt_2d_adaptive(comm: MPI.Comm, level: str = "quick", out: Path | None = None,
                    coupling_iterations: int = COUPLING_ITERATIONS,
                    coupling_tolerance: float = COUPLING_TOLERANCE) -> CaseResult:
    """The DKT on the static path-refined mesh and with dynamic refinement at the same d/h
    and time step: the full level's kiss and tumble times must agree within a time step
    (the quick level's kiss within six); the dofs and core-seconds of both are reported."""
    d_over_h, t_end = _ADAPTIVE_LEVELS[level]
    coupling = {"coupling_iterations": coupling_iterations,
                "coupling_tolerance": coupling_tolerance}
    runs = {"static": run_scene(comm, _quiet_output(dkt_scene(d_over_h, t_end, **coupling)),
                                "dkt-2d-static")}
    dt = runs["static"][1]["dt"]  # its CFL step, given to the dynamic run
    runs["dynamic"] = run_scene(comm, adaptive_scene(d_over_h, t_end, dt, **coupling),
                                "dkt-2d-dynamic")
    results = {k: analyse(track) for k, (track, _, _) in runs.items()}
    metrics = {}
    for key, steps in zip(("t_kiss", "t_tumble"), _ADAPTIVE_TOLERANCE[level], strict=True):
        a, b = (results[k][key] for k in ("static", "dynamic"))
        both = a is not None and b is not None
        difference = abs(b - a) if both else float("nan")
        metrics[f"{key}_difference"] = (
            Metric(difference, 0.0, steps * dt * (1 + 1e-9), mode="abs", unit="s")
            if steps is not None else Metric(difference, mode="info", unit="s"))
        for k in ("static", "dynamic"):
            value = results[k][key]
            metrics[f"{key}_{k}"] = Metric(value if value is not None else float("nan"),
                                           mode="info", unit="s")
    for k, (track, summary, _) in runs.items():
        metrics[f"t_reached_{k}"] = Metric(float(track[-1, 0]), [t_end * (1 - 1e-9),
                                                                 2 * t_end], mode="range",
                                           unit="s")
        metrics[f"dofs_{k}"] = Metric(float(summary["dofs"]), mode="info")
        metrics[f"core_seconds_{k}"] = Metric(summary["core_s"], mode="info", unit="s")
        metrics[f"passes_per_step_{k}"] = Metric(_passes(summary), mode="info")
    metrics["remeshes"] = Metric(float(runs["dynamic"][1]["remeshes"]), mode="info")
    metrics["remesh_seconds"] = Metric(runs["dynamic"][1]["remesh_s"], mode="info", unit="s")
    metrics["d_over_h"] = Metric(d_over_h, mode="info")
    if out is not None and comm.rank == 0:
        plot_tracks(Path(out), runs["dynamic"][0], results["dynamic"])
    notes = {"t_end": t_end, "dt": dt, "base_h": _BASE_FACTOR * D / d_over_h}
    for k, (_, _, failure) in runs.items():
        if failure:
            notes[f"failure_{k}"] = failure
    return CaseResult(metrics, runs["dynamic"][1]["dofs"], notes)
