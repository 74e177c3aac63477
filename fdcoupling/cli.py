# SPDX-License-Identifier: MIT
"""The ``fdcoupling`` command line: a thin layer over the Python API.

Exit codes: 0 done (and, for ``verify``, passed), 1 failed (a case that did not pass, or a
simulation that blew up), 2 bad input, 128 + signal number for a run stopped by SIGINT or
SIGTERM (after writing a checkpoint). Only rank 0 prints under MPI.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from fdcoupling import __version__
from fdcoupling.dem.engine import ENGINES
from fdcoupling.errors import FdcError

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fdcoupling",
                                description=__doc__.splitlines()[0].replace("``", ""))
    p.add_argument("--version", action="version", version=f"fdcoupling {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for name, helptext in (("verify", "run a published reference case"),
                           ("bench", "run a cost study")):
        s = sub.add_parser(name, help=helptext)
        s.add_argument("name", nargs="?", help="case name (see --list)")
        s.add_argument("--list", action="store_true", help="list the cases")
        s.add_argument("--level", choices=("quick", "full"), default="quick")
        s.add_argument("--json", action="store_true",
                       help="print the result as one JSON object on the last line")
        s.add_argument("--out", type=Path, default=None,
                       help="folder for plots and fields (default: results/NAME)")
        s.add_argument("--case", default=None,
                       help="a sub-case, for the cases that have them (ten-cate: E1, E2, E3; "
                            "density-ratio: 1, 2, 10 at the quick level)")
        if name == "verify":
            s.add_argument("--all", action="store_true", help="run every case")
            s.add_argument("--coupling-iterations", type=int, default=None, metavar="N",
                           help="take each resolved step strongly coupled, up to N passes "
                                "(ten-cate, dkt-2d, dkt-2d-adaptive; default 1: partitioned)")
            s.add_argument("--coupling-tolerance", type=float, default=None, metavar="TOL",
                           help="where a strongly coupled step has converged (the same "
                                "cases; default: the coupling's)")
        else:
            s.add_argument("--duration", type=float, default=None, metavar="T",
                           help="simulated seconds, shorter than the level's (the cases "
                                "that take it: fluidized-bed, goldschmidt)")
            s.add_argument("--threads", type=int, default=None, metavar="N",
                           help="DEM threads (dem-settle; default: OMP_NUM_THREADS, else 1)")
            s.add_argument("--particles", type=int, default=None, metavar="N",
                           help="number of particles instead of the level's (dem-settle)")
            s.add_argument("--engine", choices=ENGINES, default=None,
                           help="the DEM engine (dem-settle, fluidized-bed; default: builtin)")
            s.add_argument("--start", default=None, metavar="BED",
                           help="the bed the fluid starts on (goldschmidt: 'lattice', the "
                                "tutorial's, the default, or 'packed', that lattice settled "
                                "by the DEM alone, its positions written for a peer)")
    run = sub.add_parser("run", help="run a scene (TOML)")
    run.add_argument("scene", type=Path, help="the scene file (TOML; keys in docs/scenes.md)")
    run.add_argument("--out", type=Path, default=None, help="output folder (default: the "
                     "scene's output.folder, else results/NAME)")
    run.add_argument("--restart", type=Path, default=None,
                     help="continue from the checkpoint of this output folder")
    run.add_argument("--quiet", action="store_true", help="no progress, no log")
    check = sub.add_parser("check", help="validate a scene and print its plan")
    check.add_argument("scene", type=Path, help="the scene file (TOML; keys in docs/scenes.md)")
    check.add_argument("--out", type=Path, default=None,
                       help="output folder to check (default: as run would use)")
    check.add_argument("--json", action="store_true", help="the plan as JSON on the last line")
    check.add_argument("--target-error", default=None, metavar="E",
                       help="propose the cheapest resolution for this drag error (5%%)")
    study = sub.add_parser("study", help="measure the speed-accuracy trade or the stability map")
    study.add_argument("kind", choices=("tradeoff", "stability"))
    study.add_argument("--quick", action="store_true", help="tiny sizes (what CI runs)")
    study.add_argument("--json", action="store_true", help="the rows as JSON on the last line")
    study.add_argument("--out", type=Path, default=None, help="default results/study-KIND")
    study.add_argument("--case", action="append", default=None,
                       help="only this case (tradeoff) or sweep (stability; repeatable)")
    return p


def _study(args, comm) -> int:
    import csv

    out = args.out if args.out is not None else Path("results") / f"study-{args.kind}"

    def show(i, row):
        keys = ("case", "d_over_h", "elements", "indicator", "forcing", "penalty", "dt",
                "error", "wall_s") if args.kind == "tradeoff" else (
                "sweep", "ratio", "galileo", "dt_over_tau", "cfl", "d_over_h", "young",
                "method", "verdict", "error")
        _say(comm, f"{i + 1:3d}: " + ", ".join(
            f"{k} {row[k]:.3g}" if isinstance(row[k], float) else f"{k} {row[k]}"
            for k in keys if row.get(k) is not None))

    if args.kind == "tradeoff":
        from fdcoupling.study import tradeoff

        rows = tradeoff.run_matrix(comm, args.quick, out, progress=show, cases=args.case)
        fits = tradeoff.plot(rows, out) if comm.rank == 0 else None
        fits = comm.bcast(fits, root=0)
        time_step = tradeoff.fit_time_step(rows)
        if comm.rank == 0:
            tradeoff.write_fit(out / "tradeoff_fit.toml", fits, quick=args.quick,
                               time_step=time_step)
        for case, f in fits.items():
            _say(comm, f"{case}: error {f['error_C']:.3g} (d/h)^-{f['error_order']:.2f}, "
                       f"cost (d/h)^{f['cost_exponent']:.2f}")
        if time_step is not None:
            _say(comm, f"time step ({time_step['case']}, d/h {time_step['d_over_h']:g}): "
                       f"signed error {time_step['offset']:+.3g} + {time_step['slope']:.3g} "
                       "dt / tau")
        _say(comm, f"output: {out}/ (tradeoff.csv, tradeoff_error_vs_wall.png, "
                   "tradeoff_resolution.png, tradeoff_fit.toml: copy it to fdcoupling/data/ to "
                   "update what check --target-error uses)")
        record = {"rows": rows, "fits": fits, "time_step": time_step}
    else:
        from fdcoupling.study import stability

        rows = stability.run_map(comm, args.quick, progress=show, sweeps=args.case)
        if comm.rank == 0:
            out.mkdir(parents=True, exist_ok=True)
            with (out / "stability.csv").open("w", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=stability.COLUMNS,
                                        extrasaction="ignore")
                writer.writeheader()
                writer.writerows(rows)
        _say(comm, f"output: {out}/stability.csv")
        record = {"rows": rows}
    if args.json:
        _say(comm, json.dumps(record, default=float))
    return 0


def _scene(args, comm) -> int:
    from fdcoupling.scene import Scene, Simulation

    scene = Scene.from_toml(args.scene)
    if args.command == "check":
        sim = Simulation(scene, comm, out=args.out)
        plan = sim.plan()
        for line in plan.lines():
            _say(comm, line)
        if args.target_error is not None:
            from fdcoupling.study.advice import advise, parse_target

            for line in advise(sim, parse_target(args.target_error)):
                _say(comm, line)
        if args.json:
            _say(comm, json.dumps({"models": dict(plan.models), "dim": plan.dim,
                                   "dofs": plan.dofs, "cells": plan.cells,
                                   "particles": plan.particles,
                                   "time_steps": plan.steps._asdict(), "out": str(plan.out)}))
        return 0
    sim = Simulation(scene, comm, out=args.out, restart=args.restart, quiet=args.quiet)
    summary = sim.run()
    if sim.status == "interrupted":  # stopped and saved: more Ctrl-C only has to let it exit
        import signal

        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    if not args.quiet:
        _say(comm, f"{summary['status']}: t = {summary['t']:.6g} s, {summary['steps']} steps, "
                   f"{summary['wall_s']:.1f} s wall on {summary['ranks']} rank(s), "
                   f"{summary['dofs']} dofs, peak memory {summary['peak_memory_mb']:.0f} MB "
                   "per rank; output in " + str(sim.out))
        if "time_shares" in summary:
            _say(comm, "time per step: " + ", ".join(
                f"{part} {share:.1%}" for part, share in summary["time_shares"].items())
                 + " (forcing: locating, indicator, forces and torques)")
        if "advice" in summary.get("coupling_lag", {}):
            _say(comm, "advice: " + summary["coupling_lag"]["advice"])
    return sim.exit_code


def _say(comm, *args) -> None:
    if comm.rank == 0:
        print(*args, flush=True)


def _run_case(comm, registry: dict, name: str, args) -> dict:
    from fdcoupling.verify import get

    entry = get(name, registry)
    out = args.out if args.out is not None else Path("results") / name
    start = time.perf_counter()
    func = entry.load()
    kwargs = {}
    if getattr(args, "case", None) is not None:
        import inspect

        if "case" not in inspect.signature(func).parameters:
            raise _usage(f"{name} has no sub-cases (--case)")
        kwargs["case"] = args.case
    for option in ("duration", "threads", "particles", "engine", "start",
                   "coupling_iterations", "coupling_tolerance"):
        value = getattr(args, option, None)
        if value is None:
            continue
        import inspect

        flag = "--" + option.replace("_", "-")
        if option not in inspect.signature(func).parameters:
            raise _usage(f"{name} has no {flag}")
        if option not in ("engine", "start") and not value > 0:
            raise _usage(f"{flag} must be positive, got {value}")
        kwargs[option] = value
    result = func(comm, level=args.level, out=out, **kwargs)
    wall = comm.allreduce(time.perf_counter() - start, op=_max_op())
    record = {
        "case": name,
        "level": args.level,
        "passed": bool(result.passed),
        "wall_s": round(wall, 3),
        "ranks": comm.size,
        "dofs": int(result.dofs),
        "metrics": {k: m.as_dict() for k, m in result.metrics.items()},
    }
    if result.notes:
        record["notes"] = result.notes
    if not args.json:
        _say(comm, f"{name} ({args.level}, {comm.size} rank(s), {result.dofs} dofs, "
                   f"{wall:.1f} s): {'PASSED' if result.passed else 'FAILED'}")
        for key, m in result.metrics.items():
            flag = {True: "ok", False: "FAIL", None: ""}[m.passed]
            ref = "" if m.reference is None else f"  reference {m.reference}"
            err = "" if m.rel_error is None else f"  rel. error {m.rel_error:.3%}"
            tol = "" if m.tolerance is None else f"  tolerance {m.tolerance:g}"
            _say(comm, f"  {key:>14s} = {m.value:.6g} {m.unit}{ref}{err}{tol}  {flag}")
    return record


def _max_op():
    from mpi4py import MPI

    return MPI.MAX


def _cases(args, comm) -> int:
    from fdcoupling.verify import BENCHES, CASES

    registry = CASES if args.command == "verify" else BENCHES
    if args.list:
        for name, entry in registry.items():
            _say(comm, f"{name:16s} {entry.summary}")
        return 0
    names = list(registry) if getattr(args, "all", False) else [args.name]
    if names == [None]:
        raise _usage(f"{args.command}: give a case name or --list")
    records = [_run_case(comm, registry, name, args) for name in names]
    if args.json:
        _say(comm, json.dumps(records[0] if len(records) == 1 else records))
    passed = all(r["passed"] for r in records)
    return 0 if passed or args.command == "bench" else 1


class _UsageError(FdcError):
    exit_code = 2


def _usage(msg: str) -> _UsageError:
    return _UsageError(msg)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fdcoupling`` command."""
    args = _parser().parse_args(argv)
    from mpi4py import MPI  # after argument parsing: --help needs no MPI

    comm = MPI.COMM_WORLD
    try:
        if args.command in ("run", "check"):
            return _scene(args, comm)
        if args.command == "study":
            return _study(args, comm)
        return _cases(args, comm)
    except FdcError as exc:
        if comm.rank == 0:
            print(f"fdcoupling: error: {exc}", file=sys.stderr, flush=True)
        return exc.exit_code
    except Exception as exc:  # noqa: BLE001
        # what a library raised past our checks: named, without a traceback (on request)
        if os.environ.get("FDCOUPLING_TRACEBACK"):
            raise
        if isinstance(exc, OSError):
            what = "the file system"
        elif isinstance(exc, MemoryError):
            what = "out of memory"
        else:
            what = f"internal error, {type(exc).__name__}"
        if comm.rank == 0:
            print(f"fdcoupling: error: {args.command}: {what}: {exc} (FDCOUPLING_TRACEBACK=1 "
                  "shows where)", file=sys.stderr, flush=True)
        return 2 if isinstance(exc, OSError) else 1


if __name__ == "__main__":
    sys.exit(main())
