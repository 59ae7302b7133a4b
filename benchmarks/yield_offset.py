"""How much a yield strength depends on the yield rule's offset: sigma_y read again at (1 - p), 1 and
(1 + p) x the case's offset on the reaction-travel curve each finished case file stores (no re-run).

The offset rule (docs/run.md, "Two strengths") reads the first flow where the mean reaction falls to
the loading line shifted by u_off. On a curve that keeps rising after first flow (the velocity test
flattening the disc) sigma_y moves a little with u_off; on a curve that climbs in steps (a disc that
flows in bursts) it jumps from one step to the next when u_off, or anything that shifts the curve by a
fraction of a millimetre (a tighter solver tolerance), moves. The spread is the largest
|sigma_y(k u_off) - sigma_y(u_off)| / sigma_y(u_off) over k = 1 - p, 1 + p.

    python benchmarks/yield_offset.py results/resolution_3200_velocity       # every case of a study, summarised
    python benchmarks/yield_offset.py a.h5 b.h5 --probe 0.15
"""

from __future__ import annotations

import argparse
import copy
import math
import statistics
import sys
from pathlib import Path

import numpy as np

import rockcd
from rockcd.core.config import CaseConfig
from rockcd.core.measure import yield_fields


def _case_files(paths: list[str]) -> list[Path]:
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted((p / "cases").glob("*.h5")) if (p / "cases").is_dir() else sorted(p.glob("*.h5"))
            if not found:
                sys.exit(f"{p}: no case files (*.h5) in it or in its cases/ folder")
            out += found
        elif p.is_file():
            out.append(p)
        else:
            sys.exit(f"{p}: no such file or folder")
    return out


def offset_readings(path: Path, probe: float) -> tuple[list[float], float]:
    """sigma_y/C_n at (1 - probe, 1, 1 + probe) x the case's offset, read by the run's own rule
    (rockcd.core.measure.yield_fields, NaN where it finds no yield point before the collapse), and the
    spread (NaN when there is no sigma_y at the case's own offset)."""
    r = rockcd.load(path)
    if r.config["output"]["record_every"] != 1:
        sys.exit(f"{path}: its time series keeps every {r.config['output']['record_every']}-th step "
                 "(output.record_every), not the curve the run read sigma_y on")
    cols = list(r.series.columns)
    rows = r.series.to_numpy(dtype=np.float64, copy=True)
    rows[:, cols.index("F_fixed")] -= float(r.summary.get("F_dead") or 0.0)   # as the run reads it
    vals = []
    for k in (1.0 - probe, 1.0, 1.0 + probe):
        raw = copy.deepcopy(r.config)
        raw["loading"]["yield_offset"] *= k
        y = yield_fields(CaseConfig.from_dict(raw), cols, rows, r.summary["t_fail"], r.sample.diameter,
                         r.summary["n_cells"])
        vals.append(y["sigma_y_over_Cn"])
    own = vals[1]
    if not (own == r.summary["sigma_y_over_Cn"] or (math.isnan(own) and math.isnan(r.summary["sigma_y_over_Cn"]))):
        sys.exit(f"{path}: sigma_y read again ({own}) is not the run's ({r.summary['sigma_y_over_Cn']}): "
                 "the file was written by another version of the rule")
    others = [v for v in (vals[0], vals[2]) if not math.isnan(v)]
    spread = max((abs(v - own) / own for v in others), default=math.nan) if not math.isnan(own) else math.nan
    return vals, spread


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", help="case files, or results folders (their cases/*.h5)")
    ap.add_argument("--probe", type=float, default=0.15, help="share p by which the offset is moved (default 0.15)")
    ap.add_argument("--above", type=float, default=0.10, help="count the cases whose spread exceeds this (0.10)")
    a = ap.parse_args()
    if not 0 < a.probe < 1:
        sys.exit(f"--probe must lie in (0, 1), got {a.probe}")
    groups = [(p, _case_files([p])) for p in a.paths]   # every path checked before any work
    print(f"{'case':44s} sigma_y/C_n at {1 - a.probe:g}, 1, {1 + a.probe:g} x u_off   spread")
    for where, files in groups:
        spreads = []
        for p in files:
            vals, spread = offset_readings(p, a.probe)
            print(f"{p.stem[:44]:44s} {vals[0]:7.3f} {vals[1]:7.3f} {vals[2]:7.3f}   {spread:6.1%}")
            if not math.isnan(spread):
                spreads.append(spread)
        if spreads:
            print(f"{where}: {len(spreads)} of {len(files)} cases with a sigma_y: spread median "
                  f"{statistics.median(spreads):.1%}, max {max(spreads):.1%}, above {a.above:.0%} in "
                  f"{sum(x > a.above for x in spreads)}")
        else:
            print(f"{where}: no case with a sigma_y")
    return 0


if __name__ == "__main__":
    sys.exit(main())
