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
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["analyse", "dkt_2d", "dkt_scene", "plot_tracks"]

D = 0.2


def dkt_scene(d_over_h: float = 8.0, t_end: float = 0.6) -> dict:
    """The DKT scene (the layout of ``demos/scenes/dkt_2d.toml``)."""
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
        "numerics": {"t_end": t_end},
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


def dkt_2d(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Drafting, kissing and tumbling happen in that order; their times are reported."""
    from fdcoupling.scene import Scene, Simulation

    d_over_h, t_end = _LEVELS[level]
    doc = dkt_scene(d_over_h, t_end)
    doc["output"] = {"fields_every": 0.0, "particles_every": 0.0, "checkpoint_every": 0.0,
                     "plots": False}
    from fdcoupling.errors import SimulationError

    failure = None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(comm.bcast(tmp if comm.rank == 0 else None))
        sim = Simulation(Scene.from_dict(doc, "dkt-2d"), comm, out=folder, quiet=True)
        try:
            summary = sim.run()
        except SimulationError as err:  # report what happened up to the failure
            failure = str(err)
            summary = {"core_s": float("nan"), "dofs": sim.plan().dofs, "dt": sim.plan().steps.dt,
                       "steps": sim.steps_done}
        track = (np.loadtxt(folder / "tracks.csv", delimiter=",", skiprows=1, ndmin=2)
                 if comm.rank == 0 else None)
    track = comm.bcast(track, root=0)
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
        "core_seconds": Metric(summary["core_s"], mode="info", unit="s"),
    }
    if out is not None and comm.rank == 0:
        plot_tracks(Path(out), track, result)
    notes = {"t_end": t_end, "dt": summary["dt"], "steps": summary["steps"]}
    if failure:
        notes["failure"] = failure
    return CaseResult(metrics, summary["dofs"], notes)
