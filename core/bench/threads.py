"""Threads: the banded sweep's time a sweep on one and two threads against the interleaved sweep's
(benchmarks/threads.py and `rockcd bench threads`; docs/solver.md, "The banded sweep")."""

from __future__ import annotations

import statistics
import time
from typing import Callable, Sequence

from rockcd.core.bench.throughput import machine

VARIANTS = (("interleave", 1), ("banded", 1), ("banded", 2))


def _world(cells: int, order: str, threads: int, sample):
    from rockcd.core.config import load_case
    from rockcd.core.run import case_world

    w, _ = case_world(load_case(None, [f"sample.n_cells={cells}", f"solver.order={order}"]), sample)
    w.set_threads(threads)
    return w


def thread_speedups(cells: Sequence[int], warm: int = 0, steps: int = 10, repeats: int = 3,
                    progress: Callable[[str], None] | None = None) -> list[dict]:
    """One row per cell count: the default case's disc, one world per variant (interleaved on one
    thread, banded on one and on two), each advanced ``warm`` steps and then timed over ``steps``
    steps; the variants alternate ``repeats`` times, so they share the machine's noise. The row gives
    each variant's median time a sweep and the ratios; the banded variants do the same sweeps (the
    same bits), so their ratio is the threads' speed-up alone."""
    from rockcd.core.config import load_case
    from rockcd.core.sample import load_or_generate_sample

    if warm < 0 or steps < 1 or repeats < 1:
        raise ValueError(f"warm must be >= 0, steps and repeats >= 1 (got {warm}, {steps}, {repeats})")
    m, rows = machine(), []
    for n in cells:
        t0 = time.perf_counter()
        sample = load_or_generate_sample(load_case(None, [f"sample.n_cells={n}"])).rotated(0.0)
        mesh_s = time.perf_counter() - t0
        per_sweep: dict = {v: [] for v in VARIANTS}
        sweeps, n_rows = {}, {}
        for _ in range(repeats):
            for v in VARIANTS:
                with _world(n, *v, sample) as w:
                    w.advance(warm)
                    t0 = time.perf_counter()
                    _, st = w.advance(steps)
                    dt = time.perf_counter() - t0
                sweeps[v] = int(st["sweeps"].sum())
                n_rows[v] = int(st["n_contacts"].mean())
                per_sweep[v].append(dt / sweeps[v])
        il, b1, b2 = (statistics.median(per_sweep[v]) for v in VARIANTS)
        row = {"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n, "rows": n_rows[VARIANTS[1]],
               "steps": f"{warm}+{steps}", "repeats": repeats, "mesh_s": round(mesh_s, 1),
               "sweeps_interleave": sweeps[VARIANTS[0]], "sweeps_banded": sweeps[VARIANTS[1]],
               # the banded sweep is the same arithmetic on any thread count: the same sweeps
               "same_sweeps_1_2": sweeps[VARIANTS[1]] == sweeps[VARIANTS[2]],
               "us_per_sweep_interleave_1": round(1e6 * il, 1), "us_per_sweep_banded_1": round(1e6 * b1, 1),
               "us_per_sweep_banded_2": round(1e6 * b2, 1),
               "speedup_2_threads": round(b1 / b2, 2), "banded_2_vs_interleave_1": round(il / b2, 2)}
        rows.append(row)
        if progress:
            progress(f"{n} cells: {row['us_per_sweep_banded_1']} us a sweep on 1 thread, "
                     f"{row['us_per_sweep_banded_2']} on 2 ({row['speedup_2_threads']} x); interleaved "
                     f"{row['us_per_sweep_interleave_1']}")
    return rows
