"""The stopping rule against the sample size (docs/accuracy.md, "Stopping rule against sample size").

The default case (eta = 1, theta = 0, plain NSGS: solver.acceleration=none, the solver of the
recorded study; a --set solver.acceleration=momentum after it measures the default) at 400, 1,600 and 6,400 cells under
several stopping tests: the Quad tol and the size-scaled Quad tol
(solver.tol_ref_cells). (The Quad tol plus the platens' force balance,
solver.balance_tol, was measured by this script until 1a8ba38: docs/solver.md,
"Measured and removed".)
Each run writes its case file and a JSON sidecar with its CPU time; `table`
reads them all, takes each size's tightest run as the reference and writes
benchmarks/results/stopping.csv and the markdown table.

    OPENBLAS_NUM_THREADS=1 nice -n 19 python benchmarks/stopping.py run DIR --cells 6400 \\
        --set solver.tol=1e-5 --set solver.max_sweeps=10000
    python benchmarks/stopping.py plan                  # the runs of the study, one command each
    python benchmarks/stopping.py table DIR [--csv benchmarks/results/stopping.csv]

Runs of one size share the sample (generated once by each run, same seed).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "benchmarks" / "results" / "stopping.csv"
BOUND = 0.005  # the F_c error a stopping test should keep below, at every size

# The study (what `plan` prints): per size, the settings of each run (besides sample.n_cells).
PLAN = {
    400: [["solver.tol=1e-4"], ["solver.tol=3e-5"], ["solver.tol=1e-5"], ["solver.tol=3e-6"],
          ["solver.tol=1e-6", "solver.max_sweeps=20000"], ["solver.tol=1.5e-5", "solver.tol_ref_cells=400"]],
    1600: [["solver.tol=1e-4"], ["solver.tol=3e-5"], ["solver.tol=1e-5"], ["solver.tol=3e-6"],
           ["solver.tol=1.5e-5", "solver.tol_ref_cells=400"]],
    6400: [["solver.tol=1e-4"], ["solver.tol=3e-5"], ["solver.tol=7.5e-6", "solver.max_sweeps=10000"]],
}


def label(cells: int, sets: list[str]) -> str:
    """A file-name-safe label of one run: the cell count and its settings."""
    s = "_".join(x.replace("solver.", "").replace("=", "") for x in sets) or "default"
    return f"n{cells}_" + re.sub(r"[^A-Za-z0-9_.+-]", "", s)


def cmd_run(args) -> None:
    from rockcd.core.case_io import write_case
    from rockcd.core.config import load_case
    from rockcd.core.methods import run_method

    out = Path(args.dir)
    out.mkdir(parents=True, exist_ok=True)
    name = label(args.cells, args.sets)
    cfg = load_case(None, [f"sample.n_cells={args.cells}", "output.progress=false", "solver.acceleration=none"]
                    + args.sets)
    c0, w0 = time.process_time(), time.perf_counter()
    result = run_method(cfg, progress=False)
    write_case(result, out / f"{name}.h5")
    r = result
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    side = {"label": name, "cells": args.cells, "settings": " ".join(args.sets), "cpu_s": cpu, "wall_s": wall,
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    (out / f"{name}.json").write_text(json.dumps(side, indent=1))
    s = r.summary
    print(f"{name}: F_c={s['F_c']:.6g} sigma_y/Cn={s.get('sigma_y_over_Cn')} cpu={cpu:.0f}s "
          f"flags={','.join(s['flags'])}", flush=True)


def cmd_plan(args) -> None:
    for n, runs in PLAN.items():
        for sets in runs:
            print(f"OPENBLAS_NUM_THREADS=1 nice -n 19 python benchmarks/stopping.py run {args.dir} --cells {n} "
                  + " ".join(f"--set {s}" for s in sets))


def _row(h5: Path, side: dict) -> dict:
    from rockcd.core.case_io import CaseFile

    with CaseFile(h5) as cf:
        s = cf.summary
        cfg = cf.config
        st = {k: np.asarray(cf.dataset(f"solver_stats/{k}", (None,))) for k in ("sweeps", "converged", "residual")}
    sv = cfg["solver"]
    n_steps = len(st["sweeps"])
    # the loading half: the steps up to the peak (t_c), where F_c is made
    h = float(sv["h"])
    k_c = min(n_steps, int(round(float(s["t_c"]) / h))) if s.get("t_c") is not None else n_steps
    res = st["residual"][:k_c]
    res = res[np.isfinite(res)]
    cn_d = float(cfg["material"]["cn"]) * float(cfg["sample"]["diameter"])
    return {
        "cells": side["cells"], "label": side["label"], "settings": side["settings"] or "defaults",
        "tol": float(sv["tol"]), "max_sweeps": int(sv["max_sweeps"]),
        "tol_ref_cells": sv.get("tol_ref_cells"),
        "tol_used": float(s.get("tol_used", sv["tol"])),
        "F_c": float(s["F_c"]), "sigma_c_over_Cn": float(s["sigma_c_over_Cn"]),
        "sigma_y_over_Cn": float(s["sigma_y_over_Cn"]) if s.get("sigma_y_over_Cn") is not None else math.nan,
        "Ec_over_2gamma_d": float(s["Ec_over_2gamma_d"]), "Z_star": float(s["Z_star"]),
        "steps": n_steps, "sweeps_per_step": float(np.mean(st["sweeps"])) if n_steps else math.nan,
        "steps_at_cap_share": float(np.mean(st["converged"][:k_c] == 0)) if k_c else math.nan,
        "balance_median_over_Cnd": float(np.median(res)) / cn_d if len(res) else math.nan,
        "balance_p90_over_Cnd": float(np.quantile(res, 0.9)) / cn_d if len(res) else math.nan,
        "cpu_s": round(side["cpu_s"], 1), "wall_s": round(side["wall_s"], 1),
        "flags": ",".join(s["flags"]), "date": side["date"],
    }


def _tightness(r: dict) -> tuple:
    """Order of the runs of one size: the reference is the tightest Quad tol used (then the larger cap)."""
    return (r["tol_used"], -r["max_sweeps"])


def cmd_table(args) -> None:
    d = Path(args.dir)
    rows = []
    for js in sorted(d.glob("*.json")):
        side = json.loads(js.read_text())
        h5 = js.with_suffix(".h5")
        if h5.exists():
            rows.append(_row(h5, side))
    if not rows:
        raise SystemExit(f"{d}: no finished run (a .json beside its .h5)")
    for n in sorted({r["cells"] for r in rows}):
        g = [r for r in rows if r["cells"] == n]
        ref = min(g, key=_tightness, default=None)
        for r in g:
            r["reference"] = ref["label"] if ref else ""
            for k, e in (("F_c", "dF_c"), ("sigma_y_over_Cn", "dsigma_y"), ("Ec_over_2gamma_d", "dE_c"),
                         ("Z_star", "dZ_star")):
                r[e] = (r[k] / ref[k] - 1.0) if ref and ref[k] else math.nan
    rows.sort(key=lambda r: (r["cells"], -r["tol_used"]))
    import csv

    path = Path(args.csv)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {path}")
    print("| cells | stopping test | F_c [N/m] | ΔF_c | Δσ_y | E_c/2γd | Z* | sweeps/step | steps at cap to t_c "
          "| balance / C_n d (median, p90) | CPU [s] | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ref = r["label"] == r["reference"]
        pct = (lambda x: "ref." if ref else (f"{100 * x:+.2f} %" if math.isfinite(x) else "–"))
        test = r["settings"] + (f" (tol used {r['tol_used']:.3g})" if r["tol_used"] != r["tol"] else "")
        print(f"| {r['cells']:,} | {test} | {r['F_c']:,.0f} | {pct(r['dF_c'])} | {pct(r['dsigma_y'])} "
              f"| {r['Ec_over_2gamma_d']:.3f} | {r['Z_star']:.3f} | {r['sweeps_per_step']:,.0f} "
              f"| {100 * r['steps_at_cap_share']:.0f} % | {r['balance_median_over_Cnd']:.2e}, "
              f"{r['balance_p90_over_Cnd']:.2e} | {r['cpu_s']:,.0f} | {r['flags'] or '–'} |")
    # per size: the Quad tol at which |dF_c| crosses 0.5 % (log-log interpolation between the
    # plain-Quad runs that straddle it; the reference itself is left out)
    for n in sorted({r["cells"] for r in rows}):
        g = sorted((r for r in rows if r["cells"] == n and r["label"] != r["reference"] and math.isfinite(r["dF_c"])),
                   key=lambda r: r["tol_used"])
        hit = next(((a, b) for a, b in zip(g, g[1:]) if abs(a["dF_c"]) <= BOUND < abs(b["dF_c"])), None)
        if hit:
            (a, b), (ea, eb) = hit, (abs(hit[0]["dF_c"]), abs(hit[1]["dF_c"]))
            x = math.log(a["tol_used"]) + (math.log(BOUND) - math.log(ea)) / (math.log(eb) - math.log(ea)) * (
                math.log(b["tol_used"]) - math.log(a["tol_used"]))
            print(f"{n} cells: |dF_c| = {100 * BOUND:g} % at tol ~ {math.exp(x):.2g} (between {a['tol_used']:g} "
                  f"and {b['tol_used']:g})")
        else:
            print(f"{n} cells: no pair of runs straddles |dF_c| = {100 * BOUND:g} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("run", help="one run: its case file and CPU time into DIR")
    p.add_argument("dir")
    p.add_argument("--cells", type=int, required=True)
    p.add_argument("--set", dest="sets", action="append", default=[])
    p.set_defaults(fn=cmd_run)
    p = sub.add_parser("plan", help="print the study's run commands")
    p.add_argument("dir", nargs="?", default="results/stopping")
    p.set_defaults(fn=cmd_plan)
    p = sub.add_parser("table", help="the CSV and markdown table of the finished runs in DIR")
    p.add_argument("dir")
    p.add_argument("--csv", default=str(CSV))
    p.set_defaults(fn=cmd_table)
    args = ap.parse_args()
    args.fn(args)


if __name__ == "__main__":
    main()
