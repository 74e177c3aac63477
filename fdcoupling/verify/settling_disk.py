# SPDX-License-Identifier: MIT
"""Single disks settling in a closed 2D channel, run as scenes.

``settling-disk-2d``: Wachs (2009), after Yu et al. (2002): channel W = 4 d, d = 1, g = 10,
nu = 0.008088, density ratio 1.5, released one diameter off the centre line. The disk
migrates to the centre line and reaches the terminal Reynolds number 259.5 (Wachs 2009;
the trajectory is ``data/wachs2009_cylinder_channel_trajectory_r1p5.csv``).

``density-ratio``: the same channel at a fixed Galileo number Ga = sqrt(|r - 1| g d^3) / nu
= 1 (Re ~ 0.04) for density ratios r = rho_p / rho_f from 0.5 (rising) to 1000; the
terminal velocity is compared with Faxén's drag on a cylinder midway between two plane
walls (Faxén 1946, as given by Happel & Brenner 1965, eq. 7-5.22 form):

    F = 4 pi mu U / (ln(1/k) - 0.9157 + 1.7244 k^2 - 1.7302 k^4 + 2.4056 k^6 - 4.5913 k^8),

k = d / W, so U = (r - 1) rho_f g pi a^2 / (F / U). The neutral disk (r = 1) must stay at rest.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from fdcoupling._dolfinx import MPI
from fdcoupling.data import load_table
from fdcoupling.errors import InputError
from fdcoupling.verify.report import CaseResult, Metric

__all__ = ["density_ratio", "faxen_velocity", "settling_disk_2d", "settling_disk_run",
           "terminal_reynolds"]

WIDTH, D, G = 4.0, 1.0, 10.0


def faxen_velocity(ratio: float, nu: float, width: float = WIDTH, d: float = D,
                   g: float = G) -> float:
    """Stokes terminal velocity (negative: downward) of a disk midway between walls."""
    k = d / width
    lam = (np.log(1 / k) - 0.9157 + 1.7244 * k**2 - 1.7302 * k**4 + 2.4056 * k**6
           - 4.5913 * k**8)
    return -(ratio - 1.0) * g * np.pi * (d / 2) ** 2 * lam / (4 * np.pi * nu)


def settling_disk_run(comm: MPI.Comm, *, ratio: float, nu: float, height: float,
                      d_over_h: float, t_end: float, x0: float, y0: float,
                      dt: float | None = None, far_h: float | None = None,
                      numerics: dict | None = None, young: float = 1e5,
                      out: Path | None = None, partner: tuple[float, float] | None = None):
    """Run one disk as a scene; returns the track (t, x, y, vx, vy) and the summary.

    With ``far_h`` the mesh is refined to d / ``d_over_h`` in a tube of radius d around
    the vertical line through the start (x0). ``partner``: a second, equal disk released
    there (the track stays that of the first)."""
    from fdcoupling.scene import Scene, Simulation

    h = D / d_over_h
    domain = {"builder": "box", "lower": [0.0, 0.0], "upper": [WIDTH, height], "h": far_h or h}
    if far_h is not None:
        domain["refine_path"] = {"start": [x0, 0.5], "end": [x0, height - 0.5],
                                 "radius": 1.0, "h": h, "transition": 0.5}
    doc = {
        "gravity": [0.0, -G], "domain": domain,
        "fluid": {"density": 1.0, "viscosity": nu},
        "materials": {"disk": {"young": young, "poisson": 0.3, "restitution": 0.5,
                               "friction": 0.3}},
        "particles": [{"radius": D / 2, "density": ratio,
                       "positions": [[x0, y0]] + ([list(partner)] if partner else [])}],
        "numerics": {"t_end": t_end, **({"dt": dt} if dt else {}), **(numerics or {})},
        "output": {"fields_every": 0.0, "particles_every": 0.0, "checkpoint_every": 0.0,
                   "plots": False},
    }
    with tempfile.TemporaryDirectory() as tmp:
        folder = out if out is not None else Path(comm.bcast(tmp if comm.rank == 0 else None))
        sim = Simulation(Scene.from_dict(doc, "settling-disk"), comm, out=folder, quiet=True)
        summary = sim.run()
        track = None
        if comm.rank == 0:
            data = np.loadtxt(folder / "tracks.csv", delimiter=",", skiprows=1, ndmin=2)
            track = data[data[:, 1] == 0][:, [0, 2, 3, 5, 6]]
        track = comm.bcast(track, root=0)
    return track, summary


def reference_trajectory() -> tuple[np.ndarray, np.ndarray]:
    """Wachs (2009) Fig. 5a: x/d (wall at 0) and y/d (shifted) of the r = 1.5 disk."""
    data = load_table("wachs2009_cylinder_channel_trajectory_r1p5.csv")
    return data["x_over_d"], data["y_over_d"]


#: level -> (d/h, channel height, t_end)
_WACHS = {"quick": (6.0, 16.0, 4.0), "full": (10.0, 30.0, 14.0)}
RE_WACHS = 259.5
NU_WACHS = 0.008088


def terminal_reynolds(track: np.ndarray) -> tuple[float, np.ndarray]:
    """Re of the mean settling speed over the last quarter of the fall before the disk
    feels the bottom (centre above 3 d), and that window of the track."""
    t, y, vy = track[:, 0], track[:, 2], track[:, 4]
    falling = y > 3.0 * D
    window = falling & (t >= t[falling].max() - 0.25 * (t[falling].max() - t[0]))
    return float(np.mean(-vy[window]) * D / NU_WACHS), window


def settling_disk_2d(comm: MPI.Comm, level: str = "quick", out: Path | None = None) -> CaseResult:
    """Terminal Reynolds number within 5 % of 259.5 (full level) and the migration to the
    centre line (plotted against Wachs 2009)."""
    d_over_h, height, t_end = _WACHS[level]
    track, summary = settling_disk_run(comm, ratio=1.5, nu=NU_WACHS, height=height,
                                       d_over_h=d_over_h, t_end=t_end, x0=1.0, y0=height - 2.0)
    x, y = track[:, 1], track[:, 2]
    re, window = terminal_reynolds(track)
    metrics = {
        # quick: about 1.4 times what it gives (Re -9.4 %, x 0.23 d off the centre line)
        "Re_terminal": Metric(re, RE_WACHS, 0.05 if level == "full" else 0.13),
        "x_final_over_d": Metric(float(np.mean(x[window])), WIDTH / 2, 0.15 if level == "full"
                                 else 0.32, mode="abs"),
        "fall_over_d": Metric(float(y[0] - y[window].min()), mode="info"),
        "d_over_h": Metric(d_over_h, mode="info"),
        "coupling_lag": Metric(summary.get("coupling_lag", {}).get("median", float("nan")),
                               mode="info"),
        "core_seconds": Metric(summary["core_s"], mode="info", unit="s"),
    }
    if out is not None and comm.rank == 0:
        plot_trajectory(Path(out), x, y)
    return CaseResult(metrics, summary["dofs"], {"t_end": t_end, "steps": summary["steps"],
                                                 "dt": summary["dt"]})


def plot_trajectory(out: Path, x, y) -> None:
    """Lateral position against the distance fallen, with Wachs (2009)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    xr, yr = reference_trajectory()
    fig, ax = plt.subplots(figsize=(4, 6))
    ax.plot(xr, yr[0] - yr, "o", mfc="none", ms=3, label="Wachs 2009 (digitised)")
    ax.plot(x, y[0] - y, label="fdcoupling")
    fallen = float(y[0] - np.min(y))
    ax.set(xlabel="x / d (wall at 0)", ylabel="distance fallen / d", xlim=(0, WIDTH),
           ylim=(0, 1.5 * fallen))
    ax.invert_yaxis()
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "settling_disk_2d_trajectory.png", dpi=120)
    plt.close(fig)


#: level -> (density ratio, d/h) of each run; the quick level's slow viscous runs (r = 1
#: and 2, t_end = W^2 / nu) at the resolution floor, r = 10 at d/h = 6 (at 4: +2.1 %)
_RATIOS = {"quick": ((1.0, 4.0), (2.0, 4.0), (10.0, 6.0)),
           "full": tuple((r, 8.0) for r in (0.5, 1.0, 1.1, 1.5, 2.0, 10.0, 100.0, 1000.0))}
GALILEO = 1.0


#: density-ratio quick level: about 1.4 times the error each ratio gives at its quick
#: resolution (r = 2 at d/h = 4: -0.74 %, 2026-12-16; r = 10 at d/h = 6: -0.17 %, floored
#: at 0.5 %)
_QUICK_TOLERANCE = {2.0: 0.011, 10.0: 0.005}


def density_ratio(comm: MPI.Comm, level: str = "quick", out: Path | None = None,
                  case: str | None = None) -> CaseResult:
    """Terminal velocity at Ga = 1 against Faxén's confined Stokes drag; neutral at rest.
    ``case``: one of the level's density ratios only (``"2"``)."""
    runs = _RATIOS[level]
    if case is not None:
        names = {f"{r:g}": (r, n) for r, n in runs}
        if case not in names:
            raise InputError(f"density-ratio: no case {case!r} at level {level}; the "
                             f"density ratios are {', '.join(names)}")
        runs = (names[case],)
    height = 20.0
    metrics, notes, dofs = {}, {"ratio": [], "u_terminal": [], "u_faxen": [], "stable": []}, 0
    for r, d_over_h in runs:
        delta = abs(r - 1.0) if r != 1.0 else 1.0  # the neutral disk: the fluid of r = 2
        nu = np.sqrt(delta * G * D**3) / GALILEO
        per_unit = abs(faxen_velocity(2.0, nu))  # terminal speed per unit (r - 1)
        u_ref = faxen_velocity(r, nu) if r != 1.0 else 0.0
        scale = abs(u_ref) if r != 1.0 else per_unit
        # the disk relaxes over r |U_1| / g (its mass over the Stokes drag coefficient);
        # the confined flow around it over W^2 / nu
        t_end = max(8.0 * max(r, 1.0) * per_unit / G, WIDTH**2 / nu)
        y0 = 0.8 * height if r >= 1.0 else 0.2 * height
        track, summary = settling_disk_run(comm, ratio=r, nu=nu, height=height,
                                           d_over_h=d_over_h, t_end=t_end, x0=WIDTH / 2, y0=y0,
                                           far_h=4.0 / d_over_h)
        dofs = max(dofs, summary["dofs"])
        vy = track[:, 4]
        u_term = float(vy[-1])
        stable = bool(np.all(np.isfinite(track)) and np.abs(vy).max() < 10 * scale)
        key = f"r{r:g}".replace(".", "p")
        if r == 1.0:
            metrics[f"speed_{key}"] = Metric(float(np.abs(track[:, 3:5]).max() / scale), 0.0,
                                             1e-6, mode="abs")
        else:
            metrics[f"u_{key}"] = Metric(u_term, u_ref, 0.03 if level == "full"
                                         else _QUICK_TOLERANCE[r])
        notes["ratio"].append(r)
        notes["u_terminal"].append(u_term)
        notes["u_faxen"].append(u_ref)
        notes["stable"].append(stable)
    metrics["galileo"] = Metric(GALILEO, mode="info")
    return CaseResult(metrics, dofs, notes)
