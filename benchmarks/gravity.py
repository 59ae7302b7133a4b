"""Gravity against the bond strength: how much the sample's own weight moves the strength read above it
(docs/accuracy.md, "Gravity").

The default case (eta = 1, 400 cells, seed 1, velocity mode) with gravity off and on, at C_n = C_t from
the paper's 1e4 Pa up to 1e7 Pa with delta_c held at 10 mm: the dead weight's share of F_c,
rho g A / F_c, falls from about 0.8 to 0.001. ``--order-seeds`` also runs each case with the contacts
visited in those shuffled orders (solver.shuffle), off and on: the run's own spread, against which
the gravity's effect is read. One row per run to benchmarks/results/gravity.csv.

    OPENBLAS_NUM_THREADS=1 python benchmarks/gravity.py [--cn 1e4 1e5 1e6 1e7] [--order-seeds 0 1 2] [--n-jobs 2]
"""

from __future__ import annotations

import argparse
import time

from joblib import Parallel, delayed

from _results import RESULTS, append_rows, machine
from rockcd.core.config import load_case
from rockcd.core.run import run_case


def one(cn: float, gravity: bool, sets: list[str], order_seed: int | None = None) -> dict:
    shuffle = [] if order_seed is None else ["solver.shuffle=true", f"solver.order_seed={order_seed}"]
    cfg = load_case(None, [f"material.cn={cn}", f"material.ct={cn}", "material.delta_c=0.01",
                           f"loading.gravity={str(gravity).lower()}", "output.progress=false"] + sets + shuffle)
    s = run_case(cfg).summary
    return {"cn": cn, "gravity": gravity, "case": " ".join(sets) or "default",
            "order_seed": "" if order_seed is None else order_seed, "F_c": s["F_c"],
            "sigma_c_over_Cn": s["sigma_c_over_Cn"], "sigma_y_over_Cn": s["sigma_y_over_Cn"],
            "F_dead": s["F_dead"], "flags": ",".join(s["flags"])}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cn", type=float, nargs="+", default=[1e4, 1e5, 1e6, 1e7])
    ap.add_argument("--order-seeds", type=int, nargs="*", default=[])
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    a = ap.parse_args()
    jobs = [(cn, g, None) for cn in a.cn for g in (False, True)]
    extra = [(cn, g, k) for cn in a.cn for g in (False, True) for k in a.order_seeds]
    rows = Parallel(n_jobs=a.n_jobs)(delayed(one)(cn, g, a.sets, k) for cn, g, k in jobs + extra)
    rows, shuffled = rows[:len(jobs)], rows[len(jobs):]
    stamp = {"machine": machine(), "date": time.strftime("%Y-%m-%d")}
    append_rows(RESULTS / "gravity.csv", [{**stamp, **r} for r in rows + shuffled])
    print("| C_n [Pa] | σ_c/C_n off | on | Δσ_c | σ_y/C_n off | on | Δσ_y | F_dead / F_c | flags (on) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for off, on in zip(rows[::2], rows[1::2]):
        d = lambda k: 100 * (on[k] / off[k] - 1)   # noqa: E731
        print(f"| {off['cn']:.0e} | {off['sigma_c_over_Cn']:.4f} | {on['sigma_c_over_Cn']:.4f} | {d('sigma_c_over_Cn'):+.2f} % | "
              f"{off['sigma_y_over_Cn']:.4f} | {on['sigma_y_over_Cn']:.4f} | {d('sigma_y_over_Cn'):+.2f} % | "
              f"{on['F_dead'] / on['F_c']:.3g} | {on['flags'] or '-'} |")


if __name__ == "__main__":
    main()
