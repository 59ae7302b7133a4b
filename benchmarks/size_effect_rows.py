"""The size-effect fits docs/paper_study.md quotes, refitted from the committed case rows.

`rockcd size-effect` reads finished sweeps; their results directories are not kept in the repository,
but their cases are (benchmarks/results/resolution.csv, written by benchmarks/case_rows.py). This
script feeds the rows of the size series' studies to the same writer, so the fits, tables and
figures in benchmarks/results/size_effect/ are reproduced from a clean checkout:

    python benchmarks/size_effect_rows.py            # the studies of SERIES, into results/size_effect/

A study of SERIES with no rows in the file is an error, not a shorter series.
"""

from __future__ import annotations

import argparse
import sys

import pandas as pd
from _results import RESULTS

from rockcd.core.report.size_effect import SIZE_COLUMNS, write_size_effect

# the studies of one size series: every cell count at d = 1 m under both loadings, and the discs of the
# 100-cell disc's cell size at d = 2 and 4 m (rate scaled with d; the unscaled ones are another series)
SERIES = tuple(f"resolution_{n}_{mode}" for mode in ("force", "velocity") for n in (100, 400, 800, 1600, 3200)) + (
    "resolution_d2_force", "resolution_d2_velocity", "resolution_d4_force")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--csv", default="resolution.csv", help="file of case rows under benchmarks/results/")
    ap.add_argument("--out", default=str(RESULTS / "size_effect"))
    a = ap.parse_args()
    rows = pd.read_csv(RESULTS / a.csv)
    missing = [s for s in SERIES if s not in set(rows["study"])]
    if missing:
        sys.exit(f"{RESULTS / a.csv} has no rows of {', '.join(missing)}: run and add them (benchmarks/case_rows.py)")
    rows = rows[rows["study"].isin(SERIES)]
    for path in write_size_effect(rows[list(SIZE_COLUMNS)], a.out).values():
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
