"""Spread of F_c over contact orderings: the non-uniqueness of forces in a
hyperstatic rigid assembly, measured. Runs one case with the NSGS visiting
its contacts in a seeded random order (solver.shuffle) for several seeds and
reports mean, standard deviation and range of F_c.

    python benchmarks/order_spread.py [--seeds 6] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import statistics

from joblib import Parallel, delayed

from rockcd.core.config import load_case
from rockcd.core.run import run_case


def one(sets, seed):
    cfg = load_case(None, sets + ["solver.shuffle=true", f"solver.order_seed={seed}", "output.progress=false"])
    return run_case(cfg).summary["F_c"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    args = ap.parse_args()
    fc = Parallel(n_jobs=2)(delayed(one)(args.sets, s) for s in range(args.seeds))
    m, sd = statistics.mean(fc), statistics.stdev(fc)
    print(f"F_c over {len(fc)} orderings: mean {m:.0f} N/m, std {sd:.0f} ({100 * sd / m:.2f} %), "
          f"range {min(fc):.0f}..{max(fc):.0f} ({100 * (max(fc) - min(fc)) / m:.2f} %)")
    print("values:", " ".join(f"{x:.0f}" for x in fc))


if __name__ == "__main__":
    main()
