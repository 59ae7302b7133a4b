"""Spread over contact orderings: the non-uniqueness of forces in a hyperstatic rigid assembly, measured.

Runs one case with the NSGS visiting its contacts in a seeded random order (solver.shuffle) for
several seeds and reports the mean, standard deviation and range of F_c, sigma_y and E_c; one row
per run is appended to benchmarks/results/order_spread.csv (machine and date named). This spread
is the floor below which a difference between two runs of one sample is not resolved.

    python benchmarks/order_spread.py [--seeds 6] [--n-jobs 2] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from joblib import Parallel, delayed

from _results import RESULTS, append_rows, machine
from rockcd.core.config import load_case
from rockcd.core.run import run_case

KEYS = ("F_c", "sigma_y_over_Cn", "Ec_over_2gamma_d")


def one(sets, seed):
    cfg = load_case(None, sets + ["solver.shuffle=true", f"solver.order_seed={seed}", "output.progress=false"])
    s = run_case(cfg).summary
    return {k: s[k] for k in KEYS} | {"n_cells": s["n_cells"], "flags": ",".join(s["flags"])}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    args = ap.parse_args()
    rows = Parallel(n_jobs=args.n_jobs)(delayed(one)(args.sets, s) for s in range(args.seeds))
    stamp = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "case": " ".join(args.sets) or "default"}
    append_rows(RESULTS / "order_spread.csv", [{**stamp, "order_seed": k, **r} for k, r in enumerate(rows)])
    for key in KEYS:
        v = [r[key] for r in rows if math.isfinite(r[key])]
        lost = f" ({len(rows) - len(v)} NaN: {', '.join(sorted({r['flags'] for r in rows if not math.isfinite(r[key])}))})" \
            if len(v) < len(rows) else ""
        if len(v) < 2:
            print(f"{key}: fewer than 2 finite values{lost}")
            continue
        m, sd = statistics.mean(v), statistics.stdev(v)
        print(f"{key} over {len(v)} orderings ({stamp['case']}){lost}: mean {m:.5g}, std {sd:.3g} "
              f"({100 * sd / m:.2f} %), range {min(v):.5g}..{max(v):.5g} ({100 * (max(v) - min(v)) / m:.2f} %)")


if __name__ == "__main__":
    main()
