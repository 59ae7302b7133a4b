"""How much the studies' yield strengths depend on the yield rule's offset: every case of each finished
study re-read at (1 - p), 1 and (1 + p) x its offset, from the curve its file stores (no re-run), by
rockcd.core.yield_offset (the reading `rockcd yield-offsets` prints case by case).

The offset rule (docs/run.md, "Two strengths") reads the first flow where the mean reaction falls to
the loading line shifted by u_off. On a curve that keeps rising after first flow (the velocity test
flattening the disc) sigma_y moves a little with u_off; on a curve that climbs in steps (a disc that
flows in bursts) it jumps from one step to the next when u_off, or anything that shifts the curve by a
fraction of a millimetre, moves. The spread is the largest |sigma_y(k u_off) - sigma_y(u_off)| /
sigma_y(u_off) over k = 1 - p, 1 + p.

    python benchmarks/yield_offset.py results/paper results/paper_replicates ... [--probe 0.15]

One row per study (its name, cells, loading, cases, those with a sigma_y, the median and largest
spread, how many spread above 10 %, how many lose their yield point at a probe, the worst case),
printed and appended to benchmarks/results/yield_offset.csv; docs/paper_study.md quotes them (block
yield-offset, benchmarks/doc_numbers.py).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from _results import RESULTS, append_rows
from rockcd.core.case_io import CaseFile
from rockcd.core.config.case import RESULTS_VERSION
from rockcd.core.yield_offset import DEFAULT_SHARE, case_files, read_offsets, spread_counts

ABOVE = 0.10


def study(results: Path, probe: float) -> dict:
    files, notes = case_files([results])
    for line in notes:
        print(line, flush=True)
    reads = [read_offsets(f, share=probe) for f in files]
    with CaseFile(files[0]) as cf:
        cpu = (cf.machine or {}).get("cpu", "")
        cfg = cf.config
    name = results.name
    if (results / "sweep.yaml").exists():
        import yaml

        name = (yaml.safe_load((results / "sweep.yaml").read_text()).get("execution") or {}).get("name") or name
    finite = [r for r in reads if math.isfinite(r.spread)]
    worst = max(finite, key=lambda r: r.spread, default=None)
    return {"machine": cpu, "date": time.strftime("%Y-%m-%d"), "study": name, "results_version": RESULTS_VERSION,
            "cells": cfg["sample"]["n_cells"], "mode": cfg["loading"]["mode"], "probe": probe,
            **spread_counts(reads, above=ABOVE),
            "worst": "" if worst is None else f"η = {worst.eta:g}, θ = {worst.theta:g}°, seed {worst.seed}",
            "worst_values": "" if worst is None else " / ".join(f"{v:.2f}" for v in worst.values)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", type=Path, help="finished studies' results folders")
    ap.add_argument("--probe", type=float, default=DEFAULT_SHARE, help="share p by which the offset is moved")
    ap.add_argument("--no-csv", action="store_true", help="print only")
    a = ap.parse_args()
    rows = [study(d, a.probe) for d in a.results]
    for r in rows:
        print(json.dumps(r, ensure_ascii=False), flush=True)
    if not a.no_csv:
        append_rows(RESULTS / "yield_offset.csv", rows)


if __name__ == "__main__":
    main()
