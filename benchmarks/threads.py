"""The banded sweep's speed against the interleaved one, on one thread and two.

Per cell count, one world per variant (interleave on one thread, banded on one and on two),
each advanced --warm steps (the cold start) and then timed over --steps steps of the loading;
the variants alternate --repeats times so that they share the machine's noise, and the row
gives each one's median time per sweep and the ratios. A sweep of the banded order on any
thread count is the same arithmetic (its sweeps counts are equal), so the ratio of the banded
variants is the threads' speed-up alone; the interleaved order takes other sweeps (another
contact order), so its column compares time per sweep.

    OPENBLAS_NUM_THREADS=1 python benchmarks/threads.py [--cells 400 1600 6400 25600] [--steps 20]

Rows go to benchmarks/results/threads.csv with the machine named and the 1-minute load
average (start / highest / end).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from _results import append_rows
from bench_run import LoadWatch
from bench_solver import machine
from rockcd.core.brazil import brazilian_scene
from rockcd.core.config import load_case
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.settings import solver_settings
from rockcd.solver_ext import binding as B

VARIANTS = (("interleave", 1), ("banded", 1), ("banded", 2))


def world(cells: int, order: str, threads: int, sample):
    cfg = load_case(None, [f"sample.n_cells={cells}", f"solver.order={order}"])
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    w = B.World(solver_settings(cfg, scene.cell_size, sample.diameter, scene.n_cells), scene.arrays)
    w.set_threads(threads)
    return w


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="*", default=[400, 1600, 6400, 25600])
    ap.add_argument("--warm", type=int, default=20)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "threads.csv"))
    args = ap.parse_args()
    m = machine()
    rows = []
    for n in args.cells:
        load = LoadWatch()
        t0 = time.perf_counter()
        sample = load_or_generate_sample(load_case(None, [f"sample.n_cells={n}"])).rotated(0.0)
        mesh_s = time.perf_counter() - t0
        per_sweep = {v: [] for v in VARIANTS}
        sweeps, rows_solved = {}, {}
        for _ in range(args.repeats):
            for v in VARIANTS:
                w = world(n, *v, sample)
                w.advance(args.warm)
                t0 = time.perf_counter()
                _, st = w.advance(args.steps)
                dt = time.perf_counter() - t0
                w.close()
                sweeps[v] = int(st["sweeps"].sum())
                rows_solved[v] = int(st["n_contacts"].mean())
                per_sweep[v].append(dt / sweeps[v])
        med = {v: statistics.median(per_sweep[v]) for v in VARIANTS}
        il, b1, b2 = (med[v] for v in VARIANTS)
        row = {"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n, "rows": rows_solved[VARIANTS[1]],
               "steps": f"{args.warm}+{args.steps}", "repeats": args.repeats, "mesh_s": round(mesh_s, 1),
               "sweeps_interleave": sweeps[VARIANTS[0]], "sweeps_banded": sweeps[VARIANTS[1]],
               "us_per_sweep_interleave_1": round(1e6 * il, 1), "us_per_sweep_banded_1": round(1e6 * b1, 1),
               "us_per_sweep_banded_2": round(1e6 * b2, 1),
               "speedup_2_threads": round(b1 / b2, 2), "banded_2_vs_interleave_1": round(il / b2, 2),
               "load": load.text()}
        rows.append(row)
        print(row, flush=True)
    append_rows(args.out, rows)


if __name__ == "__main__":
    main()
