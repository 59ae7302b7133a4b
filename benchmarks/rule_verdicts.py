"""Do the paper's strength verdicts hold when the rules that read the strengths are moved? Near misses of the
collapse rule read as collapses (sigma_c), and the yield offset moved by -/+ 15 % (sigma_y).

For each finished study: the report's verdicts on sigma_c (rockcd.core.report.findings.evaluate, findings
1-4, the strength findings), first on the table as it is, then with every sigma_c that rests on a near
miss of the collapse rule (rockcd.core.check: a collapse at the first recovered dip below 75 % of the
running peak reads it more than 10 % lower) replaced by that lower reading: what another tolerance or
contact order could have reported for those cases. Only sigma_c is replaced (t_c, Z* and the energies
stay the run's); cases without a near miss keep their own. The same for the verdicts on sigma_y, with
every case's sigma_y read at 0.85 and at 1.15 x its yield offset (rockcd.core.check; a case without a
yield point there has none).

    python benchmarks/rule_verdicts.py results/paper results/paper_replicates

Prints one row per study, reading and finding and appends them to benchmarks/results/rule_verdicts.csv;
docs/paper_study.md quotes them (block rule-verdicts, benchmarks/doc_numbers.py).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from _results import RESULTS, append_rows, machine
from rockcd.core.case_io import CaseFile
from rockcd.core.check import MOVED, check_case
from rockcd.core.config.case import RESULTS_VERSION
from rockcd.core.report.findings import evaluate
from rockcd.core.report.load import load_results
from rockcd.core.yield_offset import DEFAULT_SHARE

STRENGTH_FINDINGS = (1, 2, 3, 4)


def study(results: Path) -> list[dict]:
    res = load_results(results)
    df = res.df
    moved = (df["sigma_c_over_Cn"].astype(float) > (1.0 + MOVED) * df["sigma_c_near_miss"].astype(float)).to_numpy()
    low = df.copy()
    low.loc[moved, "sigma_c_over_Cn"] = df.loc[moved, "sigma_c_near_miss"]
    judged = evaluate(df)
    as_run = {f.number: f for f in judged["peak"]}
    at_miss = {f.number: f for f in evaluate(low)["peak"]}
    rows = [{"strength": "sigma_c", "reading": "near misses as collapses", "cases": len(df), "replaced": int(moved.sum()),
             "lost": 0,
             "finding": n, "verdict": as_run[n].verdict, "support": as_run[n].support,
             "verdict_moved": at_miss[n].verdict, "support_moved": at_miss[n].support,
             "value": as_run[n].value, "value_moved": at_miss[n].value} for n in STRENGTH_FINDINGS]
    # sigma_y at the probe offsets, case by case from the files
    probes = {}
    for cid in df["case_id"]:
        with CaseFile(res.path(cid)) as cf:
            r = check_case(cf).yield_offsets
        probes[cid] = dict(zip((o / r.offset for o in r.offsets), r.values))
    y_run = {f.number: f for f in judged["yield"]}
    for k in (1.0 - DEFAULT_SHARE, 1.0 + DEFAULT_SHARE):
        alt = df.copy()
        alt["sigma_y_over_Cn"] = [next(v for f, v in probes[c].items() if abs(f - k) < 1e-9) for c in df["case_id"]]
        changed = int((~np.isclose(alt["sigma_y_over_Cn"], df["sigma_y_over_Cn"], rtol=0, atol=0, equal_nan=True)).sum())
        lost = int((alt["sigma_y_over_Cn"].isna() & df["sigma_y_over_Cn"].notna()).sum())
        y_alt = {f.number: f for f in evaluate(alt)["yield"]}
        rows += [{"strength": "sigma_y", "reading": f"yield offset x {k:g}", "cases": len(df), "replaced": changed,
                  "lost": lost,
                  "finding": n, "verdict": y_run[n].verdict, "support": y_run[n].support,
                  "verdict_moved": y_alt[n].verdict, "support_moved": y_alt[n].support,
                  "value": y_run[n].value, "value_moved": y_alt[n].value} for n in STRENGTH_FINDINGS]
    return [{"machine": machine(), "date": time.strftime("%Y-%m-%d"), "study": res.name,
             "results_version": RESULTS_VERSION, **r} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", type=Path, help="finished studies' results folders")
    ap.add_argument("--no-csv", action="store_true", help="print only")
    a = ap.parse_args()
    rows = [r for d in a.results for r in study(d)]
    for r in rows:
        print(json.dumps(r, ensure_ascii=False), flush=True)
    if not a.no_csv:
        append_rows(RESULTS / "rule_verdicts.csv", rows)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
