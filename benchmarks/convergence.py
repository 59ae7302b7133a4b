"""Is the default case quasi-static and converged? F_c against rate, h and tol.

Runs the default case (or the one given by --set overrides) with the loading
rate halved, the time step halved and the tolerance tightened tenfold, each
side by side with the default, and writes benchmarks/results/convergence.csv
and a markdown table (docs/run.md quotes it).

    python benchmarks/convergence.py [--set sample.eta=3 ...] [--mode velocity|force]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from joblib import Parallel, delayed

from _results import append_rows
from rockcd.core.config import load_case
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


def one(base, name, over):
    cfg = base.with_overrides(over)
    r = run_case(cfg, progress=False)
    s = r.summary
    return {"variant": name, "overrides": " ".join(f"{k}={v}" for k, v in over.items()), "F_c": s["F_c"],
            "sigma_c_over_Cn": s["sigma_c_over_Cn"], "Ec_over_2gamma_d": s["Ec_over_2gamma_d"],
            "Z_star": s["Z_star"], "steps": s["steps"], "sweeps": s["sweeps"], "wall_s": s["wall_s"],
            "flags": ",".join(s["flags"])}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--mode", default=None)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "convergence.csv"))
    args = ap.parse_args()
    sets = list(args.sets) + (["loading.mode=" + args.mode] if args.mode else []) + ["output.progress=false"]
    base = load_case(None, sets)
    rows = Parallel(n_jobs=2)(delayed(one)(base, n, o) for n, o in variants(base))
    ref = rows[0]["F_c"]
    for r in rows:
        r["dF_c_percent"] = 100 * (r["F_c"] / ref - 1)
        r["case"] = " ".join(sets[:-1]) or "default"
    append_rows(args.out, rows)
    print("| variant | F_c [N/m] | dF_c | sigma_c/C_n | E_c/2gd | Z* | steps | sweeps | wall [s] | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['variant']} {r['overrides']} | {r['F_c']:.0f} | {r['dF_c_percent']:+.2f} % | "
              f"{r['sigma_c_over_Cn']:.3f} | {r['Ec_over_2gamma_d']:.2f} | {r['Z_star']:.2f} | {r['steps']} | "
              f"{r['sweeps']} | {r['wall_s']:.1f} | {r['flags'] or '-'} |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
