"""Is the default case quasi-static and converged? F_c and sigma_y against rate, h and tol.

Runs the default case (or the one given by --set overrides) with the loading
rate halved, the time step halved and the tolerance tightened tenfold, each
side by side with the default, and writes benchmarks/results/convergence_strengths.csv
and a markdown table (docs/run.md quotes it). Both strengths are compared:
the peak F_c and the yield F_y (the offset rule of docs/run.md).
``--offsets 0.05,0.1,0.2`` also reads the yield rule at those offsets
(shares of delta_c) on the same runs and prints how much each variant moves
F_y at each: the measurement the default ``loading.yield_offset`` came from.

    python benchmarks/convergence.py [--set sample.eta=3 ...] [--mode velocity|force] [--offsets ...]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from joblib import Parallel, delayed

from _results import append_rows, machine
from rockcd.core.config import load_case
from rockcd.core.measure import yield_fields
from rockcd.core.run import run_case


def variants(cfg):
    L, S = cfg.loading, cfg.solver
    rate_key = "loading.velocity" if L.mode == "velocity" else "loading.force_rate"
    rate = L.velocity if L.mode == "velocity" else L.force_rate
    return [
        ("default", {}),
        ("rate / 2", {rate_key: rate / 2}),
        ("h / 2", {"solver.h": S.h / 2}),
        ("tol / 10", {"solver.tol": S.tol / 10}),
    ]


def yield_at(r, share):
    """F_y of a finished run read with the offset share * delta_c: the summary's own rule
    (rockcd.core.measure.yield_fields) with loading.yield_offset = share."""
    cfg = r.config.with_overrides({"loading.yield_offset": share})
    return yield_fields(cfg, r.columns, r.series, r.summary["t_fail"], r.sample.diameter, r.sample.n_cells)["F_y"]


def one(base, name, over, offsets=()):
    cfg = base.with_overrides(over)
    r = run_case(cfg, progress=False)
    s = r.summary
    extra = {f"F_y@{a:g}": yield_at(r, a) for a in offsets}
    return {"variant": name, "overrides": " ".join(f"{k}={v}" for k, v in over.items()),
            "F_y": s["F_y"], "sigma_y_over_Cn": s["sigma_y_over_Cn"], "disp_y": s["disp_y"], **extra,
            "F_c": s["F_c"],
            "sigma_c_over_Cn": s["sigma_c_over_Cn"], "Ec_over_2gamma_d": s["Ec_over_2gamma_d"],
            "Z_star": s["Z_star"], "steps": s["steps"], "sweeps": s["sweeps"], "wall_s": s["wall_s"],
            "flags": ",".join(s["flags"])}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--mode", default=None)
    ap.add_argument("--offsets", default="", help="comma-separated yield offsets (shares of delta_c) to compare")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "convergence_strengths.csv"))
    args = ap.parse_args()
    sets = list(args.sets) + (["loading.mode=" + args.mode] if args.mode else []) + ["output.progress=false"]
    base = load_case(None, sets)
    offsets = [float(a) for a in args.offsets.split(",") if a.strip()]
    rows = Parallel(n_jobs=2)(delayed(one)(base, n, o, offsets) for n, o in variants(base))
    ref, ref_y = rows[0]["F_c"], rows[0]["F_y"]
    for r in rows:
        r["dF_c_percent"] = 100 * (r["F_c"] / ref - 1)
        r["dF_y_percent"] = 100 * (r["F_y"] / ref_y - 1)
        r["case"] = " ".join(sets[:-1]) or "default"
        r["machine"], r["date"] = machine(), time.strftime("%Y-%m-%d")
    append_rows(args.out, [{k: v for k, v in r.items() if not k.startswith("F_y@")} for r in rows])
    print("| variant | F_y [N/m] | dF_y | sigma_y/C_n | travel at F_y [mm] | F_c [N/m] | dF_c | sigma_c/C_n | "
          "E_c/2gd | Z* | steps | sweeps | wall [s] | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['variant']} {r['overrides']} | {r['F_y']:.0f} | {r['dF_y_percent']:+.2f} % | "
              f"{r['sigma_y_over_Cn']:.3f} | {1e3 * r['disp_y']:.2f} | {r['F_c']:.0f} | {r['dF_c_percent']:+.2f} % | "
              f"{r['sigma_c_over_Cn']:.3f} | {r['Ec_over_2gamma_d']:.2f} | {r['Z_star']:.2f} | {r['steps']} | "
              f"{r['sweeps']} | {r['wall_s']:.1f} | {r['flags'] or '-'} |")
    if offsets:
        scale = rows[0]["sigma_y_over_Cn"] / rows[0]["F_y"]
        print("\nyield offset (share of delta_c): F_y of the default run, and the move of each variant")
        for a in offsets:
            k = f"F_y@{a:g}"
            moves = "  ".join(f"{r['variant']}: {100 * (r[k] / rows[0][k] - 1):+.2f} %" for r in rows[1:])
            print(f"  {a:g}: F_y = {rows[0][k]:.0f} N/m (sigma_y/C_n {rows[0][k] * scale:.3f})  {moves}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
