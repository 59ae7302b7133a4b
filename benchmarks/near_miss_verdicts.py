"""Do the paper's strength verdicts hold when the collapse rule's near misses are read as collapses?

For each finished study: the report's verdicts on sigma_c (rockcd.core.report.findings.evaluate, findings
1-4, the strength findings), first on the table as it is, then with every sigma_c that rests on a near
miss of the collapse rule (rockcd.core.check: a collapse at the first recovered dip below 75 % of the
running peak reads it more than 10 % lower) replaced by that lower reading: what another tolerance or
contact order could have reported for those cases. Only sigma_c is replaced (t_c, Z* and the energies
stay the run's); cases without a near miss keep their own.

    python benchmarks/near_miss_verdicts.py results/paper results/paper_replicates

Prints one row per study and finding and appends them to benchmarks/results/near_miss_verdicts.csv;
docs/paper_study.md quotes them (block near-miss-verdicts, benchmarks/doc_numbers.py).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from _results import RESULTS, append_rows, machine
from rockcd.core.check import MOVED
from rockcd.core.config.case import RESULTS_VERSION
from rockcd.core.report.findings import evaluate
from rockcd.core.report.load import load_results

STRENGTH_FINDINGS = (1, 2, 3, 4)


def study(results: Path) -> list[dict]:
    res = load_results(results)
    df = res.df
    moved = (df["sigma_c_over_Cn"].astype(float) > (1.0 + MOVED) * df["sigma_c_near_miss"].astype(float)).to_numpy()
    low = df.copy()
    low.loc[moved, "sigma_c_over_Cn"] = df.loc[moved, "sigma_c_near_miss"]
    as_run = {f.number: f for f in evaluate(df)["peak"]}
    at_miss = {f.number: f for f in evaluate(low)["peak"]}
    name = res.name
    return [{"machine": machine(), "date": time.strftime("%Y-%m-%d"), "study": name, "results_version": RESULTS_VERSION,
             "cases": len(df), "replaced": int(moved.sum()), "finding": n,
             "verdict": as_run[n].verdict, "support": as_run[n].support,
             "verdict_near_miss": at_miss[n].verdict, "support_near_miss": at_miss[n].support,
             "value": as_run[n].value, "value_near_miss": at_miss[n].value}
            for n in STRENGTH_FINDINGS]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", type=Path, help="finished studies' results folders")
    ap.add_argument("--no-csv", action="store_true", help="print only")
    a = ap.parse_args()
    rows = [r for d in a.results for r in study(d)]
    for r in rows:
        print(json.dumps(r, ensure_ascii=False), flush=True)
    if not a.no_csv:
        append_rows(RESULTS / "near_miss_verdicts.csv", rows)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
