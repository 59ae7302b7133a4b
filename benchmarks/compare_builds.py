"""Contact updates per CPU second of two builds of the solver, alternating.

On a shared machine wall-clock rates of one build measured now and another
measured later are not comparable; this runs the grid scene of
bench_solver.py with build A, then B, then A ... in fresh processes
(ROCKCD_SOLVER_LIB), each the median of 5 runs in CPU time, and prints every
round. Both builds must have the ABI of the installed binding.

    OPENBLAS_NUM_THREADS=1 python benchmarks/compare_builds.py A.so B.so [--n 26 112] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

CHILD = r"""
import statistics, sys, time
import numpy as np
from rockcd.core.bench import grid_scene
from rockcd.solver_ext import DRIVE_FORCE, World, make_settings
n, sweeps = int(sys.argv[1]), 50
steps = max(2, int(2e7 / (4 * n * n * sweeps)))
arrays = grid_scene(n)
rates = []
for _ in range(5):
    s = make_settings(h=1e-3, drive_mode=DRIVE_FORCE, drive_rate=1e6, tol=1e-300, max_sweeps=sweeps, alert=1e-4,
                      record_every=1000)
    with World(s, arrays) as w:
        w.advance(2)
        t0 = time.process_time()
        _, st = w.advance(steps)
        dt = time.process_time() - t0
    rates.append(float((st["sweeps"].astype(np.int64) * st["n_contacts"]).sum()) / dt)
print(int(st["n_contacts"][0]), statistics.median(rates), min(rates), max(rates))
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--n", type=int, nargs="*", default=[26, 112])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    for n in args.n:
        for r in range(args.rounds):
            for name, lib in (("A", args.a), ("B", args.b)):
                env = dict(os.environ, ROCKCD_SOLVER_LIB=os.path.abspath(lib))
                out = subprocess.run([sys.executable, "-c", CHILD, str(n)], env=env, capture_output=True, text=True,
                                     check=True).stdout.split()
                pts, med, lo, hi = int(out[0]), *map(float, out[1:])
                print(f"n={n} ({pts} points) round {r + 1} {name}: {med / 1e6:.1f} M updates per CPU s "
                      f"(min {lo / 1e6:.1f}, max {hi / 1e6:.1f})", flush=True)


if __name__ == "__main__":
    main()
