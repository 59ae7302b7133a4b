"""Which strength did the paper measure? The force ramp and the paper-era solver settings against
sigma_y and sigma_c of the velocity-driven default (docs/paper_study.md, "Which strength the paper measured").

On the same samples (eta = 1, 3, 6; theta = 0, 30, 90; seed 1, the default 400 reference
cells) it runs:

- ``velocity``: the default velocity-driven test (0.04 m/s, tol 3e-5, cap 5000): sigma_y and sigma_c;
- ``force R``: the paper's force ramp F = R t at R = 40,000, 20,000, 10,000 and 5,000 N/m/s, default solver:
  the runaway load (sigma_c of a force-ramp run: the largest reaction before the collapse);
- ``force 20000, tol 1e-4 cap 1000`` and ``tol 1e-3 cap 300``: the force ramp with NSGS loosened and
  capped as contact-dynamics studies of the paper's time commonly ran it;
- ``velocity, tol 1e-3 cap 300``: the same loosened solver on the velocity-driven test.

Each finished run appends one row to benchmarks/results/paper_definition.csv (so an interrupted
study keeps what it measured); ``--table`` prints the markdown table from the CSV. The
``velocity`` runs are the seed-1 cases of a replicate sweep of the same samples (same config,
same result): ``--velocity-from results/paper_replicates`` copies them instead of running them.

    python benchmarks/paper_definition.py [--n-jobs 2] [--only "force 20000;force 40000"]
    python benchmarks/paper_definition.py --velocity-from results/paper_replicates
    python benchmarks/paper_definition.py --table
    python benchmarks/paper_definition.py --solver momentum [--n-jobs 2]   # NSGS + momentum, its own CSV
    python benchmarks/paper_definition.py --solver momentum --table
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from joblib import Parallel, delayed

from _results import append_rows
from rockcd.core.config import load_case
from rockcd.core.run import run_case

OUT = Path(__file__).parent / "results" / "paper_definition.csv"
SAMPLES = [(eta, theta) for eta in (1, 3, 6) for theta in (0, 30, 90)]
VARIANTS = {
    "velocity": {},
    "velocity, tol 1e-3 cap 300": {"solver.tol": 1e-3, "solver.max_sweeps": 300},
    "force 40000": {"loading.mode": "force", "loading.force_rate": 40000.0},
    "force 20000": {"loading.mode": "force", "loading.force_rate": 20000.0},
    "force 20000, tol 1e-4 cap 1000": {"loading.mode": "force", "loading.force_rate": 20000.0,
                                       "solver.tol": 1e-4, "solver.max_sweeps": 1000},
    "force 20000, tol 1e-3 cap 300": {"loading.mode": "force", "loading.force_rate": 20000.0,
                                      "solver.tol": 1e-3, "solver.max_sweeps": 300},
    "force 10000": {"loading.mode": "force", "loading.force_rate": 10000.0},
    "force 5000": {"loading.mode": "force", "loading.force_rate": 5000.0},
}
# the solver of the recorded study (benchmarks/results/paper_definition.csv, 2026-12-14): plain NSGS, the
# default then; pinned so that a resumed study does not mix rows of the momentum default into that CSV.
# --solver momentum runs the same study with the default NSGS + momentum into its own CSV.
SOLVERS = {"plain": ({"solver.acceleration": "none"}, OUT),
           "momentum": ({"solver.acceleration": "momentum"}, OUT.with_name("paper_definition_momentum.csv"))}
PINNED = SOLVERS["plain"][0]
KEYS = ("sigma_y_over_Cn", "disp_y", "sigma_c_over_Cn", "disp_c", "t_c", "Ec_over_2gamma_d", "Z_star",
        "kinetic_ratio_at_Fc", "nonconverged_fraction", "steps", "sweeps", "wall_s")


def one(variant: str, eta: float, theta: float, pinned: dict = PINNED) -> dict:
    over = {"sample.eta": eta, "loading.theta": theta, "output.progress": False, **pinned, **VARIANTS[variant]}
    cfg = load_case(None, [f"{k}={v}" for k, v in over.items()])
    s = run_case(cfg, progress=False).summary
    return {"variant": variant, "eta": eta, "theta": theta, **{k: s[k] for k in KEYS},
            "flags": ",".join(s["flags"])}


# measured flags, shortened in the table (the settings flags loose_tolerance, few_sweeps and
# force_ramp_inertia follow from each variant's settings and are left out)
MARK = {"inertial": "i", "travel_limit": "t", "no_yield": "n", "not_converged": "c", "energy_balance": "e",
        "no_failure": "f"}


def table(path: Path) -> str:
    rows = list(csv.DictReader(path.open()))
    by = {(r["variant"], float(r["eta"]), float(r["theta"])): r for r in rows}
    names = [v for v in VARIANTS if any(k[0] == v for k in by)]
    head = "| η | θ | " + " | ".join(names) + " |"
    lines = [head, "|" + "---|" * (len(names) + 2)]
    for eta, theta in SAMPLES:
        cells = []
        for v in names:
            r = by.get((v, float(eta), float(theta)))
            if r is None:
                cells.append("not run")
                continue
            marks = [MARK[f] for f in r["flags"].split(",") if f in MARK]
            fl = f" ({', '.join(marks)})" if marks else ""
            if v.startswith("velocity"):
                cells.append(f"σ_y {float(r['sigma_y_over_Cn']):.3f}, σ_c {float(r['sigma_c_over_Cn']):.3f}{fl}")
            else:
                cells.append(f"{float(r['sigma_c_over_Cn']):.3f}{fl}")
        lines.append(f"| {eta:g} | {theta:g} | " + " | ".join(cells) + " |")
    lines.append("\n(i: inertial, t: travel_limit, n: no_yield, c: not_converged, e: energy_balance, "
                 "f: no_failure; docs/run.md)")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n-jobs", type=int, default=1)
    ap.add_argument("--only", default="", help="variant names separated by ';' (default: all)")
    ap.add_argument("--solver", choices=list(SOLVERS), default="plain",
                    help="plain NSGS (the recorded study) or NSGS + momentum (the default since 2026-12-15)")
    ap.add_argument("--out", default=None, help="CSV to append to [default: the --solver's own CSV]")
    ap.add_argument("--table", action="store_true", help="print the markdown table of --out and stop")
    ap.add_argument("--velocity-from", default=None, help="a results directory whose seed-1 cases are the velocity runs")
    args = ap.parse_args()
    pinned, own = SOLVERS[args.solver]
    out = Path(args.out) if args.out else own
    other = [o for name, (_, o) in SOLVERS.items() if name != args.solver]
    if out.resolve() in [o.resolve() for o in other]:
        sys.exit(f"{out} holds the rows of another solver; --solver {args.solver} writes {own}")
    if args.table:
        print(table(out))
        return
    if args.velocity_from:
        from rockcd.core.case_io import CaseFile

        have = set()
        if out.exists():
            have = {(r["variant"], float(r["eta"]), float(r["theta"])) for r in csv.DictReader(out.open())}
        base = load_case(None, ["output.progress=false"] + [f"{k}={v}" for k, v in pinned.items()])
        for path in sorted(Path(args.velocity_from, "cases").glob("*.h5")):
            with CaseFile(path) as cf:
                s, c = cf.summary, cf.config
            key = ("velocity", float(s["eta"]), float(s["theta"]))
            same = {sec: {k: v for k, v in c[sec].items() if k not in ("seed", "eta", "theta")}
                    for sec in ("material", "solver", "loading")}
            ref = {sec: {k: v for k, v in getattr(base, sec).to_dict().items() if k not in ("seed", "eta", "theta")}
                   for sec in ("material", "solver", "loading")}
            if s["seed"] != 1 or key[1:] not in {(float(e), float(t)) for e, t in SAMPLES} or key in have:
                continue
            if same != ref:
                print(f"skipped {path.name}: not the default case's settings")
                continue
            append_rows(out, [{"variant": "velocity", "eta": key[1], "theta": key[2], **{k: s[k] for k in KEYS},
                               "flags": ",".join(s["flags"])}])
            have.add(key)
            print(f"velocity eta={key[1]:g} theta={key[2]:g} from {path}")
        return
    names = [v.strip() for v in args.only.split(";") if v.strip()] or list(VARIANTS)
    bad = [v for v in names if v not in VARIANTS]
    if bad:
        sys.exit(f"unknown variant(s) {bad}; known: {list(VARIANTS)}")
    done = set()
    if out.exists():
        done = {(r["variant"], float(r["eta"]), float(r["theta"])) for r in csv.DictReader(out.open())}
    jobs = [(v, float(e), float(t)) for v in names for e, t in SAMPLES if (v, float(e), float(t)) not in done]
    print(f"{len(jobs)} runs to do ({len(done)} in {out} already)", flush=True)
    for row in Parallel(n_jobs=args.n_jobs, return_as="generator_unordered")(delayed(one)(*j, pinned) for j in jobs):
        append_rows(out, [row])
        print(f"{row['variant']:32s} eta={row['eta']:g} theta={row['theta']:g}  sigma_y/C_n={row['sigma_y_over_Cn']:.3f}"
              f"  sigma_c/C_n={row['sigma_c_over_Cn']:.3f}  {row['wall_s']:.0f} s  {row['flags']}", flush=True)


if __name__ == "__main__":
    main()
