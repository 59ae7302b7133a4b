"""NSGS and its accelerations (Anderson mixing, momentum) on one Brazilian test, back to back.

Runs the default case (or the one given by --set) once per variant, in one
process, and prints CPU time (time.process_time: the cores may be shared),
steps, sweeps per step, the steps stopped at the sweep cap, F_c and its error against a reference F_c (NSGS at
tol 1e-6: 22,019.5 N/m on the default 400-cell case; --reference for
another), sigma_y / C_n, E_c / (2 gamma d) and Z*. Results are appended to
benchmarks/results/anderson.csv with the machine named. docs/solver.md
("Methods for the step problem") quotes it.

A variant is a space-separated list of KEY=VALUE config overrides.

    OPENBLAS_NUM_THREADS=1 python benchmarks/anderson.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/anderson.py --set sample.n_cells=1600 \\
        --reference none "" "solver.momentum=true" "solver.momentum=true solver.tol=1e-6"
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _results import append_rows
from rockcd.core.bench import machine
from rockcd.core.config import load_case
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample

DEFAULT_VARIANTS = ["", "solver.anderson=3", "solver.anderson=5", "solver.anderson=10", "solver.momentum=true"]
REFERENCE_400 = 22_019.5  # N/m: F_c of the default case with NSGS at solver.tol=1e-6


def one(base_sets: list[str], variant: str, sample, reference: float | None) -> dict:
    cfg = load_case(None, base_sets + variant.split() + ["output.progress=false"])
    c0 = time.process_time()
    r = run_case(cfg, sample=sample)
    cpu = time.process_time() - c0
    s = r.summary
    capped = int((r.stats["converged"] == 0).sum())  # steps stopped at the sweep cap
    err = None if reference is None else round(100.0 * (s["F_c"] / reference - 1.0), 3)
    return {"variant": variant or "nsgs (default)", "cpu_s": round(cpu, 2), "steps": s["steps"],
            "sweeps": s["sweeps"], "sweeps_per_step": round(s["sweeps"] / s["steps"], 1),
            "capped_steps": capped,
            "F_c": round(s["F_c"], 1), "F_c_err_pct": err, "sigma_y_over_Cn": round(s["sigma_y_over_Cn"], 4),
            "Ec_over_2gamma_d": round(s["Ec_over_2gamma_d"], 4), "Z_star": round(s["Z_star"], 4),
            "flags": ",".join(s["flags"])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="*", default=DEFAULT_VARIANTS)
    ap.add_argument("--set", dest="sets", action="append", default=[], help="applied to every variant")
    ap.add_argument("--reference", default=str(REFERENCE_400),
                    help="reference F_c [N/m] for the error column ('none': no error column)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "anderson.csv"))
    args = ap.parse_args()
    reference = None if args.reference == "none" else float(args.reference)
    m = machine()
    sample = load_or_generate_sample(load_case(None, args.sets + ["output.progress=false"]))
    rows = []
    print("| variant | CPU s | steps | sweeps/step | steps at the cap | F_c [N/m] | F_c error | sigma_y/C_n | "
          "E_c/(2 gamma d) | Z* | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for v in args.variants:
        row = {"machine": m, "date": time.strftime("%Y-%m-%d"), "case": " ".join(args.sets) or "default",
               **one(args.sets, v, sample, reference)}
        rows.append(row)
        err = "-" if row["F_c_err_pct"] is None else f"{row['F_c_err_pct']:+.2f} %"
        print(f"| {row['variant']} | {row['cpu_s']:.1f} | {row['steps']} | {row['sweeps_per_step']:.0f} | "
              f"{row['capped_steps']} | "
              f"{row['F_c']:,.1f} | {err} | {row['sigma_y_over_Cn']:.4f} | {row['Ec_over_2gamma_d']:.3f} | "
              f"{row['Z_star']:.3f} | {row['flags'] or '-'} |", flush=True)
    append_rows(args.out, rows)


if __name__ == "__main__":
    main()
