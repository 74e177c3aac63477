"""Markdown tables for docs/accuracy.md from a study's CSV files.

    python docs/benchmarks/accuracy_tables.py results/study-tradeoff/tradeoff.csv \
        [results/study-stability/stability.csv]
"""

import csv
import sys


def tradeoff(path):
    rows = list(csv.DictReader(open(path)))
    print("| case | d/h | refined | elements | indicator (width) | forcing | penalty | dt "
          "| DEM dt (T_R) | DEM sub-steps | dofs | steps | wall (s) | error |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        smoothed = r["indicator"] == "smoothed"
        ind = (r["indicator"] + (f" ({float(r['width']):g})" if smoothed else "")
               if r["indicator"] else "—")
        pen = f"{float(r['penalty']):g}" if r["forcing"] == "penalty" else "—"
        forcing = (r["forcing"] + (f" ({r['iterations']} it.)" if r.get("iterations") else "")
                   if r["forcing"] else f"unresolved ({r['coarse_graining']})")
        dt = f"{float(r['dt']):.3g}" if r["dt"] else "runner"
        dem = ("—" if not r["dem_dt"] else "free flight" if float(r["dem_dt"]) == 0
               else f"{float(r['dem_dt']):g}")
        sub = f"{float(r['dem_substeps']):.3g}" if r["dem_substeps"] not in ("", "nan") else "—"
        refined = "yes" if r["refined"] == "True" else "no"
        print(f"| {r['case']} | {float(r['d_over_h']):g} | {refined} | {r['elements']} | {ind} "
              f"| {forcing} | {pen} | {dt} | {dem} | {sub} | {r['dofs']} | {r['steps']} "
              f"| {float(r['wall_s']):.1f} | {100 * float(r['signed_error']):+.2f} % |")


def stability(path):
    rows = list(csv.DictReader(open(path)))
    print("| sweep | r | Ga | Re | dt/tau | CFL | d/h | gap/d | Y (Pa) | verdict | error "
          "| detail |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    def g(r, k):
        return "" if r[k] in ("", "None", "nan") else f"{float(r[k]):.3g}"

    hybrid = [r for r in rows if r.get("mode") == "hybrid"]
    rows = [r for r in rows if r.get("mode") != "hybrid"]
    for r in rows:
        err = "" if r["error"] in ("", "nan") else f"{100 * float(r['error']):.2f} %"
        print(f"| {r['sweep']} | {g(r, 'ratio')} | {g(r, 'galileo')} | {g(r, 'reynolds')} | "
              f"{g(r, 'dt_over_tau')} | {g(r, 'cfl')} | {g(r, 'd_over_h')} | "
              f"{g(r, 'gap_over_d')} | {g(r, 'young')} | {r['verdict']} | {err} | "
              f"{r['detail'][:80]} |")
    if hybrid:
        print()
        stability_hybrid(hybrid)


def stability_hybrid(rows):
    print("| sweep | D/d | rho_p/rho | eps | rho_s/rho_bulk | D/h | far h (mm) | Re_p | verdict "
          "| F/(rho_bulk g V) − 1 | dofs | wall (s) | detail |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        err = "" if r["error"] in ("", "nan") else f"{100 * float(r['error']):.1f} %"
        wall = "" if r["wall_s"] in ("", "nan") else f"{float(r['wall_s']):.0f}"
        detail = r["detail"][:110] if r["verdict"] == "refused" else r["detail"]
        print(f"| {r['sweep'].removeprefix('hybrid: ')} | {float(r['size_ratio']):g} | "
              f"{float(r['ratio']):g} | {float(r['fluid_fraction']):g} | "
              f"{r['intruder'] or 'held'} | {float(r['d_over_h']):g} | "
              f"{1e3 * float(r['far_h']):g} | {float(r['reynolds']):.3g} | {r['verdict']} | "
              f"{err} | {r['dofs'] if r['dofs'] != '0' else ''} | {wall} | {detail} |")


tradeoff(sys.argv[1])
if len(sys.argv) > 2:
    print()
    stability(sys.argv[2])
