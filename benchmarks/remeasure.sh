#!/usr/bin/env bash
# Re-measure every number README and docs/ quote from whole runs, after a change that moves them
# (a new RESULTS_VERSION, a new default), then write them into the docs:
#
#   bash benchmarks/remeasure.sh [STAGE ...]        # default: every stage, in this order
#   python benchmarks/doc_numbers.py --write
#
# Stages (about 6 h in all on the project's 2-core AMD EPYC VM at results version 3, most of it 6,400 cells):
# (times from the runs of 2026-12-22; the stopping stage's 6,400-cell velocity pair was not run then: guessed
#  at twice its version-2 CPU time, like the runs it was)
#   studies   the paper's studies, timed as a user runs them (docs/paper_study.md)       ~25 min
#   runs      one test at 400 and 1,600 cells, 3 repeats (docs/benchmarks.md)           ~6 min
#   runs6400  one test at 6,400 cells (docs/benchmarks.md)                              ~40 min
#   banded    the banded sweep's whole runs at 1,600 and 6,400 cells (docs/solver.md)   ~30 min
#   accuracy  time step and rate, contact orders at 400 cells, gravity, travel limit   ~15 min
#   orders6400  contact orders at 6,400 cells under the force ramp (docs/accuracy.md)   ~30 min
#   stopping  the stopping table, 400 to 6,400 cells with its tighter runs              ~3 h
#   yade      YADE side by side at 300, 1,000 and 3,000 cells (needs python3-yade)      ~20 min
#
# Benchmarks time: run nothing else on the machine meanwhile. Pairs of runs that the docs quote side by
# side go two at a time (one per core); a timed run of its own goes alone. Logs: $OUT (default
# results/remeasure).
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS=1
OUT=${OUT:-results/remeasure}
mkdir -p "$OUT"
stages=("$@")
[ ${#stages[@]} -eq 0 ] && stages=(studies runs runs6400 banded accuracy orders6400 stopping yade)

pair() {  # two commands side by side, one per core
    "${@:1:$(($# / 2))}" & "${@:$(($# / 2 + 1))}"; wait
}

for stage in "${stages[@]}"; do
    echo "== $stage ($(date -u +%H:%M:%S))"
    case $stage in
    studies)
        for c in paper paper_replicates paper_linear paper_linear_replicates paper_mohr_coulomb; do
            rm -rf "$OUT/study_$c"
            python benchmarks/study_time.py "configs/$c.yaml" --out "$OUT/study_$c" --n-jobs 2 > "$OUT/study_$c.log" 2>&1
        done ;;
    runs)
        python benchmarks/bench_run.py --cells 400 1600 --repeats 3 > "$OUT/runs.log" 2>&1 ;;
    runs6400)
        python benchmarks/bench_run.py --cells 6400 --repeats 1 > "$OUT/runs6400.log" 2>&1 ;;
    banded)
        python benchmarks/bench_run.py --cells 1600 --repeats 2 --set solver.order=banded --threads 2 > "$OUT/banded2.log" 2>&1
        python benchmarks/bench_run.py --cells 1600 --repeats 2 --set solver.order=banded --threads 1 > "$OUT/banded1.log" 2>&1
        python benchmarks/bench_run.py --cells 6400 --repeats 1 --set solver.order=banded --threads 2 > "$OUT/banded6400.log" 2>&1 ;;
    accuracy)
        pair python benchmarks/convergence.py --mode velocity python benchmarks/convergence.py --mode force \
            > "$OUT/convergence.log" 2>&1
        python benchmarks/order_spread.py --seeds 6 > "$OUT/orders.log" 2>&1
        python benchmarks/order_spread.py --seeds 6 --set loading.mode=force >> "$OUT/orders.log" 2>&1
        python benchmarks/gravity.py --order-seeds 0 1 2 > "$OUT/gravity.log" 2>&1
        rm -rf "$OUT/travel"
        for eta in 2 3 4; do for theta in 0 30 60; do
            pair python benchmarks/travel_limit.py run "$OUT/travel" --eta $eta --theta $theta --seed 1 --max-travel 3 \
                 python benchmarks/travel_limit.py run "$OUT/travel" --eta $eta --theta $theta --seed 1 --max-travel 10 \
                 >> "$OUT/travel.log" 2>&1
        done; done
        python benchmarks/travel_limit.py table "$OUT/travel" --csv benchmarks/results/travel_limit.csv >> "$OUT/travel.log" 2>&1 ;;
    orders6400)
        python benchmarks/order_spread.py --seeds 4 --set sample.n_cells=6400 --set loading.mode=force > "$OUT/orders6400.log" 2>&1 ;;
    stopping)
        B=(python benchmarks/bounded_error.py run "$OUT/bounded")
        for cells in 400 1600 6400; do for mode in velocity force; do
            pair "${B[@]}" --cells $cells --mode $mode --tighten 1 "${B[@]}" --cells $cells --mode $mode --tighten 4 \
                >> "$OUT/stopping.log" 2>&1
        done; done
        pair "${B[@]}" --cells 400 --mode velocity --tighten 16 "${B[@]}" --cells 400 --mode force --tighten 16 >> "$OUT/stopping.log" 2>&1
        pair "${B[@]}" --cells 1600 --mode velocity --tighten 16 "${B[@]}" --cells 1600 --mode force --tighten 16 >> "$OUT/stopping.log" 2>&1
        "${B[@]}" --cells 6400 --mode force --tighten 16 >> "$OUT/stopping.log" 2>&1
        python benchmarks/bounded_error.py table "$OUT/bounded" --csv benchmarks/results/bounded_error.csv >> "$OUT/stopping.log" 2>&1 ;;
    yade)
        python benchmarks/peer_yade.py > "$OUT/yade.log" 2>&1 ;;
    *)
        echo "unknown stage '$stage' (studies runs runs6400 banded accuracy orders6400 stopping yade)" >&2; exit 2 ;;
    esac
done
echo "== done ($(date -u +%H:%M:%S)); now: python benchmarks/doc_numbers.py --write"
