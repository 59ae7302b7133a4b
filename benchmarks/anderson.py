"""NSGS and its accelerations (Anderson mixing, momentum) on one Brazilian test, back to back.

Runs the default case (or the one given by --set) once per variant, in one
process, and prints CPU time (time.process_time: the cores may be shared),
steps, sweeps per step, the steps stopped at the sweep cap, F_c and its error against a reference F_c (NSGS at
tol 1e-6: 22,019.5 N/m on the default 400-cell case; --reference for
another), sigma_y / C_n, E_c / (2 gamma d) and Z*. Results are appended to
benchmarks/results/anderson.csv with the machine named. docs/solver.md
("Methods for the step problem") quotes it.

A variant is a space-separated list of KEY=VALUE config overrides.
`--compare A/index.csv B/index.csv` instead prints two sweeps of the same
grid case by case (e.g. configs/paper.yaml run with plain NSGS,
`--set solver.acceleration=none`, and with the default momentum): sigma_c, sigma_y, E_c, sweeps, wall time, flags.

    OPENBLAS_NUM_THREADS=1 python benchmarks/anderson.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/anderson.py --set sample.n_cells=1600 \\
        --reference none "solver.acceleration=none" "" "solver.tol=1e-6"
    rockcd sweep configs/paper.yaml --n-jobs 1 --out results/paper_nsgs --set solver.acceleration=none
    rockcd sweep configs/paper.yaml --n-jobs 1 --out results/paper_mom
    python benchmarks/anderson.py --compare results/paper_nsgs/index.csv results/paper_mom/index.csv
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

from _results import run_variants
from rockcd.core.bench import machine
from rockcd.core.config import load_case
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample

# "" is the default (momentum); plain NSGS is solver.acceleration=none
DEFAULT_VARIANTS = ["solver.acceleration=none"] + [f"solver.acceleration=anderson solver.anderson_memory={m}"
                                                   for m in (3, 5, 10)] + [""]
REFERENCE_400 = 22_019.5  # N/m: F_c of the default case with NSGS at solver.tol=1e-6


def one(base_sets: list[str], variant: str, sample, reference: float | None) -> dict:
    cfg = load_case(None, base_sets + variant.split() + ["output.progress=false"])
    c0 = time.process_time()
    r = run_case(cfg, sample=sample)
    cpu = time.process_time() - c0
    s = r.summary
    capped = int((r.stats["converged"] == 0).sum())  # steps stopped at the sweep cap
    err = None if reference is None else round(100.0 * (s["F_c"] / reference - 1.0), 3)
    return {"variant": variant or "default (NSGS + momentum)", "cpu_s": round(cpu, 2), "steps": s["steps"],
            "sweeps": s["sweeps"], "sweeps_per_step": round(s["sweeps"] / s["steps"], 1),
            "capped_steps": capped,
            "F_c": round(s["F_c"], 1), "F_c_err_pct": err, "sigma_y_over_Cn": round(s["sigma_y_over_Cn"], 4),
            "Ec_over_2gamma_d": round(s["Ec_over_2gamma_d"], 4), "Z_star": round(s["Z_star"], 4),
            "flags": ",".join(s["flags"])}


def compare(path_a: str, path_b: str) -> None:
    """Two sweeps' index.csv side by side, joined on (eta, theta, seed)."""
    def load(p):
        return {(float(r["sample.eta"]), float(r["loading.theta"]), r["sample.seed"]): r
                for r in csv.DictReader(open(p))}

    def num(r, key):
        return float(r[key]) if r.get(key) else math.nan

    a, b = load(path_a), load(path_b)
    print("| eta | theta | sigma_c/C_n A | B | B/A | sigma_y/C_n A | B | E_c/(2 gamma d) A | B | sweeps A | B | "
          "wall s A | B | flags A | B |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k in sorted(set(a) & set(b)):
        x, y = a[k], b[k]
        print(f"| {k[0]:g} | {k[1]:g} | {num(x, 'sigma_c_over_Cn'):.3f} | {num(y, 'sigma_c_over_Cn'):.3f} | "
              f"{num(y, 'sigma_c_over_Cn') / num(x, 'sigma_c_over_Cn'):.3f} | {num(x, 'sigma_y_over_Cn'):.3f} | "
              f"{num(y, 'sigma_y_over_Cn'):.3f} | {num(x, 'Ec_over_2gamma_d'):.2f} | {num(y, 'Ec_over_2gamma_d'):.2f} | "
              f"{x['sweeps']} | {y['sweeps']} | {num(x, 'wall_s'):.1f} | {num(y, 'wall_s'):.1f} | "
              f"{x['flags'] or '-'} | {y['flags'] or '-'} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="*", default=DEFAULT_VARIANTS)
    ap.add_argument("--set", dest="sets", action="append", default=[], help="applied to every variant")
    ap.add_argument("--reference", default=str(REFERENCE_400),
                    help="reference F_c [N/m] for the error column ('none': no error column)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "anderson.csv"))
    ap.add_argument("--compare", nargs=2, metavar=("A_INDEX_CSV", "B_INDEX_CSV"),
                    help="print two sweeps' index.csv case by case instead of running")
    args = ap.parse_args()
    if args.compare:
        compare(*args.compare)
        return
    reference = None if args.reference == "none" else float(args.reference)
    m = machine()
    sample = load_or_generate_sample(load_case(None, args.sets + ["output.progress=false"]))
    print("| variant | CPU s | steps | sweeps/step | steps at the cap | F_c [N/m] | F_c error | sigma_y/C_n | "
          "E_c/(2 gamma d) | Z* | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    def line(row):
        err = "-" if row["F_c_err_pct"] is None else f"{row['F_c_err_pct']:+.2f} %"
        return (f"| {row['variant']} | {row['cpu_s']:.1f} | {row['steps']} | {row['sweeps_per_step']:.0f} | "
                f"{row['capped_steps']} | "
                f"{row['F_c']:,.1f} | {err} | {row['sigma_y_over_Cn']:.4f} | {row['Ec_over_2gamma_d']:.3f} | "
                f"{row['Z_star']:.3f} | {row['flags'] or '-'} |")

    run_variants(m, args.sets, args.variants, lambda v: one(args.sets, v, sample, reference), line, args.out)


if __name__ == "__main__":
    main()
