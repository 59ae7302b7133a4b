"""The banded sweep's speed against the interleaved one, on one thread and two.

Per cell count, one world per variant (interleave on one thread, banded on one and on two),
each advanced --warm steps (the cold start) and then timed over --steps steps of the loading;
the variants alternate --repeats times so that they share the machine's noise, and the row
gives each one's median time per sweep and the ratios. A sweep of the banded order on any
thread count is the same arithmetic (its sweeps counts are equal), so the ratio of the banded
variants is the threads' speed-up alone; the interleaved order takes other sweeps (another
contact order), so its column compares time per sweep.

    OPENBLAS_NUM_THREADS=1 python benchmarks/threads.py [--cells 400 1600 6400 25600] [--steps 20]

Rows go to benchmarks/results/threads.csv with the machine named and the 1-minute load
average (start / highest / end).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from _results import append_rows
from bench_run import LoadWatch
from rockcd.core.bench.threads import thread_speedups


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="*", default=[400, 1600, 6400, 25600])
    ap.add_argument("--warm", type=int, default=20)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "threads.csv"))
    args = ap.parse_args()
    rows = []
    for n in args.cells:
        load = LoadWatch()
        row = thread_speedups([n], warm=args.warm, steps=args.steps, repeats=args.repeats)[0]
        row["load"] = load.text()
        rows.append(row)
        print(row, flush=True)
    append_rows(args.out, rows)


if __name__ == "__main__":
    main()
