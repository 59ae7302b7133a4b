"""Do the paper's strength verdicts hold when the rules that read the strengths are moved? Near misses of the
collapse rule read as collapses (sigma_c), and the yield offset moved by -/+ 15 % (sigma_y).

For each finished study: the report's verdicts on sigma_c (rockcd.core.report.findings.evaluate, findings
1-4, the strength findings), first on the table as it is, then as rockcd.core.report.robust reads it
(the report's grey verdicts): with every sigma_c that rests on a near miss of the collapse rule
(rockcd.core.check: a collapse at the first recovered dip below 75 % of the running peak reads it more
than 10 % lower) replaced by that lower reading: what another tolerance or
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
import time
from pathlib import Path

from _results import emit, machine
from rockcd.core.config.case import RESULTS_VERSION
from rockcd.core.report.findings import evaluate
from rockcd.core.report.load import load_results
from rockcd.core.report.robust import judge_readings

# the CSV's names of the readings (rockcd.core.report.robust.READINGS), as the earlier rows have them
READING_NAMES = {"peak_near_miss": "near misses as collapses", "yield_low": "yield offset x 0.85",
                 "yield_high": "yield offset x 1.15"}


def study(results: Path) -> list[dict]:
    res = load_results(results)
    df = res.df
    judged = evaluate(df)
    rows = []
    for key, r in judge_readings(df).items():
        as_run = {f.number: f for f in judged[r["strength"]]}
        rows += [{"strength": "sigma_c" if r["strength"] == "peak" else "sigma_y",
                  "reading": READING_NAMES[key], "cases": len(df), "replaced": r["moved"], "lost": r["lost"],
                  "finding": n, "verdict": as_run[n].verdict, "support": as_run[n].support,
                  "verdict_moved": f.verdict, "support_moved": f.support,
                  "value": as_run[n].value, "value_moved": f.value} for n, f in r["findings"].items()]
    return [{"machine": machine(), "date": time.strftime("%Y-%m-%d"), "study": res.name,
             "results_version": RESULTS_VERSION, **r} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", type=Path, help="finished studies' results folders")
    ap.add_argument("--no-csv", action="store_true", help="print only")
    a = ap.parse_args()
    rows = [r for d in a.results for r in study(d)]
    emit(rows, "rule_verdicts.csv", write=not a.no_csv)


if __name__ == "__main__":
    main()
