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
import sys, time
from rockcd.core.bench import measure_rate
n, sweeps = int(sys.argv[1]), 50
print(*measure_rate(n, max(2, int(2e7 / (4 * n * n * sweeps))), sweeps, 5, clock=time.process_time))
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
