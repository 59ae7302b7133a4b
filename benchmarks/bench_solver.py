"""Contact updates per second of the NSGS sweep (one core).

One update = one exact local solve of one contact point. The scene is an
n x n block of bonded square cells between two platens under a constant
compressive load (no failure), so every step does exactly max_sweeps sweeps
(tol is set unreachable) over the same contacts: the rate measured is the
sweep's, not the convergence's. Medians over repeats; results appended to
benchmarks/results/solver.csv with the machine named.

The scene and the measurement live in rockcd.core.bench (shared with
``rockcd bench solver``, which takes numbers of contact points instead).

    python benchmarks/bench_solver.py [--sizes 16 32 71 100 224] [--repeats 5] [--min-rate 1e5]

Exit status 1 when the median rate at some size falls below ``--min-rate``
updates/s (default 1e5: a floor far below any measured rate, docs/benchmarks.md,
that only a broken build, a debug or sanitizer build, or a pathological
regression goes under). This check used to sit in the test suite; a timing
belongs here, on a quiet machine, not in a suite that runs beside other work.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _results import append_rows

from rockcd.core.bench import grid_scene, machine, measure_rate  # noqa: F401 - grid_scene re-exported

measure = measure_rate  # the old name


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[16, 36, 51, 71, 100, 160, 224])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sweeps", type=int, default=50)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "solver.csv"))
    ap.add_argument("--min-rate", type=float, default=1e5,
                    help="fail when a median rate is below this many updates/s (0: no check)")
    args = ap.parse_args()
    m = machine()
    rows = []
    for n in args.sizes:
        steps = max(2, int(2e7 / (4 * n * n * args.sweeps)))
        points, med, lo, hi = measure_rate(n, steps, args.sweeps, args.repeats)
        rows.append({"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n * n, "contact_points": points,
                     "updates_per_s_median": f"{med:.4g}", "min": f"{lo:.4g}", "max": f"{hi:.4g}",
                     "repeats": args.repeats, "sweeps_per_step": args.sweeps, "steps": steps})
        print(f"{n * n:7d} cells {points:7d} points  {med / 1e6:7.1f} M updates/s (min {lo / 1e6:.1f}, max {hi / 1e6:.1f})")
    out = append_rows(args.out, rows)
    print(f"machine: {m}\nappended to {out}")
    slow = [r for r in rows if float(r["updates_per_s_median"]) < args.min_rate]
    if slow:
        for r in slow:
            print(f"TOO SLOW: {r['contact_points']} points at {float(r['updates_per_s_median']):.3g} updates/s "
                  f"< --min-rate {args.min_rate:g}")
        raise SystemExit(1)


if __name__ == "__main__":
    main()
