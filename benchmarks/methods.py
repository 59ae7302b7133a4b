"""The methods for a step's contact problem on one Brazilian test, side by side.

Runs the default case (or the one given by --set) once per variant and prints
F_c, E_c, Z*, steps, sweeps (Newton: iterations + fallback sweeps), the Newton
steps that fell back to NSGS, the platens' force balance over the loading half
of the run (stats.residual / C_n d: median, 90th percentile, max), wall and CPU
time. Results are appended to benchmarks/results/methods.csv with the machine
named. docs/solver.md ("Methods for the step problem") quotes it.

A variant is a space-separated list of KEY=VALUE config overrides; two keys
of the C settings that the config does not expose are accepted too:
`compliance=K` and `max_iterations=N` (the Newton method's kappa and cap).

    OPENBLAS_NUM_THREADS=1 python benchmarks/methods.py \\
        "" "solver.method=newton" "solver.method=newton compliance=1e-3" \\
        "solver.tol=1e-3 solver.balance_tol=1e-3"
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from _results import run_variants
from rockcd.core import run as run_module
from rockcd.core.bench import machine
from rockcd.core.config import load_case
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample

C_KEYS = {"compliance": float, "max_iterations": int}


def one(base_sets: list[str], variant: str, sample=None) -> dict:
    sets, c_over = [], {}
    for item in variant.split():
        k, v = item.split("=", 1)
        if k in C_KEYS:
            c_over[k] = C_KEYS[k](v)
        else:
            sets.append(item)
    cfg = load_case(None, base_sets + sets + ["output.progress=false"])
    if sample is None:
        sample = load_or_generate_sample(cfg)
    original = run_module.solver_settings

    def patched(c, cell_size, *rest):
        s = original(c, cell_size, *rest)
        for k, v in c_over.items():
            setattr(s, k, v)
        return s

    run_module.solver_settings = patched
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        r = run_case(cfg, sample=sample)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    finally:
        run_module.solver_settings = original
    s, st = r.summary, r.stats
    bal = st["residual"][: max(1, len(st) // 2)] / (cfg.material.cn * sample.diameter)
    newton = cfg.solver.method == "newton"
    return {"variant": variant or "default", "F_c": round(s["F_c"], 2), "sigma_c_over_Cn": round(s["sigma_c_over_Cn"], 4),
            "Ec_over_2gamma_d": round(s["Ec_over_2gamma_d"], 4), "Z_star": round(s["Z_star"], 4),
            "steps": s["steps"], "sweeps": s["sweeps"], "fallback_steps": int(st["fallback"].sum()),
            "balance_median": float(np.median(bal)), "balance_p90": float(np.percentile(bal, 90)),
            "balance_max": float(bal.max()), "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
            "flags": ",".join(s["flags"]), "balance_meaningful": not newton}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="*", default=["", "solver.method=newton"])
    ap.add_argument("--set", dest="sets", action="append", default=[], help="applied to every variant")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "methods.csv"))
    args = ap.parse_args()
    m = machine()
    sample = load_or_generate_sample(load_case(None, args.sets + ["output.progress=false"]))
    run_variants(m, args.sets, args.variants, lambda v: one(args.sets, v, sample), lambda row: (
        f"{row['variant']:<45} F_c {row['F_c']:>10.1f}  steps {row['steps']:>4}  sweeps {row['sweeps']:>8}  "
        f"fallback {row['fallback_steps']:>4}  balance/C_n d median {row['balance_median']:.2e} "
        f"p90 {row['balance_p90']:.2e}  wall {row['wall_s']:.1f} s  cpu {row['cpu_s']:.1f} s  "
        f"{row['flags'] or '-'}"), args.out)


if __name__ == "__main__":
    main()
