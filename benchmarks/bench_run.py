"""Wall time of one Brazilian test against the cell count (one core).

The default case (eta = 1, theta = 0) at 400, 1,600 and 6,400 cells: the
sample is generated first and timed apart; the run (scene, solver, failure
detection, summary) is timed on its own, median of --repeats. Results are
appended to benchmarks/results/run.csv with the machine named and the 1-minute load
average at each size's start, its highest (sampled every 5 s) and its end, so a row
timed beside other work says so.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_run.py [--cells 400 1600 6400] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import threading
import time
from pathlib import Path

import numpy as np

from bench_solver import machine
from _results import append_rows
from rockcd.core.config import load_case
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample


class LoadWatch:
    """The 1-minute load average at the start, the highest seen every `every` seconds, and at the end
    (the solver runs through ctypes, which releases the GIL, so the sampling thread keeps its beat)."""

    def __init__(self, every: float = 5.0):
        self.every = every
        self.start = self.high = os.getloadavg()[0]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _watch(self):
        while not self._stop.wait(self.every):
            self.high = max(self.high, os.getloadavg()[0])

    def text(self) -> str:
        self._stop.set()
        self._thread.join()
        end = os.getloadavg()[0]
        return f"{self.start:.1f} / {max(self.high, end):.1f} / {end:.1f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="*", default=[400, 1600, 6400])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--threads", type=int, default=None,
                    help="threads of a banded sweep (--set solver.order=banded; default: the run's own choice)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "run.csv"))
    args = ap.parse_args()
    m = machine()
    rows = []
    for n in args.cells:
        cfg = load_case(None, [f"sample.n_cells={n}", "output.progress=false"] + args.sets)
        load = LoadWatch()
        t0 = time.perf_counter()
        sample = load_or_generate_sample(cfg)
        mesh_s = time.perf_counter() - t0
        walls, summ = [], None
        for _ in range(args.repeats if n <= 1600 else 1):
            t0 = time.perf_counter()
            summ = run_case(cfg, sample=sample, threads=args.threads).summary
            walls.append(time.perf_counter() - t0)
        row = {"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n, "bonds": summ["n_bonds"],
               "mesh_s": round(mesh_s, 3), "run_s_median": round(statistics.median(walls), 3),
               "repeats": len(walls), "steps": summ["steps"], "sweeps": summ["sweeps"],
               "updates": summ["contact_updates"],
               "updates_per_s": round(summ["contact_updates"] / statistics.median(walls)),
               "F_c": round(summ["F_c"], 1), "sigma_c_over_Cn": round(summ["sigma_c_over_Cn"], 4),
               "flags": ",".join(summ["flags"]), "settings": " ".join(args.sets + ([f"threads={args.threads}"] if args.threads else [])) or "defaults",
               "threads": summ["threads"],
               "load": load.text()}     # 1-min load average: start / highest / end
        rows.append(row)
        print(row, flush=True)
    if len(rows) > 1:
        n = np.array([r["cells"] for r in rows], float)
        t = np.array([r["run_s_median"] for r in rows], float)
        print(f"wall time grows as N^{np.polyfit(np.log(n), np.log(t), 1)[0]:.2f}")
    append_rows(args.out, rows)


if __name__ == "__main__":
    main()
