"""One row per case of finished studies, for the docs' tables of studies that are not the paper's grid
(the brittle limit, the resolution study, the loose solver): appended to benchmarks/results/NAME.csv with the machine,
the date and the study, which benchmarks/doc_numbers.py aggregates (means and intervals over seeds).

    python benchmarks/case_rows.py /work/remeasure/r_brittle_limit --csv brittle_limit.csv
    python benchmarks/case_rows.py results/resolution_* --csv resolution.csv
    python benchmarks/case_rows.py results/paper_loose_solver --csv loose_solver.csv

A study's rows replace the rows the file holds of the same study.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

from _results import RESULTS, machine

from rockcd.core.files import write_csv
from rockcd.core.report.load import load_results

COLUMNS = ("eta", "theta", "seed", "n_cells", "diameter", "sigma_y_over_Cn", "sigma_c_over_Cn", "sigma_c_censored",
           "t_c", "disp_c", "disp_y", "Z_star", "steps", "sweeps", "wall_s", "tol_used",
           "F_peak_raw")   # the largest reaction, kept where sigma_c is refused (a runaway): what it would have read


def rows_of(results_dir: str) -> list[dict]:
    res = load_results(results_dir)
    if res.df.empty:
        raise SystemExit(f"{results_dir}: no readable case")
    for p in res.problems:
        print(f"left out: {p['case_id']}: {p['problem']}")
    base = res.base
    out = []
    for r in res.df.to_dict("records"):
        def cfg(key: str, default):
            v = r.get(key)
            return default if v is None or (isinstance(v, float) and math.isnan(v)) else v
        row = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "study": res.name,
               "ref_cells": base.sample.n_cells, "mode": cfg("loading.mode", base.loading.mode),
               "delta_c": float(cfg("material.delta_c", base.material.delta_c or 2 * base.material.gamma
                                    / base.material.cn)),
               "tol": float(cfg("solver.tol", base.solver.tol)),
               "max_sweeps": int(cfg("solver.max_sweeps", base.solver.max_sweeps)),
               "cn": float(cfg("material.cn", base.material.cn)),
               "velocity": float(cfg("loading.velocity", base.loading.velocity)),
               "force_rate": float(cfg("loading.force_rate", base.loading.force_rate))}
        row.update({k: r.get(k) for k in COLUMNS})
        row["flags"] = r.get("flags") if isinstance(r.get("flags"), str) else ""
        out.append(row)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="results directories of finished sweeps")
    ap.add_argument("--csv", required=True, help="file name under benchmarks/results/")
    a = ap.parse_args()
    rows = [row for d in a.results for row in rows_of(d)]
    path = RESULTS / a.csv
    kept = []
    if path.exists():   # a study's new rows replace its old ones (the same day's included)
        with path.open(newline="") as f:
            kept = [r for r in csv.DictReader(f) if r["study"] not in {row["study"] for row in rows}]
    write_csv(kept + rows, path, cell=lambda v: "" if v is None else v)   # atomic: a stopped run leaves the old file
    print(f"{len(rows)} rows from {len(a.results)} studies -> {RESULTS / a.csv}")


if __name__ == "__main__":
    main()
