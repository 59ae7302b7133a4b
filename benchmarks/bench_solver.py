"""Contact updates per second of the NSGS sweep (one core).

One update = one exact local solve of one contact point. The scene is an
n x n block of bonded square cells between two platens under a constant
compressive load (no failure), so every step does exactly max_sweeps sweeps
(tol is set unreachable) over the same contacts: the rate measured is the
sweep's, not the convergence's. Medians over repeats; results appended to
benchmarks/results/solver.csv with the machine named.

    python benchmarks/bench_solver.py [--sizes 16 32 71 100 224] [--repeats 5]
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import DRIVE_FORCE, World, make_settings


def grid_scene(n: int, size: float = 0.01):
    b = SceneBuilder()
    ids = np.zeros((n, n), int)
    for i in range(n):
        for j in range(n):
            ids[i, j] = b.add_box(((j + 0.5) * size, (i + 0.5) * size), size, size)
    for i in range(n):
        for j in range(n):
            x0, y0 = j * size, i * size
            if j + 1 < n:
                b.add_bond(ids[i, j], ids[i, j + 1], (x0 + size, y0), (x0 + size, y0 + size))
            if i + 1 < n:
                b.add_bond(ids[i, j], ids[i + 1, j], (x0, y0 + size), (x0 + size, y0 + size))
    w = n * size
    b.add_box((w / 2, -0.05 * w), 1.6 * w, 0.1 * w, kind="fixed")
    b.add_box((w / 2, 1.05 * w), 1.6 * w, 0.1 * w, kind="driven", mass=1.0)
    return b.arrays()


def machine() -> str:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()} | {cpu} | {os.cpu_count()} cores"


def measure(n: int, steps: int, sweeps: int, repeats: int):
    arrays = grid_scene(n)
    rates = []
    points = None
    for _ in range(repeats):
        s = make_settings(h=1e-3, drive_mode=DRIVE_FORCE, drive_rate=1e6, tol=1e-300, max_sweeps=sweeps,
                          alert=1e-4, record_every=1000)
        with World(s, arrays) as w:
            w.advance(2)  # contacts detected, impulses warm
            t0 = time.perf_counter()
            _, st = w.advance(steps)
            dt = time.perf_counter() - t0
        updates = float((st["sweeps"].astype(np.int64) * st["n_contacts"]).sum())
        points = int(st["n_contacts"][0])
        rates.append(updates / dt)
    return points, statistics.median(rates), min(rates), max(rates)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[16, 36, 51, 71, 100, 160, 224])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sweeps", type=int, default=50)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "solver.csv"))
    args = ap.parse_args()
    m = machine()
    rows = []
    for n in args.sizes:
        steps = max(2, int(2e7 / (4 * n * n * args.sweeps)))
        points, med, lo, hi = measure(n, steps, args.sweeps, args.repeats)
        rows.append({"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n * n, "contact_points": points,
                     "updates_per_s_median": f"{med:.4g}", "min": f"{lo:.4g}", "max": f"{hi:.4g}",
                     "repeats": args.repeats, "sweeps_per_step": args.sweeps, "steps": steps})
        print(f"{n * n:7d} cells {points:7d} points  {med / 1e6:7.1f} M updates/s (min {lo / 1e6:.1f}, max {hi / 1e6:.1f})")
    out = Path(args.out)
    new = not out.exists()
    with out.open("a", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        if new:
            wr.writeheader()
        wr.writerows(rows)
    print(f"machine: {m}\nappended to {out}")


if __name__ == "__main__":
    main()
