"""Re-read the yield strength of finished case files from their stored time series.

The yield entries of a summary (F_y, sigma_y, ..., rockcd.core.measure.yield_fields) are a
function of the stored series alone, so a change of the yield rule does not need the runs
again: this rewrites those entries (and the no_yield flag) in every case file of a results
directory, and in its index.csv, and prints each case whose sigma_y changed. A case file is
rewritten through a temporary copy and a rename (never half-written). Cases with another
rule's parameter (loading.yield_offset) keep their own.

    python benchmarks/reread_yield.py results/paper_replicates [--dry-run]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shutil
from pathlib import Path

import h5py
import numpy as np

from rockcd.core.config import CaseConfig
from rockcd.core.files import json_safe
from rockcd.core.measure import yield_fields


def reread(path: Path, dry: bool) -> tuple[dict, dict] | None:
    with h5py.File(path, "r") as f:
        cfg = CaseConfig.from_dict(json.loads(f.attrs["config_json"]))
        summary = json.loads(f.attrs["summary_json"])
        cols = f["series"].attrs["columns"].split(",")
        series = np.column_stack([f["series"][c][()] for c in cols])
    if summary.get("F_dead"):   # a gravity run: the rule reads the reaction less the dead weight (measure.summarize)
        series[:, cols.index("F_fixed")] -= float(summary["F_dead"])
    new = yield_fields(cfg, cols, series, summary.get("t_fail"), float(cfg.sample.diameter),
                       n_cells=int(summary["n_cells"]))
    old = {k: summary.get(k) for k in new}
    flags = [x for x in summary["flags"] if x != "no_yield"] + (["no_yield"] if math.isnan(new["F_y"]) else [])
    same = all(_eq(old[k], new[k]) for k in new) and flags == summary["flags"]
    if same:
        return None
    if not dry:
        summary.update(new)
        summary["flags"] = flags
        tmp = path.with_name(path.name + ".reread.tmp")
        shutil.copyfile(path, tmp)
        with h5py.File(tmp, "r+") as f:
            f.attrs["summary_json"] = json.dumps(json_safe(summary), sort_keys=True)
            g = f["summary"]
            for k, v in new.items():
                g.attrs[k] = v
            g.attrs["flags"] = ",".join(flags)
        os.replace(tmp, path)
    return old, new


def _eq(a, b) -> bool:
    if a is None:
        return False
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or a == b


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--dry-run", action="store_true")
    args = ap.parse_args()
    rd = Path(args.results)
    changed = {}
    for path in sorted((rd / "cases").glob("*.h5")):
        got = reread(path, args.dry_run)
        if got:
            old, new = got
            changed[path.stem] = new
            print(f"{path.stem}: sigma_y/C_n {old['sigma_y_over_Cn']} -> {new['sigma_y_over_Cn']:.4f} "
                  f"(travel {old['disp_y']} -> {new['disp_y']:.4g} m)")
    index = rd / "index.csv"
    if changed and index.exists() and not args.dry_run:
        rows = list(csv.DictReader(index.open()))
        for r in rows:
            for k, v in changed.get(r["case_id"], {}).items():
                if k in r:
                    r[k] = repr(float(v))
        tmp = index.with_name("index.csv.reread.tmp")
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, index)
    print(f"{len(changed)} case(s) {'would change' if args.dry_run else 'rewritten'}")


if __name__ == "__main__":
    main()
