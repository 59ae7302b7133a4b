"""Throughput: NSGS contact updates per second against the number of contact points (one core),
on a bonded grid of square cells (benchmarks/bench_solver.py and `rockcd bench solver`)."""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from rockcd.core.progress import say
from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import DRIVE_FORCE, World, make_settings

def grid_scene(n: int, size: float = 0.01):
    """An n x n block of bonded square cells between two platens (4 n^2 bond points, ~6.8 n^2 contact points)."""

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
    """host | CPU model | cores."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()} | {cpu} | {os.cpu_count()} cores"


def measure_rate(n: int, steps: int, sweeps: int, repeats: int,
                 clock=time.perf_counter) -> tuple[int, float, float, float]:
    """(contact points, median, min, max updates/s) of an n x n grid scene, every step max_sweeps sweeps.

    One update = one exact local solve of one contact point. The scene is
    under a constant compressive load (no failure) and tol is unreachable,
    so every step sweeps exactly ``sweeps`` times over its contacts. The
    contact set changes a little from step to step (a 26 x 26 grid at 50
    sweeps: 5,080, 5,104, 5,064 points in its first three timed steps):
    the rate counts each step's own; the points returned are the first
    timed step's.
    clock: the seconds the rate is per (wall time; time.process_time: CPU time).
    """

    arrays = grid_scene(n)
    rates = []
    points = 0
    for _ in range(repeats):
        s = make_settings(h=1e-3, drive_mode=DRIVE_FORCE, drive_rate=1e6, tol=1e-300, max_sweeps=sweeps,
                          alert=1e-4)
        with World(s, arrays) as w:
            w.advance(2)  # contacts detected, impulses warm
            t0 = clock()
            _, st = w.advance(steps)
            dt = clock() - t0
        updates = float((st["sweeps"].astype(np.int64) * st["n_contacts"]).sum())
        points = int(st["n_contacts"][0])
        rates.append(updates / dt)
    return points, statistics.median(rates), min(rates), max(rates)


POINTS_PER_CELL = 6.8   # contact points per cell of the grid scene (large n): 4 bond points + corner contacts


def grid_size_for(points: float) -> int:
    """The n of the n x n grid scene with about ``points`` contact points."""
    return max(2, int(round(math.sqrt(points / POINTS_PER_CELL))))


def solver_rates(points: Sequence[float] = (1e3, 3e3, 1e4, 3e4, 1e5), repeats: int = 3, sweeps: int = 50,
                 updates_per_repeat: float = 2e7, progress=True) -> tuple[list[dict], dict]:
    """Updates per second against contact points, in this process (one core); (rows, scaling).

    scaling: the log-log slope of updates/s against points (0 = linear cost
    per sweep) and the ratio of the rate at the most points to the fewest.
    """
    m = machine()
    rows = []
    for p in points:
        n = grid_size_for(p)
        steps = max(2, int(updates_per_repeat / (POINTS_PER_CELL * n * n * sweeps)))
        pts, med, lo, hi = measure_rate(n, steps, sweeps, repeats)
        rows.append({"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n * n, "contact_points": pts,
                     "updates_per_s_median": med, "min": lo, "max": hi, "repeats": repeats,
                     "sweeps_per_step": sweeps, "steps": steps,
                     "ns_per_update": 1e9 / med if med > 0 else math.nan})
        say(progress, f"{n * n:7d} cells {pts:7d} points  {med / 1e6:7.1f} M updates/s "
                       f"(min {lo / 1e6:.1f}, max {hi / 1e6:.1f})")
    scaling = {"machine": m, "slope": math.nan, "ratio": math.nan}
    if len(rows) >= 2:
        x = np.log([r["contact_points"] for r in rows])
        y = np.log([r["updates_per_s_median"] for r in rows])
        scaling["slope"] = float(np.polyfit(x, y, 1)[0]) if np.ptp(x) > 0 else math.nan
        scaling["ratio"] = rows[-1]["updates_per_s_median"] / rows[0]["updates_per_s_median"]
    return rows, scaling


