"""The cold start: the run's first steps solved more loosely (tol x K) or under a lower sweep cap, beside the default.

    OPENBLAS_NUM_THREADS=1 python benchmarks/cold_start.py [--set key=value ...]

Each variant runs the default case with its first N0 steps at tol * K (or capped at C0 sweeps), then the run's
own settings, and prints its sweeps and how far F_c, sigma_y and E_c/2gd moved from the default run. It patches
rockcd's World.advance in this process only. docs/solver.md, "Measured and removed", gives the measurement.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import rockcd
from rockcd.solver_ext import binding as B

VARIANTS = [(1, 1, 0), (10, 1, 0), (100, 1, 0), (1, 1, 1000), (1, 1, 500), (10, 3, 0)]  # (K, N0, C0)
_advance = B.World.advance


def _cold(K: float, N0: int, C0: int):
    def advance(self, n):
        done = getattr(self, "_cold_steps", 0)
        if done >= N0 or (K == 1 and C0 == 0):
            return _advance(self, n)
        k = min(n, N0 - done)
        tol, cap = self.settings.tol, self.settings.max_sweeps
        self.set_solver(tol * K, C0 or cap)
        s1, t1 = _advance(self, k)
        self.set_solver(tol, cap)
        self._cold_steps = done + k
        if k == n:
            return s1, t1
        s2, t2 = _advance(self, n - k)
        return np.concatenate([s1, s2]), np.concatenate([t1, t2])
    return advance


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--set", dest="sets", action="append", default=[], help="a config key=value for every run")
    a = ap.parse_args()
    kw = {}
    for s in a.sets:
        k, v = s.split("=", 1)
        kw[k.replace(".", "__")] = v
    ref = None
    for K, N0, C0 in VARIANTS:
        B.World.advance = _cold(K, N0, C0)
        s = rockcd.run(**kw).summary
        B.World.advance = _advance
        ref = ref or s
        rel = {k: s[k] / ref[k] - 1.0 for k in ("sweeps", "F_c", "sigma_y", "Ec_over_2gamma_d")}
        print(json.dumps({"K": K, "N0": N0, "C0": C0, "sets": a.sets, "sweeps": s["sweeps"],
                          **{f"d_{k}": round(v, 6) for k, v in rel.items()}}), flush=True)


if __name__ == "__main__":
    main()
