"""Wall time and outcome of a whole study: `rockcd sweep CONFIG` into a fresh results directory.

Times the sweep as a user runs it (a subprocess, the CLI), then counts from its index.csv the cases
that are ok, flagged and failed and the peaks read at a cut-off (sigma_c_censored: lower bounds), and
appends one row to benchmarks/results/studies.csv with the machine, the date and the load average
over the run. Then `rockcd report` (not timed) and one row per finding and strength of its
findings.json to benchmarks/results/verdicts.csv: the verdict, its bootstrap support and how many of
the values behind it are lower bounds (docs/paper_study.md quotes both through
benchmarks/doc_numbers.py).

    OPENBLAS_NUM_THREADS=1 python benchmarks/study_time.py configs/paper.yaml --out /tmp/paper --n-jobs 2
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from _results import RESULTS, append_rows, machine


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config")
    ap.add_argument("--out", required=True, help="a results directory that does not exist yet")
    ap.add_argument("--n-jobs", type=int, default=2)
    a = ap.parse_args()
    out = Path(a.out)
    if out.exists():
        sys.exit(f"{out} exists: a study is timed from scratch, into a fresh directory")
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    rc = subprocess.call(["rockcd", "sweep", a.config, "--out", str(out), "--n-jobs", str(a.n_jobs), "--no-progress"])
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    with (out / "index.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    count = lambda s: sum(r["status"] == s for r in rows)  # noqa: E731
    row = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "config": a.config, "cases": len(rows),
           "n_jobs": a.n_jobs, "wall_s": round(wall, 1), "ok": count("ok"), "flagged": count("flagged"),
           "failed": count("error"), "censored": sum(r.get("sigma_c_censored") == "True" for r in rows),
           "load": f"load average {load0:.1f} at the start, {load1:.1f} at the end", "exit": rc}
    append_rows(RESULTS / "studies.csv", [row])
    print(row)
    subprocess.check_call(["rockcd", "report", str(out)])
    found = json.loads((out / "report" / "findings.json").read_text())
    verdicts = [{"machine": row["machine"], "date": row["date"], "config": a.config, "strength": strength,
                 "number": f["number"], "verdict": f["verdict"], "support": f["support"],
                 "data_verdict": f["data_verdict"], "lower_bounds": f["censored"]["lower_bounds"],
                 "values": f["censored"]["values"], "value": f["value"]}
                for strength, key in (("sigma_y", "findings_yield"), ("sigma_c", "findings"))
                for f in found[key]]
    append_rows(RESULTS / "verdicts.csv", verdicts)
    return 0


if __name__ == "__main__":
    sys.exit(main())
