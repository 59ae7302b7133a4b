"""Benchmark of the sample mesher: generate_sample time versus cell count.

Times ``generate_sample(eta, n_cells=n)`` (exact count, no bond-length solve)
for n = 400, 2000, 10000 and eta = 1, 3; the median of a few repeats (seeds
0, 1, ...). Prints a table and writes benchmarks/results/mesh.csv with the
machine named, the load average during the run, wall and CPU times (CPU > wall: threads of
numpy's or scipy's own libraries), and the growth exponent b of
t_wall ~ n^b (least squares on log t vs log n, per eta).

    python benchmarks/bench_mesh.py [--quick]
"""

from __future__ import annotations

import csv
import datetime
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from rockcd.core.sample import generate_sample

SIZES = (400, 2000, 10000)
ETAS = (1.0, 3.0)
REPEATS = {400: 5, 2000: 3, 10000: 2}


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    sizes = SIZES[:2] if "--quick" in argv else SIZES
    out = Path(__file__).resolve().parent / "results" / "mesh.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    machine = {
        "node": platform.node(),
        "cpu": cpu_model(),
        "nproc": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
    }
    rows = []
    print(f"# {machine}")
    print(f"{'eta':>4} {'n':>6} {'median_s':>9} {'min_s':>8} {'cpu_s':>8} {'evals':>6} {'cpu ms/ev':>9} {'load':>5}")
    for eta in ETAS:
        for n in sizes:
            times, cpu, evals = [], [], []
            for rep in range(REPEATS[n]):
                t0, c0 = time.perf_counter(), time.process_time()
                s = generate_sample(eta, n_cells=n, seed=rep)
                times.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
                evals.append(s.params["lloyd_iterations"])
            med = statistics.median(times)
            row = {
                "eta": eta, "n_cells": n, "repeats": len(times), "median_s": med, "min_s": min(times),
                "max_s": max(times), "cpu_median_s": statistics.median(cpu), "evaluations_median": statistics.median(evals),
                "cpu_ms_per_evaluation": 1e3 * sum(cpu) / sum(evals), "load_avg_1min": os.getloadavg()[0],
            }
            rows.append(row)
            print(f"{eta:4g} {n:6d} {med:9.3f} {min(times):8.3f} {row['cpu_median_s']:8.3f} "
                  f"{row['evaluations_median']:6.0f} {row['cpu_ms_per_evaluation']:9.2f} {row['load_avg_1min']:5.2f}")
    exps = {}
    for eta in ETAS:
        r = [x for x in rows if x["eta"] == eta]
        b = np.polyfit(np.log([x["n_cells"] for x in r]), np.log([x["median_s"] for x in r]), 1)[0]
        exps[eta] = float(b)
        print(f"growth exponent (eta={eta:g}): t ~ n^{b:.2f}")
    with open(out, "w", newline="") as f:
        for k, v in machine.items():
            f.write(f"# {k}: {v}\n")
        for eta, b in exps.items():
            f.write(f"# growth_exponent_eta_{eta:g}: {b:.3f}\n")
        w = csv.DictWriter(f, fieldnames=list(rows[0]) + ["growth_exponent"])
        w.writeheader()
        for row in rows:
            w.writerow({**{k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()},
                        "growth_exponent": f"{exps[row['eta']]:.3f}"})
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
