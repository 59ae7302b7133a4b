"""The default stopping rule's error at every size (docs/accuracy.md, "Stopping rule against sample size").

For each cell count and loading mode, the default case (eta = 1, theta = 0, seed 1) at the default
solver settings and at a 4x tighter tolerance (the same size-aware rule): F_c, sigma_y and E_c and
their differences, the sweeps and the CPU time. One process per run (`run`), so that runs can go
side by side; `table` collects the JSON rows into benchmarks/results/bounded_error.csv and prints
the table. A run at 16x tighter (`--tighten 16`), where there is one, is compared too: it says
whether the 4x tighter run is itself converged (a 4x test can understate the error when each 4x
step closes only part of the remaining gap).

    OPENBLAS_NUM_THREADS=1 python benchmarks/bounded_error.py run DIR --cells 1600 --mode force --tighten 4
    python benchmarks/bounded_error.py plan DIR       # one command per run of the study
    python benchmarks/bounded_error.py table DIR
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _results import machine

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "benchmarks" / "results" / "bounded_error.csv"
SIZES = (400, 1600, 6400)
MODES = ("velocity", "force")
KEYS = ("F_c", "sigma_y_over_Cn", "Ec_over_2gamma_d")
BOUND = 0.005


def name(cells: int, mode: str, tighten: float, sets: list[str]) -> str:
    extra = "_".join(s.replace("=", "") for s in sets)
    return f"n{cells}_{mode}_t{tighten:g}" + (f"_{extra}" if extra else "")


def cmd_run(a) -> None:
    from rockcd.core.config import load_case
    from rockcd.core.run import run_case

    base = load_case(None, [f"sample.n_cells={a.cells}", f"loading.mode={a.mode}", "output.progress=false"] + a.set)
    cfg = base.with_overrides({"solver.tol": base.solver.tol / a.tighten})
    c0 = time.process_time()
    s = run_case(cfg).summary
    row = {"cells": a.cells, "mode": a.mode, "tighten": a.tighten, "sets": " ".join(a.set), "tol": cfg.solver.tol,
           "tol_used": s["tol_used"], **{k: s[k] for k in KEYS}, "sweeps": s["sweeps"], "steps": s["steps"],
           "cpu_s": round(time.process_time() - c0, 1), "flags": ",".join(s["flags"]), "machine": machine(),
           "date": time.strftime("%Y-%m-%d")}
    out = Path(a.dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name(a.cells, a.mode, a.tighten, a.set)}.json").write_text(json.dumps(row))
    print(json.dumps(row), flush=True)


def cmd_plan(a) -> None:
    for n in SIZES:
        for mode in MODES:
            for t in (1, 4):
                print(f"OPENBLAS_NUM_THREADS=1 python benchmarks/bounded_error.py run {a.dir} --cells {n} "
                      f"--mode {mode} --tighten {t}")


def cmd_table(a) -> None:
    import csv

    rows = [json.loads(p.read_text()) for p in sorted(Path(a.dir).glob("*.json"))]
    out = []
    for r in rows:
        if r["tighten"] != 1:
            continue
        def tighter(t: float) -> dict | None:
            return next((q for q in rows if q["cells"] == r["cells"] and q["mode"] == r["mode"]
                         and q["sets"] == r["sets"] and q["tighten"] == t), None)

        def rel(ref: dict | None) -> dict:
            return {k: (r[k] / ref[k] - 1.0) if ref and ref[k] else float("nan") for k in KEYS}

        ref, ref16 = tighter(4), tighter(16)      # 16x: optional, whether the 4x run is itself converged
        out.append({**r, **{f"d_{k}": v for k, v in rel(ref).items()}, "ref_sweeps": ref and ref["sweeps"],
                    "ref_cpu_s": ref and ref["cpu_s"], "ref_flags": ref and ref["flags"],
                    **{f"d16_{k}": v for k, v in rel(ref16).items()}, "ref16_flags": ref16 and ref16["flags"]})
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(out[0]))
            w.writeheader()
            w.writerows(out)
    print("| cells | mode | tol used | F_c [N/m] | ΔF_c | Δσ_y | ΔE_c | sweeps (4× tighter) | CPU s (4× tighter) | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(out, key=lambda r: (r["mode"], r["cells"])):
        print(f"| {r['cells']:,} | {r['mode']} | {r['tol_used']:.3g} | {r['F_c']:,.0f} | {100 * r['d_F_c']:+.2f} % | "
              f"{100 * r['d_sigma_y_over_Cn']:+.2f} % | {100 * r['d_Ec_over_2gamma_d']:+.2f} % | "
              f"{r['sweeps']:,} ({r['ref_sweeps']:,}) | {r['cpu_s']:.0f} ({r['ref_cpu_s']:.0f}) | {r['flags'] or '-'} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("dir")
    r.add_argument("--cells", type=int, required=True)
    r.add_argument("--mode", choices=MODES, required=True)
    r.add_argument("--tighten", type=float, default=1.0)
    r.add_argument("--set", action="append", default=[])
    r.set_defaults(fn=cmd_run)
    q = sub.add_parser("plan")
    q.add_argument("dir")
    q.set_defaults(fn=cmd_plan)
    t = sub.add_parser("table")
    t.add_argument("dir")
    t.add_argument("--csv", default=None)
    t.set_defaults(fn=cmd_table)
    a = p.parse_args()
    a.fn(a)


if __name__ == "__main__":
    main()
