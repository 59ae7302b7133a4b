"""Does the time step bias F_c, or do small samples switch failure path? (docs/accuracy.md)

Runs the default case at several h on several sample seeds, for 150-cell
(exact count) and 400-cell discs, and appends one row per run to
benchmarks/results/step_paths.csv with the machine named:

    OPENBLAS_NUM_THREADS=1 python benchmarks/step_paths.py [--cells 150 400] [--seeds 1 2 3 4] [--h 0.004 0.002 0.001 0.0005]

A step bias shows as F_c moving steadily with h on every sample; a path
switch as most h agreeing and one jumping, on some samples only.
"""

from __future__ import annotations

import argparse
import time

import rockcd
from rockcd.core.bench.throughput import machine

from _results import RESULTS, append_rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[150, 400])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--h", type=float, nargs="+", default=[0.004, 0.002, 0.001, 0.0005])
    ap.add_argument("--out", default=str(RESULTS / "step_paths.csv"))
    args = ap.parse_args()
    m, rows = machine(), []
    for n in args.cells:
        for seed in args.seeds:
            for h in args.h:
                kw = dict(sample__n_cells=n, sample__seed=seed, sample__exact_cells=True, solver__h=h,
                          output__progress=False)
                s = rockcd.run(**kw).summary
                row = {"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": s["n_cells"], "seed": seed, "h": h,
                       "F_c": round(s["F_c"], 1), "sigma_y_over_Cn": s["sigma_y_over_Cn"], "Z_star": s["Z_star"],
                       "steps": s["steps"], "sweeps": s["sweeps"], "wall_s": round(s["wall_s"], 2),
                       "flags": " ".join(s["flags"])}
                rows.append(row)
                print(f"{row['cells']:5d} cells seed {seed} h {h * 1e3:g} ms: F_c {row['F_c']:9.1f} N/m  "
                      f"sigma_y/C_n {row['sigma_y_over_Cn']:.4f}  Z* {row['Z_star']:.3f}  {row['flags']}", flush=True)
    print(f"wrote {append_rows(args.out, rows)}")


if __name__ == "__main__":
    main()
