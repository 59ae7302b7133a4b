"""Does a longer travel limit reach a true peak? (docs/accuracy.md, "The travel limit")

The cases the paper study cuts off at the travel limit (theta = 0 and 30 deg, eta > 1): each run at
loading.max_travel = 3 (the default: 3 delta_c) and at 10 (the 0.1 d cap of the 1 m disc), with the
rule that ended it, the peak, its travel and whether the run was cut off. One JSON row per run on
stdout and into DIR; `table` collects them.

    OPENBLAS_NUM_THREADS=1 python benchmarks/travel_limit.py run DIR --eta 3 --theta 0 --seed 1 --max-travel 10
    python benchmarks/travel_limit.py plan DIR
    python benchmarks/travel_limit.py table DIR [--csv benchmarks/results/travel_limit.csv]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

KEYS = ("sigma_c_over_Cn", "sigma_y_over_Cn", "disp_c", "failure_rule", "sigma_c_censored", "Ec_over_2gamma_d",
        "Z_star", "steps", "sweeps")


def cmd_run(a) -> None:
    from rockcd.core.config import load_case
    from rockcd.core.run import run_case

    cfg = load_case(None, [f"sample.eta={a.eta}", f"loading.theta={a.theta}", f"sample.seed={a.seed}",
                           f"loading.max_travel={a.max_travel}", "output.progress=false"])
    c0 = time.process_time()
    s = run_case(cfg).summary
    row = {"eta": a.eta, "theta": a.theta, "seed": a.seed, "max_travel": a.max_travel, **{k: s[k] for k in KEYS},
           "flags": ",".join(s["flags"]), "cpu_s": round(time.process_time() - c0, 1)}
    Path(a.dir).mkdir(parents=True, exist_ok=True)
    (Path(a.dir) / f"e{a.eta:g}_t{a.theta:g}_s{a.seed}_m{a.max_travel:g}.json").write_text(json.dumps(row))
    print(json.dumps(row), flush=True)


def cmd_plan(a) -> None:
    for eta in (2, 3, 4):
        for theta in (0, 30):
            for seed in (1, 2):
                for m in (3, 10):
                    print(f"OPENBLAS_NUM_THREADS=1 python benchmarks/travel_limit.py run {a.dir} --eta {eta} "
                          f"--theta {theta} --seed {seed} --max-travel {m}")


def cmd_table(a) -> None:
    import csv

    rows = sorted((json.loads(p.read_text()) for p in Path(a.dir).glob("*.json")),
                  key=lambda r: (r["eta"], r["theta"], r["seed"], r["max_travel"]))
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    print("| η | θ | seed | limit [δ_c] | σ_c/C_n | travel at F_c [mm] | rule | cut off | σ_y/C_n | E_c/2γd |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['eta']:g} | {r['theta']:g}° | {r['seed']} | {r['max_travel']:g} | {r['sigma_c_over_Cn']:.3f} | "
              f"{1e3 * r['disp_c']:.1f} | {r['failure_rule']} | {'yes' if r['sigma_c_censored'] else 'no'} | "
              f"{r['sigma_y_over_Cn']:.3f} | {r['Ec_over_2gamma_d']:.2f} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("dir")
    r.add_argument("--eta", type=float, required=True)
    r.add_argument("--theta", type=float, required=True)
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--max-travel", type=float, default=3.0)
    r.set_defaults(fn=cmd_run)
    q = sub.add_parser("plan")
    q.add_argument("dir")
    q.set_defaults(fn=cmd_plan)
    t = sub.add_parser("table")
    t.add_argument("dir")
    t.add_argument("--csv", default=None)
    t.set_defaults(fn=cmd_table)
    a = p.parse_args()
    a.fn(a)


if __name__ == "__main__":
    main()
