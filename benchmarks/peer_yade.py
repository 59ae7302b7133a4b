"""rockcd against YADE on a comparable Brazilian disc, back to back (docs/peers.md).

For each size N, --repeats times in turn: the YADE cohesive-sphere disc of
benchmarks/yade_disc.py (``yade -n -j1``, a subprocess) and rockcd's default
case at N cells (``rockcd run --cells N --json``, a subprocess), so both see
the same machine noise. Per code and size: the median wall time of the run
itself (YADE: lattice + O.run; rockcd: the summary's ``wall_s``, sample
generation included), of the whole process (start-up included) and the
process CPU time; the ratio YADE / rockcd of each. Writes one row per size
to benchmarks/results/peer_yade.csv (and every single run to
peer_yade_runs.csv) with the machine and the load average, and prints a table.

    nice -n 10 python benchmarks/peer_yade.py [--sizes 300,1000,3000] [--repeats 3] [--repeats-large 1]

Needs ``yade`` on PATH (Debian: apt-get install yade) and rockcd installed in
the Python that runs this script.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _results import RESULTS, append_rows
from rockcd.core.bench import machine

HERE = Path(__file__).resolve().parent
YADE_SCRIPT = HERE / "yade_disc.py"
ONE_CORE = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def timed(cmd: list[str], env: dict) -> tuple[str, float, float]:
    """Run cmd; return its stdout, wall time and CPU time (user + sys of the child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        tail = "\n".join((p.stderr or p.stdout).strip().splitlines()[-15:])
        raise RuntimeError(f"{' '.join(cmd)} failed with exit code {p.returncode}:\n{tail}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return p.stdout, wall, cpu


def run_yade(yade: str, n: int, vel_factor: float, env: dict) -> dict:
    out, wall, cpu = timed([yade, "-n", "-j1", "-x", str(YADE_SCRIPT), "--n", str(n),
                            "--vel-factor", str(vel_factor)], env)
    lines = [ln for ln in out.splitlines() if ln.startswith("YADE_DISC_JSON ")]
    if not lines:
        raise RuntimeError(f"yade_disc.py printed no result line for n={n}; its output ends:\n{out[-2000:]}")
    d = json.loads(lines[-1].split(" ", 1)[1])
    d.update(run_s=d["setup_s"] + d["wall_s"], total_s=wall, cpu_s=cpu)
    return d


def run_rockcd(rockcd: str, n: int, sets: list[str], env: dict) -> dict:
    cmd = [rockcd, "run", "--cells", str(n), "--json", "--no-progress"]
    for s in sets:
        cmd += ["--set", s]
    out, wall, cpu = timed(cmd, env)
    d = json.loads(out.strip().splitlines()[-1])
    d.update(run_s=d["wall_s"], total_s=wall, cpu_s=cpu)
    return d


def sizes_arg(text: str) -> list[int]:
    try:
        sizes = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--sizes takes integers separated by commas, got {text!r}")
    if not sizes or min(sizes) < 10:
        raise argparse.ArgumentTypeError(f"--sizes needs at least one size, each >= 10, got {text!r}")
    return sizes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=sizes_arg, default=[300, 1000, 3000], help="particle / cell counts, e.g. 300,1000")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each code per size (median reported)")
    ap.add_argument("--repeats-large", type=int, default=1,
                    help="runs per code at sizes >= --large (YADE takes minutes there)")
    ap.add_argument("--large", type=int, default=3000, help="sizes from this one on use --repeats-large")
    ap.add_argument("--vel-factor", type=float, default=0.2,
                    help="YADE platen speed in units of c C_n / E (0.2: quasi-static, docs/peers.md)")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="extra rockcd --set key=value")
    ap.add_argument("--yade", default="yade", help="the YADE executable")
    ap.add_argument("--rockcd", default=None, help="the rockcd executable (default: next to this Python)")
    ap.add_argument("--out", default=str(RESULTS / "peer_yade.csv"))
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.repeats_large < 1:
        ap.error("--repeats and --repeats-large must be >= 1")
    yade = shutil.which(args.yade)
    if yade is None:
        ap.error(f"YADE executable {args.yade!r} not found on PATH (Debian: apt-get install yade)")
    rockcd = args.rockcd or shutil.which("rockcd", path=str(Path(sys.executable).parent)) or shutil.which("rockcd")
    if rockcd is None:
        ap.error("rockcd executable not found next to this Python or on PATH (pip install the package)")
    env = {**os.environ, **ONE_CORE}

    m = machine()
    load0 = os.getloadavg()
    print(f"machine: {m}; load average at start: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}", flush=True)
    rows, runs = [], []
    for n in args.sizes:
        k = args.repeats_large if n >= args.large else args.repeats
        ys, rs = [], []
        for rep in range(k):
            y = run_yade(yade, n, args.vel_factor, env)
            r = run_rockcd(rockcd, n, args.sets, env)
            ys.append(y)
            rs.append(r)
            print(f"  N={n} run {rep + 1}/{k}: yade {y['run_s']:.2f} s run ({y['total_s']:.2f} s total, "
                  f"{y['particles']} spheres, {y['steps']} steps), rockcd {r['run_s']:.2f} s run "
                  f"({r['total_s']:.2f} s total, {r['n_cells']} cells, {r['steps']} steps)", flush=True)
            for code, d in (("yade", y), ("rockcd", r)):
                runs.append({"date": time.strftime("%Y-%m-%d %H:%M"), "machine": m, "size": n, "repeat": rep + 1,
                             "code": code, "bodies": d.get("particles", d.get("n_cells")),
                             "bonds": d.get("bonds", d.get("n_bonds")), "steps": d["steps"],
                             "sigma_c_over_Cn": round(d["sigma_c_over_Cn"], 4), "run_s": round(d["run_s"], 3),
                             "total_s": round(d["total_s"], 3), "cpu_s": round(d["cpu_s"], 3),
                             "load1": round(os.getloadavg()[0], 2),
                             "largest_fragment": d.get("largest_fragment", ""),
                             "flags": ",".join(d.get("flags", [])) or d.get("stopped", "")})

        def med(ds, key):
            return statistics.median(d[key] for d in ds)

        row = {"date": time.strftime("%Y-%m-%d"), "machine": m, "load_start": round(load0[0], 2),
               "load_now": round(os.getloadavg()[0], 2), "size": n, "repeats": k,
               "yade_spheres": ys[0]["particles"], "yade_bonds": ys[0]["bonds"], "yade_steps": int(med(ys, "steps")),
               "yade_sigma_c_over_Cn": round(med(ys, "sigma_c_over_Cn"), 4),
               "yade_run_s": round(med(ys, "run_s"), 3), "yade_total_s": round(med(ys, "total_s"), 3),
               "yade_cpu_s": round(med(ys, "cpu_s"), 3),
               "yade_largest_fragment": round(med(ys, "largest_fragment"), 3),
               "rockcd_cells": rs[0]["n_cells"], "rockcd_bonds": rs[0]["n_bonds"],
               "rockcd_steps": int(med(rs, "steps")),
               "rockcd_sigma_c_over_Cn": round(med(rs, "sigma_c_over_Cn"), 4),
               "rockcd_run_s": round(med(rs, "run_s"), 3), "rockcd_total_s": round(med(rs, "total_s"), 3),
               "rockcd_cpu_s": round(med(rs, "cpu_s"), 3),
               "settings": " ".join(args.sets) or "defaults", "yade_vel_factor": args.vel_factor}
        for key in ("run_s", "total_s", "cpu_s"):
            row[f"ratio_{key}"] = round(row[f"yade_{key}"] / row[f"rockcd_{key}"], 3)
        rows.append(row)
    append_rows(args.out, rows)
    append_rows(Path(args.out).with_name(Path(args.out).stem + "_runs.csv"), runs)

    print(f"\nmachine: {m}; load average at start {load0[0]:.2f}, at end {os.getloadavg()[0]:.2f}")
    print("YADE / rockcd: ratio > 1 means rockcd is faster; run = the simulation itself, total = the process")
    head = ("size", "rep", "YADE spheres", "steps", "σ_c/C_n", "run s", "total s", "cpu s",
            "rockcd cells", "steps", "σ_c/C_n", "run s", "total s", "cpu s", "ratio run", "ratio total")
    print(" | ".join(head))
    for r in rows:
        print(" | ".join(str(x) for x in (
            r["size"], r["repeats"], r["yade_spheres"], r["yade_steps"], r["yade_sigma_c_over_Cn"], r["yade_run_s"],
            r["yade_total_s"], r["yade_cpu_s"], r["rockcd_cells"], r["rockcd_steps"], r["rockcd_sigma_c_over_Cn"],
            r["rockcd_run_s"], r["rockcd_total_s"], r["rockcd_cpu_s"], r["ratio_run_s"], r["ratio_total_s"])))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
