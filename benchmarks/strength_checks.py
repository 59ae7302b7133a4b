"""How much the studies' strengths depend on the rules that read them: every case of each finished study
checked from the curve its file stores (no re-run) by rockcd.core.check (the reading `rockcd check`
prints case by case).

- sigma_y at (1 - p), 1 and (1 + p) x the case's yield offset. On a curve that keeps rising after first
  flow sigma_y moves a little with the offset; on a curve that climbs in steps (a disc that flows in
  bursts) it jumps from one step to the next. The spread is the largest |sigma_y(k u_off) -
  sigma_y(u_off)| / sigma_y(u_off) over k = 1 - p, 1 + p.
- sigma_c against a near miss of the collapse rule: the first dip of the reaction below 75 % of its
  running peak (the rule fires below 70 %) that recovered to a new peak before the collapse, and the
  sigma_c the summary's own rule reads with the collapse declared there.

    python benchmarks/strength_checks.py results/paper results/paper_replicates ... [--probe 0.15]

One row per study (its name, cells, loading, cases; sigma_y: those with one, the median and largest
spread, how many spread above 10 %, how many lose their yield point at a probe, the worst; sigma_c:
those with one, how many rest on a near miss that reads more than 10 % lower, the largest such rise,
the worst), printed and appended to benchmarks/results/strength_checks.csv; docs/paper_study.md quotes
them (block strength-checks, benchmarks/doc_numbers.py).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from _results import emit
from rockcd.core.case_io import CaseFile
from rockcd.core.check import MOVED, check_case
from rockcd.core.config.case import RESULTS_VERSION
from rockcd.core.failure import FAILURE_DROP
from rockcd.core.near_miss import MARGIN
from rockcd.core.yield_offset import DEFAULT_SHARE, case_files, spread_counts


def _where(r) -> str:
    return f"η = {r.eta:g}, θ = {r.theta:g}°, seed {r.seed}"


def study(results: Path, probe: float) -> dict:
    files, notes = case_files([results])
    for line in notes:
        print(line, flush=True)
    checks, cpu, cfg = [], "", None
    for f in files:
        with CaseFile(f) as cf:
            checks.append(check_case(cf, share=probe))
            cpu = cpu or (cf.machine or {}).get("cpu", "")
            cfg = cfg or cf.config
    name = results.name
    if (results / "sweep.yaml").exists():
        import yaml

        name = (yaml.safe_load((results / "sweep.yaml").read_text()).get("execution") or {}).get("name") or name
    reads = [c.yield_offsets for c in checks]
    finite = [r for r in reads if math.isfinite(r.spread)]
    worst = max(finite, key=lambda r: r.spread, default=None)
    near = [c for c in checks if c.sigma_c_moves()]
    worst_c = max(near, key=lambda c: c.near_miss.rise, default=None)
    return {"machine": cpu, "date": time.strftime("%Y-%m-%d"), "study": name, "results_version": RESULTS_VERSION,
            "cells": cfg["sample"]["n_cells"], "mode": cfg["loading"]["mode"], "probe": probe,
            **spread_counts(reads, above=MOVED),
            "worst": "" if worst is None else _where(worst),
            "worst_values": "" if worst is None else " / ".join(f"{v:.2f}" for v in worst.values),
            "near_miss_below": 1.0 - FAILURE_DROP + MARGIN,
            "with_sigma_c": sum(math.isfinite(c.sigma_c) for c in checks), "near_miss": len(near),
            "near_miss_max": max((c.near_miss.rise for c in near), default=math.nan),
            "near_miss_worst": "" if worst_c is None else (
                f"{_where(worst_c.yield_offsets)}: {worst_c.near_miss.sigma_c_there:.2f} at "
                f"{1e3 * worst_c.near_miss.travel:.3g} mm against {worst_c.sigma_c:.2f}")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", type=Path, help="finished studies' results folders")
    ap.add_argument("--probe", type=float, default=DEFAULT_SHARE, help="share p by which the yield offset is moved")
    ap.add_argument("--no-csv", action="store_true", help="print only")
    a = ap.parse_args()
    rows = [study(d, a.probe) for d in a.results]
    emit(rows, "strength_checks.csv", write=not a.no_csv)


if __name__ == "__main__":
    main()
