"""The measured numbers of README and docs/, written from the CSVs in benchmarks/results/.

Each measured table or sentence in README.md and docs/*.md that quotes a benchmark sits between two
markers,

    <!-- numbers: NAME -->
    ...
    <!-- /numbers -->

and is rendered here from the newest rows of its CSV (the rows of one machine and one date), so a
number has one source: the CSV row that measured it. README's "What to expect" is rendered from the
same rows as the docs' tables, with the same formatting, so each of its numbers appears in docs/ with
the same value (tests/test_docs_numbers.py checks both: every block as rendered, and every number of
README's block in a docs/ block).

    python benchmarks/doc_numbers.py            # list the blocks that are out of date (exit 1 if any)
    python benchmarks/doc_numbers.py --write    # rewrite them
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
FILES = ("README.md", "docs/accuracy.md", "docs/benchmarks.md", "docs/paper_study.md", "docs/solver.md")
sys.path.insert(0, str(ROOT / "benchmarks"))
from bounded_error import BOUND  # noqa: E402  (the bound the stopping rule is held to)

BLOCK = re.compile(r"(<!-- numbers: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /numbers -->)", re.S)


# ------------------------------------------------------------------------------------------- reading

def read(name: str) -> list[dict]:
    """The rows of benchmarks/results/NAME, numbers as floats where they parse."""
    with (RESULTS / name).open(newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def newest(rows: list[dict], *keys: str) -> list[dict]:
    """The rows of the newest date (and, on that date, the last machine) for each value of ``keys``:
    a re-measurement replaces the rows it repeats, never mixes with them."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    out = []
    for g in groups.values():
        dated = [r for r in g if r.get("date")]
        if not dated:
            continue
        last = max(str(r["date"]) for r in dated)
        on_day = [r for r in dated if str(r["date"]) == last]
        m = on_day[-1].get("machine")
        out += [r for r in on_day if r.get("machine") == m]
    return out


def one_run_per_key(rows: list[dict], *keys: str) -> list[dict]:
    """The last row for each value of ``keys`` (a script appends one row per run)."""
    seen: dict[tuple, dict] = {}
    for r in rows:
        seen[tuple(r.get(k) for k in keys)] = r
    return list(seen.values())


# ---------------------------------------------------------------------------------------- formatting

def pct(x: float, signed: bool = True) -> str:
    """A relative difference in percent, two decimals, with a true minus sign."""
    if not math.isfinite(x):
        return "–"
    s = f"{100 * x:+.2f} %" if signed else f"{100 * abs(x):.2f} %"
    return s.replace("-", "−")


def num(x: float, digits: int = 0) -> str:
    return f"{x:,.{digits}f}"


def machine_of(rows: list[dict]) -> str:
    ms = sorted({str(r.get("machine")) for r in rows})
    return " / ".join(ms)


def date_of(rows: list[dict]) -> str:
    """The day the rows were measured, or the first and last day when they span several."""
    days = sorted({str(r["date"]) for r in rows})
    return days[0] if len(days) == 1 else f"{days[0]} to {days[-1]}"


def spread(values: list[float]) -> float:
    """(max − min) / mean."""
    return (max(values) - min(values)) / statistics.fmean(values)


def growth(sizes: list[float], times: list[float]) -> float:
    """The exponent of a power law through the first and last point."""
    return math.log(times[-1] / times[0]) / math.log(sizes[-1] / sizes[0])


MODE = {"velocity": "velocity (0.04 m/s)", "force": "force ramp (paper)"}


# ----------------------------------------------------------------------------------------- the data

def bounded() -> list[dict]:
    return sorted(read("bounded_error.csv"), key=lambda r: (r["mode"] != "velocity", r["cells"]))


def orderings() -> list[dict]:
    """One row per case of order_spread.csv: runs, means and spreads over the contact orderings."""
    rows = newest(read("order_spread.csv"), "case")
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        g = [r for r in rows if r["case"] == case]
        row = {"case": case, "n_cells": g[0]["n_cells"], "runs": len(g), "machine": g[0]["machine"],
               "date": g[0]["date"], "mode": "force" if "loading.mode=force" in case else "velocity"}
        for k in ("F_c", "sigma_y_over_Cn", "Ec_over_2gamma_d"):
            v = [r[k] for r in g if isinstance(r[k], float) and math.isfinite(r[k])]
            row[k] = statistics.fmean(v)
            row[f"{k}_range"] = spread(v)
            row[f"{k}_std"] = statistics.stdev(v) / statistics.fmean(v)
        out.append(row)
    return sorted(out, key=lambda r: (r["mode"] != "velocity", r["n_cells"]))


def runs() -> list[dict]:
    # one row per size: bench_run appends a row per run, and a size timed twice on a day is shown once, the last
    return sorted(one_run_per_key(newest(read("run.csv"), "cells", "settings"), "cells", "settings"),
                  key=lambda r: r["cells"])


def default_run() -> dict:
    return next(r for r in runs() if r["cells"] == 400 and r["settings"] == "defaults")


def verdict_rows() -> list[dict]:
    """The verdicts of each study's last run: benchmarks/study_time.py appends a run's rows, and a study
    re-run the same day must replace, not join, the earlier run's rows."""
    return one_run_per_key(read("verdicts.csv"), "config", "strength", "number")


def studies() -> list[dict]:
    return one_run_per_key(read("studies.csv"), "config")


# ---------------------------------------------------------------------------------------- the blocks

def ref_flags(r: dict, key: str = "ref_flags", label: str = "4×") -> str:
    """A tighter run's flags where they differ from the default run's (a reference that is itself short
    of its tolerance says so)."""
    ref = r.get(key)
    if ref is None or (isinstance(ref, float) and math.isnan(ref)):
        return ""
    ref = str(ref)
    return f" ({label} tighter: {ref or '–'})" if ref != (r["flags"] or "") else ""


def block_stopping() -> str:
    rows = bounded()

    def d16(r: dict, k: str) -> str:
        v = r.get(f"d16_{k}")
        return "–" if v is None or not math.isfinite(v) else pct(v)

    head = ("| cells | loading | tol used | F_c [N/m] | ΔF_c | σ_y/C_n | Δσ_y | E_c/2γd | ΔE_c | "
            "sweeps (4× tighter) | CPU [s] (4× tighter) | flags | ΔF_c, Δσ_y against 16× tighter |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {num(r['cells'])} | {MODE[r['mode']]} | {r['tol_used']:.3g} | {num(r['F_c'])} | {pct(r['d_F_c'])} | "
        f"{r['sigma_y_over_Cn']:.4f} | {pct(r['d_sigma_y_over_Cn'])} | {r['Ec_over_2gamma_d']:.3f} | "
        f"{pct(r['d_Ec_over_2gamma_d'])} | {num(r['sweeps'])} ({num(r['ref_sweeps'])}) | "
        f"{r['cpu_s']:.0f} ({r['ref_cpu_s']:.0f}) | {r['flags'] or '–'}{ref_flags(r)} | "
        f"{d16(r, 'F_c')}, {d16(r, 'sigma_y_over_Cn')}"
        f"{ref_flags(r, 'ref16_flags', '16×') if d16(r, 'F_c') != '–' else ''} |\n" for r in rows)
    worst = {k: max(abs(r[f"d_{k}"]) for r in rows if math.isfinite(r[f"d_{k}"])) for k in ("F_c", "sigma_y_over_Cn")}
    over = [f"{num(r['cells'])} cells, {MODE[r['mode']]}: {name} {pct(r[f'd_{k}'])}" for r in rows
            for k, name in (("F_c", "ΔF_c"), ("sigma_y_over_Cn", "Δσ_y")) if abs(r[f"d_{k}"]) > BOUND]
    verdict = (f"\nF_c moves by at most {pct(worst['F_c'], False)} and σ_y by at most "
               f"{pct(worst['sigma_y_over_Cn'], False)} against the 4× tighter runs; "
               + (f"beyond the {pct(BOUND, False)} bound: {'; '.join(over)}.\n" if over
                  else f"every row is within the {pct(BOUND, False)} bound.\n"))
    return (head + body + verdict + f"\nMachine: {machine_of(rows)}, {date_of(rows)}; CPU is the run's process time "
            "(sample generation included), one process per run, two runs side by side on the 2 cores.\n")


def block_orderings() -> str:
    rows = orderings()
    head = ("| cells | loading | orderings | F_c mean [N/m] | F_c range (std) | σ_y range (std) | "
            "E_c range (std) |\n|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {num(r['n_cells'])} | {MODE[r['mode']]} | {r['runs']} | {num(r['F_c'])} | "
        f"{pct(r['F_c_range'], False)} ({pct(r['F_c_std'], False)}) | "
        f"{pct(r['sigma_y_over_Cn_range'], False)} ({pct(r['sigma_y_over_Cn_std'], False)}) | "
        f"{pct(r['Ec_over_2gamma_d_range'], False)} ({pct(r['Ec_over_2gamma_d_std'], False)}) |\n" for r in rows)
    return head + body + f"\nMachine: {machine_of(rows)}, {date_of(rows)}. Range: (max − min) / mean.\n"


def block_convergence() -> str:
    rows = newest(read("convergence_strengths.csv"), "case")
    head = ("| loading | variant | F_c [N/m] | ΔF_c | σ_y/C_n | Δσ_y | E_c/2γd | Z* | steps | sweeps | flags |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = ""
    for r in rows:
        mode = "force" if "loading.mode=force" in str(r["case"]) else "velocity"
        body += (f"| {MODE[mode]} | {r['variant']} {r['overrides'] or ''} | {num(r['F_c'])} | "
                 f"{pct(r['dF_c_percent'] / 100)} | {r['sigma_y_over_Cn']:.4f} | {pct(r['dF_y_percent'] / 100)} | "
                 f"{r['Ec_over_2gamma_d']:.3f} | {r['Z_star']:.3f} | {num(r['steps'])} | {num(r['sweeps'])} | "
                 f"{r['flags'] or '–'} |\n")
    return head + body + f"\nMachine: {machine_of(rows)}, {date_of(rows)}.\n"


def block_gravity() -> str:
    rows = newest(read("gravity.csv"), "case")
    natural = [r for r in rows if r.get("order_seed", "") == ""]
    head = ("| C_n = C_t [Pa] | ρgA / F_c | σ_c/C_n off | on | Δσ_c | σ_y/C_n off | on | Δσ_y | flags (on) | "
            "over shuffled orders: σ_c off, range | σ_y off, range | σ_y on, range | on, not settled |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = ""
    f = lambda x: "NaN" if not math.isfinite(x) else f"{x:.4f}"  # noqa: E731
    for cn in dict.fromkeys(r["cn"] for r in natural):
        off = next(r for r in natural if r["cn"] == cn and r["gravity"] == "False")
        on = next(r for r in natural if r["cn"] == cn and r["gravity"] == "True")
        weight = 2700 * 9.81 * math.pi / 4          # rho g A of the default 1 m disc [N/m]
        d = {k: on[k] / off[k] - 1 for k in ("sigma_c_over_Cn", "sigma_y_over_Cn")}
        body += (f"| {cn:.0e} | {weight / off['F_c']:.3g} | {f(off['sigma_c_over_Cn'])} | {f(on['sigma_c_over_Cn'])} | "
                 f"{pct(d['sigma_c_over_Cn'])} | {f(off['sigma_y_over_Cn'])} | {f(on['sigma_y_over_Cn'])} | "
                 f"{pct(d['sigma_y_over_Cn'])} | {on['flags'] or '–'} | ")
        sh = {g: [r for r in rows if r["cn"] == cn and r["gravity"] == g and r.get("order_seed", "") != ""]
              for g in ("False", "True")}
        if sh["False"]:
            def rng(g, k):
                v = [r[k] for r in sh[g] if math.isfinite(r[k])]
                return f"{min(v):.3f}–{max(v):.3f}" if v else "NaN"
            unsettled = sum("not_settled" in str(r["flags"]) for r in sh["True"])
            body += (f"{rng('False', 'sigma_c_over_Cn')} | {rng('False', 'sigma_y_over_Cn')} | "
                     f"{rng('True', 'sigma_y_over_Cn')} | {unsettled} of {len(sh['True'])} |\n")
        else:
            body += "– | – | – | – |\n"
    return head + body + f"\nMachine: {machine_of(rows)}, {date_of(rows)}.\n"


def block_travel() -> str:
    rows = read("travel_limit.csv")
    head = ("| η | θ | σ_c/C_n, limit 3 δ_c | cut off | σ_c/C_n, limit 10 δ_c | cut off | travel at F_c [mm] | "
            "rule | Δσ_c |\n|---|---|---|---|---|---|---|---|---|\n")
    body = ""
    for key in dict.fromkeys((r["eta"], r["theta"], r["seed"]) for r in rows):
        g = {r["max_travel"]: r for r in rows if (r["eta"], r["theta"], r["seed"]) == key}
        if 3.0 not in g or 10.0 not in g:
            continue
        a, b = g[3.0], g[10.0]
        yes = lambda r: "yes" if str(r["sigma_c_censored"]) == "True" else "no"  # noqa: E731
        body += (f"| {key[0]:g} | {key[1]:g}° | {a['sigma_c_over_Cn']:.3f} | {yes(a)} | {b['sigma_c_over_Cn']:.3f} | "
                 f"{yes(b)} | {1e3 * b['disp_c']:.1f} | {b['failure_rule']} | "
                 f"{pct(b['sigma_c_over_Cn'] / a['sigma_c_over_Cn'] - 1)} |\n")
    return head + body


def block_runs() -> str:
    rows = [r for r in runs() if r["settings"] == "defaults"]
    head = ("| cells | bonds | sample [s] | run [s] | steps | sweeps | sweeps/step | M updates/s | σ_c/C_n | flags |\n"
            "|---|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {num(r['cells'])} | {num(r['bonds'])} | {r['mesh_s']:.2f} | **{r['run_s_median']:.2f}** (median of "
        f"{r['repeats']:.0f}) | {num(r['steps'])} | {num(r['sweeps'])} | {r['sweeps'] / r['steps']:.0f} | "
        f"{r['updates_per_s'] / 1e6:.1f} | {r['sigma_c_over_Cn']:.3f} | {r['flags'] or '–'} |\n" for r in rows)
    loads = "; ".join(f"{num(r['cells'])} cells {r['load']}" for r in rows if isinstance(r.get("load"), str))
    # bench_run records the 1-minute load average at start / highest / end (its first rows: start / end)
    parts = "start / highest / end" if all(str(r.get("load")).count("/") == 2 for r in rows) else "start / end"
    return head + body + f"\nMachine: {machine_of(rows)}, {date_of(rows)}" + \
        (f"; 1-minute load average at each size's {parts}: {loads}.\n" if loads else ".\n")


def block_size_cost() -> str:
    rows = [r for r in bounded() if r["tighten"] == 1]
    sizes = sorted({r["cells"] for r in rows})
    out = "| loading | " + " | ".join(f"{num(n)} cells" for n in sizes) + " | growth |\n|---|" + "---|" * (1 + len(sizes)) + "\n"
    for mode in ("velocity", "force"):
        g = {r["cells"]: r for r in rows if r["mode"] == mode}
        if not g:
            continue
        cells = " | ".join(f"{g[n]['cpu_s']:.0f} s ({num(g[n]['sweeps'] / g[n]['steps'])} sweeps/step)" if n in g else "–"
                           for n in sizes)
        have = sorted(g)
        exp = f"N^{growth(have, [g[n]['cpu_s'] for n in have]):.2f}" if len(have) > 1 else "–"
        out += f"| {MODE[mode]} | {cells} | {exp} |\n"
    return out + f"\nCPU time of one run, the stopping table's runs (docs/accuracy.md); machine: {machine_of(rows)}, " \
        f"{date_of(rows)}.\n"


def block_solver() -> str:
    # the newest measurement only (one machine, one day): the contact count of a size differs a little from
    # run to run, so keyed by it, older runs' rows of the same sizes stayed beside the new ones
    rows = sorted(newest(read("solver.csv")), key=lambda r: r["contact_points"])
    head = "| cells | contact points | M updates/s (median) | min – max | repeats |\n|---|---|---|---|---|\n"
    body = "".join(f"| {num(r['cells'])} | {num(r['contact_points'])} | {r['updates_per_s_median'] / 1e6:.1f} | "
                   f"{r['min'] / 1e6:.1f} – {r['max'] / 1e6:.1f} | {r['repeats']:.0f} |\n" for r in rows)
    return head + body + f"\nMachine: {machine_of(rows)}, {date_of(rows)}.\n"


def block_threads() -> str:
    rows = sorted(one_run_per_key(read("threads.csv"), "cells"), key=lambda r: r["cells"])
    head = ("| cells | rows | steps (warm + timed) × repeats | sweeps (interleave / banded) | µs a sweep: "
            "interleave, 1 thread | banded, 1 thread | banded, 2 threads | 2 threads / 1 (banded) | "
            "banded on 2 / interleave on 1 |\n|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {num(r['cells'])} | {num(r['rows'])} | {r['steps']} × {r['repeats']:.0f} | "
        f"{num(r['sweeps_interleave'])} / {num(r['sweeps_banded'])} | {num(r['us_per_sweep_interleave_1'], 1)} | "
        f"{num(r['us_per_sweep_banded_1'], 1)} | {num(r['us_per_sweep_banded_2'], 1)} | "
        f"**{r['speedup_2_threads']:.2f} ×** | {r['banded_2_vs_interleave_1']:.2f} × |\n" for r in rows)
    loads = "; ".join(f"{num(r['cells'])} cells {r['load']}" for r in rows)
    return head + body + (f"\nTimes: medians over the repeats. Machine: {machine_of(rows)}, {date_of(rows)}; 1-minute "
                          f"load average at each size's start / highest / end: {loads}.\n")


def block_banded_runs() -> str:
    rows = [r for r in runs() if str(r["settings"]).startswith("solver.order=banded")]
    base = {r["cells"]: r for r in runs() if r["settings"] == "defaults"}
    head = ("| cells | sweep | threads | run [s] | sweeps | σ_c/C_n | against the default (interleave, 1 thread) |\n"
            "|---|---|---|---|---|---|---|\n")
    body = ""
    for r in rows:
        b = base.get(r["cells"])
        vs = (f"{b['run_s_median']:.2f} s: {b['run_s_median'] / r['run_s_median']:.2f} × its speed; σ_c "
              f"{pct(r['sigma_c_over_Cn'] / b['sigma_c_over_Cn'] - 1)}") if b is not None else "–"
        body += (f"| {num(r['cells'])} | banded | {r['threads']:.0f} | **{r['run_s_median']:.2f}** (median of "
                 f"{r['repeats']:.0f}) | {num(r['sweeps'])} | {r['sigma_c_over_Cn']:.4f} | {vs} |\n")
    used = rows + [base[c] for c in sorted({r["cells"] for r in rows}) if c in base]
    loads = "; ".join(f"{num(r['cells'])} cells, {r['settings']}: {r['load']}" for r in used)
    return head + body + f"\nMachine: {machine_of(used)}, {date_of(used)}; 1-minute load average (start / highest / end): {loads}.\n"


def block_studies() -> str:
    rows = studies()
    # the studies are timed on different days, and the shared VM's speed differs from day to day: each row
    # says its date (compare wall times within one day)
    head = ("| study | date | cases | workers | wall time | ok | flagged | failed | σ_c read at a cut-off (lower "
            "bounds) | machine load |\n|---|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| `{r['config']}` | {r['date']} | {r['cases']:.0f} | {r['n_jobs']:.0f} | {minutes(r['wall_s'])} | "
        f"{r['ok']:.0f} | {r['flagged']:.0f} | {r['failed']:.0f} | {r['censored']:.0f} | {r['load']} |\n"
        for r in rows)
    return head + body + f"\nMachine: {machine_of(rows)}.\n"


def block_strength_checks() -> str:
    """Per study: sigma_y read again at the offset moved by the probe share either way, and sigma_c against the
    collapse rule's near misses (benchmarks/strength_checks.py)."""
    order = ("paper", "paper_replicates", "paper_linear", "paper_mohr_coulomb", "paper_force", "resolution_1600_force",
             "resolution_d4_unscaled_force", "resolution_3200_velocity")
    rows = sorted(newest(read("strength_checks.csv"), "study"),
                  key=lambda r: (order.index(r["study"]) if r["study"] in order else len(order), r["study"]))
    head = ("| study | cells | loading | cases with a σ_y | median spread | largest | above 10 % | no σ_y at a "
            "probe | worst case: σ_y/C_n at 0.85 / 1 / 1.15 × u_off | cases with a σ_c | σ_c on a near miss "
            "(more than 10 % above) | largest rise | worst case: σ_c/C_n at the near miss against the run's |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| `{r['study']}` | {num(r['cells'])} | {r['mode']} | {r['with_yield']:.0f} of {r['cases']:.0f} | "
        f"{pct(r['median'], signed=False)} | {pct(r['max'], signed=False)} | {r['above']:.0f} | "
        f"{r['probe_no_yield']:.0f} | {r['worst']}: {r['worst_values']} | {r['with_sigma_c']:.0f} | "
        f"{r['near_miss']:.0f} | {pct(r['near_miss_max'], signed=False)} | {r['near_miss_worst'] or '–'} |\n"
        for r in rows)
    probes = sorted({r["probe"] for r in rows})
    versions = sorted({int(r["results_version"]) for r in rows})
    moved = ", ".join(f"{100 * p:g}" for p in probes)
    below = ", ".join(f"{100 * b:g}" for b in sorted({r["near_miss_below"] for r in rows}))
    return head + body + (f"\nYield offset moved by ±{moved} %; a near miss: a dip "
                          f"below {below} % of the running peak that recovered to a new peak before the collapse. "
                          "Cases "
                          f"run at results version {', '.join(map(str, versions))} on {machine_of(rows)}, read "
                          f"{date_of(rows)}.\n")


def block_rule_verdicts() -> str:
    """The strength findings judged as the runs read the strengths and with the rules that read them moved:
    near misses of the collapse rule read as collapses (sigma_c), the yield offset -/+ 15 % (sigma_y)
    (benchmarks/rule_verdicts.py)."""
    rows = newest(read("rule_verdicts.csv"), "study", "strength", "reading", "finding")
    order = ("paper", "paper_replicates", "paper_linear", "paper_mohr_coulomb", "paper_force")
    rows.sort(key=lambda r: (order.index(r["study"]) if r["study"] in order else len(order), r["strength"] != "sigma_c",
                             str(r["reading"]), r["finding"]))

    def v(verdict, support):
        return verdict + ("" if support in ("", None) or not math.isfinite(float(support)) else
                          f" ({float(support):.2f})")
    head = ("| study | reading | values moved (without a σ there) | finding | verdict as run (support) | "
            "verdict so read (support) |\n|---|---|---|---|---|---|\n")
    body = "".join(f"| `{r['study']}` | {'σ_c' if r['strength'] == 'sigma_c' else 'σ_y'}: {r['reading']} | "
                   f"{r['replaced']:.0f} of {r['cases']:.0f} ({r['lost']:.0f}) | {r['finding']:.0f} | "
                   f"{v(r['verdict'], r['support'])} | {v(r['verdict_moved'], r['support_moved'])} |\n"
                   for r in rows)
    sym = {"sigma_c": "σ_c", "sigma_y": "σ_y"}
    changed = "".join(f"- `{r['study']}`, finding {r['finding']:.0f} on {sym[r['strength']]}, {r['reading']}: as run, "
                      f"{r['value']}; so read, {r['value_moved']}.\n"
                      for r in rows if r["verdict"] != r["verdict_moved"] or r["finding"] == 3 and
                      r["strength"] == "sigma_c")
    return head + body + "\n" + changed + f"\nCases run at results version {int(rows[0]['results_version'])}; " \
        f"read {date_of(rows)} on {machine_of(rows)}.\n"


def block_yade() -> str:
    rows = sorted(newest(read("peer_yade.csv"), "size"), key=lambda r: r["size"])
    head = ("| size | YADE spheres / bonds | YADE σ_c/C_n | YADE run [s] | rockcd cells / bonds | rockcd σ_c/C_n | "
            "rockcd run [s] | YADE / rockcd (run time) |\n|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {num(r['size'])} | {num(r['yade_spheres'])} / {num(r['yade_bonds'])} | {r['yade_sigma_c_over_Cn']:.3f} | "
        f"{r['yade_run_s']:.2f} | {num(r['rockcd_cells'])} / {num(r['rockcd_bonds'])} | "
        f"{r['rockcd_sigma_c_over_Cn']:.3f} | {r['rockcd_run_s']:.2f} | {r['ratio_run_s']:.2f} |\n" for r in rows)
    reps = sorted({int(r["repeats"]) for r in rows}, reverse=True)
    runs_ = " / ".join(f"{k}" for k in reps)
    sizes_ = " / ".join(", ".join(num(r["size"]) for r in rows if int(r["repeats"]) == k) for k in reps)
    said = f"{runs_} runs of each code ({sizes_} cells)" if len(reps) > 1 else f"{reps[0]} runs of each code"
    return head + body + (f"\nMedians of {said}, alternating; machine: "
                          f"{machine_of(rows)}, {date_of(rows)}; load average {rows[0]['load_start']:.1f} at the start.\n")


def block_mesh() -> str:
    meta, lines = {}, []
    for line in (RESULTS / "mesh.csv").read_text().splitlines():
        if line.startswith("#"):
            k, _, v = line[1:].partition(":")
            meta[k.strip()] = v.strip()
        else:
            lines.append(line)
    rows = list(csv.DictReader(lines))
    head = "| η | cells | median [s] | repeats | CPU [s] |\n|---|---|---|---|---|\n"
    body = "".join(f"| {float(r['eta']):g} | {num(float(r['n_cells']))} | {float(r['median_s']):.2f} | {r['repeats']} | "
                   f"{float(r['cpu_median_s']):.2f} |\n" for r in rows)
    exps = ", ".join(f"N^{float(v):.2f} at η = {k.rsplit('_', 1)[1]}" for k, v in meta.items() if k.startswith("growth"))
    return head + body + f"\nGrowth: {exps}. Machine: {meta.get('cpu')}, {meta.get('date', '')[:10]}.\n"


# the paper's grid under each bond law, by design (docs/paper_study.md, "The bond law"): study -> law
LAW_DESIGNS = {
    "one sample a point": {"configs/paper.yaml": "rectangular (the paper's)",
                           "configs/paper_linear.yaml": "linear softening"},
    "five sample seeds a point (in parentheses: the share of seed resamples that agree)": {
        "configs/paper_replicates.yaml": "rectangular (the paper's)",
        "configs/paper_linear_replicates.yaml": "linear softening"},
    "under the paper's force ramp, one sample a point (docs/paper_study.md, \"The brittle limit\")": {
        "configs/paper_force.yaml": "rectangular, δ_c = 10 mm (the paper's)",
        "configs/paper_force_brittle.yaml": "brittle limit, δ_c = 0.1 mm"},
}
# the studies of another law than the paper's: their verdicts are shown by block_laws only
LAW_STUDIES = {c: law for design in LAW_DESIGNS.values() for c, law in design.items()
               if not law.startswith("rectangular")}
# studies whose verdicts no table shows: their strengths are not physics (docs/accuracy.md, "Mohr-Coulomb bonds")
UNJUDGED_STUDIES = {"configs/paper_mohr_coulomb.yaml",
                    "configs/brittle_limit.yaml",   # not the paper's grid: one case at five delta_c
                    "configs/paper_loose_solver.yaml"}   # three solver settings in one study: no one verdict


def _verdict_pair(g: list[dict], n: int) -> tuple[dict, dict]:
    """The sigma_y and sigma_c rows of finding n among one study's verdict rows."""
    return (next(r for r in g if int(r["number"]) == n and r["strength"] == "sigma_y"),
            next(r for r in g if int(r["number"]) == n and r["strength"] == "sigma_c"))


def _support(r: dict) -> str:
    return "" if r["support"] in ("", None) else f" ({100 * r['support']:.0f} %)"


def _verdict_numbers(g: list[dict]) -> str:
    """The numbers behind each verdict of one study, one line per finding."""
    out = ""
    for n in sorted({int(r["number"]) for r in g}):
        y, c = _verdict_pair(g, n)
        out += (f"- {n}: {c['value']}" if y["value"] == c["value"]
                else f"- {n}, on σ_y: {y['value']}; on σ_c: {c['value']}") + "\n"
    return out


def block_verdicts() -> str:
    """The paper's findings judged on each study of the paper's law: verdict and bootstrap support."""
    from rockcd.core.report.findings import FINDING_TEXT

    rows = [r for r in verdict_rows()
            if r["config"] not in LAW_STUDIES and r["config"] not in UNJUDGED_STUDIES
            and not r["config"].startswith("configs/resolution_")]   # shown by block_resolution
    out = ""
    for config in dict.fromkeys(r["config"] for r in rows):
        g = [r for r in rows if r["config"] == config]
        out += (f"`{config}`:\n\n| # | finding | on σ_y (support) | on σ_c (support) | σ_c lower bounds behind "
                "the σ_c verdict |\n|---|---|---|---|---|\n")
        for n in sorted({int(r["number"]) for r in g}):
            y, c = _verdict_pair(g, n)
            lb = f"{c['lower_bounds']:.0f} of {c['values']:.0f}" if c["values"] else "–"
            out += f"| {n} | {FINDING_TEXT[n]} | {y['verdict']}{_support(y)} | {c['verdict']}{_support(c)} | {lb} |\n"
        out += "\nThe numbers behind each verdict (the report's findings.json):\n\n" + _verdict_numbers(g) + "\n"
    return out + f"Machine: {machine_of(rows)}, {date_of(rows)}.\n"


def block_laws() -> str:
    """The paper's grid under each bond law: the verdicts side by side, one table per design."""
    from rockcd.core.report.findings import FINDING_TEXT

    rows = verdict_rows()
    out, used = "", []
    for design, studies in LAW_DESIGNS.items():
        by = {c: [r for r in rows if r["config"] == c] for c in studies}
        by = {c: g for c, g in by.items() if g}
        if len(by) < 2:
            continue
        out += (f"{design[0].upper() + design[1:]}:\n\n| # | finding | "
                + " | ".join(f"{studies[c]}: σ_y | σ_c" for c in by) + " |\n|---|---|" + "---|---|" * len(by) + "\n")
        for n in sorted({int(r["number"]) for g in by.values() for r in g}):
            cells = []
            for g in by.values():
                y, c = _verdict_pair(g, n)
                cells += [y["verdict"] + _support(y), c["verdict"] + _support(c)]
            out += f"| {n} | {FINDING_TEXT[n]} | " + " | ".join(cells) + " |\n"
        out += "\n"
        used += [r for g in by.values() for r in g]
    for design, studies in LAW_DESIGNS.items():
        for c in studies:
            g = [r for r in rows if r["config"] == c]
            if c in LAW_STUDIES and g:
                out += f"The numbers behind the verdicts of `{c}` ({studies[c]}):\n\n" + _verdict_numbers(g) + "\n"
    return out + f"Machine: {machine_of(used)}, {date_of(used)}.\n"


def block_brittle() -> str:
    """The brittle limit: the default case's strengths as delta_c falls, both loadings, two tolerances."""
    rows = newest(read("brittle_limit.csv"), "study")
    rows = sorted(rows, key=lambda r: (r["mode"], -r["delta_c"], -r["tol"]))
    head = ("| loading | δ_c [mm] | platen speed [m/s] | tol | σ_y/C_n | σ_c/C_n | travel at F_c / δ_c | t_c [s] | "
            "steps | sweeps | flags |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    f = lambda x: "NaN" if not math.isfinite(x) else f"{x:.3f}"  # noqa: E731
    speed = lambda r: f"{r['velocity']:g}" if r["mode"] == "velocity" else "–"  # noqa: E731
    body = "".join(
        f"| {r['mode']} | {1000 * r['delta_c']:g} | {speed(r)} | {r['tol']:.2g} | {f(r['sigma_y_over_Cn'])} | "
        f"{f(r['sigma_c_over_Cn'])} | {r['disp_c'] / r['delta_c']:.2f} | {r['t_c']:.3f} | {num(r['steps'])} | "
        f"{num(r['sweeps'])} | {str(r['flags']).replace(';', ', ') or '–'} |\n" for r in rows)
    return head + body + f"\nMachine: {machine_of(rows)}, {date_of(rows)}.\n"


def block_loose() -> str:
    """The paper's force ramp with the solver run loose: what each (tol, sweep cap) reports, and what a refused
    runaway would have read (its largest reaction)."""
    rows = newest(read("loose_solver.csv"), "study")
    settings = sorted({(r["tol"], r["max_sweeps"]) for r in rows})
    head = ("| η | θ | " + " | ".join(f"tol {t:g}, {num(m)} sweeps: σ_y/C_n | σ_c/C_n" for t, m in settings)
            + " |\n|---|---|" + "---|---|" * len(settings) + "\n")
    f = lambda x: "–" if not math.isfinite(x) else f"{x:.3f}"  # noqa: E731

    def peak(r):
        if "runaway" in str(r["flags"]).split(";"):
            return f"runaway ({2 * r['F_peak_raw'] / (math.pi * r['diameter'] * r['cn']):.2f})"
        return f(r["sigma_c_over_Cn"])

    body = ""
    for eta, theta in dict.fromkeys((r["eta"], r["theta"]) for r in sorted(rows, key=lambda r: (r["eta"], r["theta"]))):
        by = {(r["tol"], r["max_sweeps"]): r for r in rows if r["eta"] == eta and r["theta"] == theta}
        body += f"| {eta:g} | {theta:g}° | " + " | ".join(
            f"{f(by[k]['sigma_y_over_Cn'])} | {peak(by[k])}" if k in by else "– | –" for k in settings) + " |\n"
    return (head + body + "\nIn parentheses: the largest reaction before a runaway, as 2F/(πd)/C_n: what a code "
            "without the runaway refusal would report as the strength; rockcd reports no σ_c there (flag `runaway`). "
            f"Machine: {machine_of(rows)}, {date_of(rows)}.\n")


def block_choices() -> str:
    """One table: bond law x loading x resolution x finding, held / not / undecided, over every study judged
    (rockcd.core.report.compare, the table `rockcd compare` prints, from the verdicts study_time recorded)."""
    from rockcd.core.config.sweep import load_sweep
    from rockcd.core.report.compare import choices_markdown, study_design

    rows = [r for r in verdict_rows() if r["config"] not in UNJUDGED_STUDIES and r["config"] != f"configs/{TOL_CHECK}.yaml"]
    studies = []
    for config in dict.fromkeys(r["config"] for r in rows):
        sw = load_sweep(ROOT / config)
        verdicts = {}
        for r in rows:
            if r["config"] == config:
                verdicts.setdefault(int(r["number"]), [None, None])[0 if r["strength"] == "sigma_y" else 1] = r["verdict"]
        studies.append((config, study_design(sw.base, sw.cases()), {n: tuple(v) for n, v in verdicts.items()}))
    return choices_markdown(studies) + f"\nMachine: {machine_of(rows)}, {date_of(rows)}.\n"


RESOLUTION_FINDINGS = (1, 2, 3)   # the strength findings the resolution study judges


def _resolution_point(r: dict) -> tuple:
    """A study's size and loading rate: (reference cells, diameter, the rate of its loading mode)."""
    return (r["ref_cells"], r["diameter"], r["velocity"] if r["mode"] == "velocity" else r["force_rate"])


def _rate_text(mode: str, rate: float) -> str:
    return f"{rate:g} m/s" if mode == "velocity" else f"{num(rate)} N/(m s)"


def block_resolution() -> str:
    """The paper's procedure at resolution: mean sigma_y, sigma_c (95 % interval over seeds) against the
    reference cell count and the disc size, per loading, and findings 1-3 judged at each resolution."""
    from rockcd.core.report.findings import FINDING_TEXT
    from rockcd.core.report.stats import mean_interval

    rows = newest(read("resolution.csv"), "study")
    check = [r for r in rows if r["study"] == TOL_CHECK]
    rows = [r for r in rows if r["study"] != TOL_CHECK]
    out = ""
    for mode in ("force", "velocity"):
        g = [r for r in rows if r["mode"] == mode]
        if not g:
            continue
        points = sorted({_resolution_point(r) for r in g}, key=lambda x: (x[1], x[0], x[2]))
        label = {pt: f"{num(pt[0])} cells" + ("" if pt[1] == 1 else f", d = {pt[1]:g} m, {_rate_text(mode, pt[2])}")
                 for pt in points}
        out += (f"{'Force ramp (the paper' + chr(39) + 's loading)' if mode == 'force' else 'Constant platen speed'}: "
                "mean over seeds ± the 95 % interval of the mean (seeds)\n\n| η | θ | "
                + " | ".join(f"{label[pt]}: σ_y/C_n | σ_c/C_n" for pt in points) + " |\n|---|---|"
                + "---|---|" * len(points) + "\n")
        for eta, theta in sorted({(r["eta"], r["theta"]) for r in g}):
            cells = []
            for pt in points:
                sub = [r for r in g if _resolution_point(r) == pt and r["eta"] == eta and r["theta"] == theta]
                for k in ("sigma_y_over_Cn", "sigma_c_over_Cn"):
                    n, m, _, h = mean_interval([r[k] for r in sub])
                    low = sum(1 for r in sub if k == "sigma_c_over_Cn" and str(r["sigma_c_censored"]) == "True")
                    cells.append("–" if not n else f"{m:.3f}" + (f" ± {h:.3f}" if math.isfinite(h) else "")
                                 + f" ({n})" + (f", {low} lower bounds" if low else ""))
            out += f"| {eta:g} | {theta:g}° | " + " | ".join(cells) + " |\n"
        out += "\nFlagged cases (docs/run.md, \"Flags\")" + (
            ", besides `force_ramp_inertia` on every force-ramp case" if mode == "force" else "") + ": " + "; ".join(
            f"{label[pt]}: " + _flag_counts([r for r in g if _resolution_point(r) == pt]) for pt in points) + ".\n\n"
    verdicts = verdict_rows()
    studies = {r["study"]: r for r in rows}
    lines = []
    for name, r in sorted(studies.items(), key=lambda kv: (kv[1]["mode"], kv[1]["diameter"], kv[1]["ref_cells"])):
        v = [x for x in verdicts if x["config"] == f"configs/{name}.yaml"]
        if not v:
            continue
        parts = []
        for n in RESOLUTION_FINDINGS:
            y, c = _verdict_pair(v, n)
            parts.append(f"{n}: σ_y {y['verdict']}{_support(y)}, σ_c {c['verdict']}{_support(c)}")
        lines.append(f"- `configs/{name}.yaml` ({r['mode']}, {num(r['ref_cells'])} cells, d = {r['diameter']:g} m): "
                     + "; ".join(parts))
    if lines:
        out += ("Findings " + ", ".join(str(n) for n in RESOLUTION_FINDINGS) + " judged at each resolution (in "
                "parentheses: the share of seed resamples that agree; "
                + "; ".join(f"{n}: {FINDING_TEXT[n]}" for n in RESOLUTION_FINDINGS) + "):\n\n"
                + "\n".join(lines) + "\n\n")
    if check:
        out += _tol_check(check, rows) + "\n\n"
    return out + f"Machine: {machine_of(rows + check)}, {date_of(rows + check)}.\n"


def _flag_counts(rows: list[dict]) -> str:
    """How many of the rows carry each flag (but the force ramp's, which every force-ramp case carries)."""
    from collections import Counter

    c = Counter(f for r in rows for f in str(r["flags"] or "").split(";") if f and f != "force_ramp_inertia")
    return (", ".join(f"{k} {v}" for k, v in sorted(c.items())) or "none") + f" of {len(rows)}"


TOL_CHECK = "resolution_tol_check"   # the resolution study's cases again at half the tolerance


def _tol_check(check: list[dict], rows: list[dict]) -> str:
    """The largest change of each strength, per loading, from the default tol to half of it."""
    key = lambda r: (r["mode"], r["ref_cells"], r["diameter"], r["eta"], r["theta"], r["seed"])  # noqa: E731
    base = {key(r): r for r in rows}
    parts = []
    for mode in ("force", "velocity"):
        pairs = [(c, base[key(c)]) for c in check if c["mode"] == mode and key(c) in base]
        if not pairs:
            continue
        d = {k: [abs(c[k] / b[k] - 1) for c, b in pairs if math.isfinite(c[k]) and math.isfinite(b[k])]
             for k in ("sigma_y_over_Cn", "sigma_c_over_Cn")}
        one = sum(math.isfinite(c["sigma_c_over_Cn"]) != math.isfinite(b["sigma_c_over_Cn"]) for c, b in pairs)
        moved = lambda k: (f"by at most {pct(max(d[k], default=math.nan), False)} (median "  # noqa: E731
                           f"{pct(statistics.median(d[k]) if d[k] else math.nan, False)})")
        parts.append(f"under the {'force ramp' if mode == 'force' else 'velocity test'} ({len(pairs)} cases) σ_y "
                     f"moves {moved('sigma_y_over_Cn')} and σ_c {moved('sigma_c_over_Cn')}"
                     + (f", and {one} case(s) have a σ_c at one tolerance only (a runaway or no failure at the "
                        "other)" if one else ""))
    cells = sorted({num(r["ref_cells"]) for r in check})
    return (f"Halving the tolerance (`configs/{TOL_CHECK}.yaml`: seed 1 of the {', '.join(cells)}-cell points, "
            "η = 1, 3, 6 × θ = 0, 90°): " + "; ".join(parts) + ".")


SIZE_EFFECT = RESULTS / "size_effect" / "size_effect.csv"   # written by `rockcd size-effect ... --out`


def block_size_effect() -> str:
    """The two size-effect laws fitted over the resolution study (rockcd size-effect): in the cells across
    the diameter at d = 1 m, and in d at one cell size."""
    with SIZE_EFFECT.open(newline="") as f:
        rows = list(csv.DictReader(f))
    fl = lambda x: float(x) if x not in ("", None) else math.nan  # noqa: E731

    def iv(r, k):
        v, lo, hi = fl(r[k]), fl(r[f"{k}_lo"]), fl(r[f"{k}_hi"])
        if math.isnan(v):
            return "–"
        g = lambda x: ("∞" if x > 0 else "−∞") if math.isinf(x) else f"{x:.3g}"  # noqa: E731
        return f"{g(v)} [{g(lo)}, {g(hi)}]"

    out = ""
    for series in ("cells", "diameter"):
        g = [r for r in rows if r["series"] == series]
        if not g:
            continue
        has_ratio = series == "cells" and any(r.get("size_ratio") not in ("", None) for r in g)
        b = "n_b" if series == "cells" else "d_b"
        sizes = g[0]["sizes"].split()
        if series == "cells":
            out += (f"Against n, the cells across the diameter, at d = {fl(g[0]['diameter']):g} m ("
                    + ", ".join(num(float(x)) for x in sizes) + " reference cells):\n\n")
        else:
            pairs = [x.split(":") for x in sizes]
            out += (f"Against d at one cell size (d/n = {fl(g[0]['cell_size']):.4g} m: d = "
                    + ", ".join(f"{float(d):g}" for d, _ in pairs) + " m at "
                    + ", ".join(num(float(n)) for _, n in pairs) + " reference cells):\n\n")
        out += ("| loading | η | θ | strength | cases (sizes) | σ_∞/C_n [95 %] | "
                + ("n_b [95 %]" if series == "cells" else "d_b [m] [95 %]") + " | Weibull m [95 %] | "
                + ("σ(d_large)/σ(d_small) at fixed cells [95 %] | " if has_ratio else "") + "lower bounds left out |\n"
                + "|---|---|---|---|---|---|---|---|" + ("---|" if has_ratio else "") + "---|\n")
        for r in g:
            what = "σ_y" if r["strength"].startswith("sigma_y") else "σ_c"
            ratio = ""
            if has_ratio:
                ratio = (f"{iv(r, 'size_ratio')} (d = {fl(r['d_large']):g} / {fl(r['d_small']):g} m, "
                         f"{num(fl(r['ratio_ref_cells']))} cells) | " if r.get("size_ratio") not in ("", None)
                         else "– | ")
            out += (f"| {r['mode']} | {fl(r['eta']):g} | {fl(r['theta']):g}° | {what} | {r['n_cases']} "
                    f"({r['n_sizes']}) | {iv(r, 'sigma_inf')} | {iv(r, b)} | {iv(r, 'm')} | {ratio}"
                    f"{r['n_lower_bounds']} |\n")
        out += "\n"
    return out


def minutes(s: float) -> str:
    s = round(s)   # whole seconds first: 239.6 s is 4 min 00 s, not 3 min 60 s
    return f"{s} s" if s < 90 else f"{s // 60} min {s % 60:02d} s"


def block_expect() -> str:
    r = default_run()
    b = bounded()
    v400 = next(x for x in b if x["cells"] == 400 and x["mode"] == "velocity" and x["tighten"] == 1)
    sizes = ", ".join(num(c) for c in sorted({x["cells"] for x in b}))
    vsizes = ", ".join(num(c) for c in sorted({x["cells"] for x in b if x["mode"] == "velocity"}))
    if vsizes != sizes:
        sizes += f" (the velocity test at {vsizes})"
    def worst(k: str, mode: str) -> float:
        return max(abs(x[k]) for x in b if x["mode"] == mode and x["tighten"] == 1 and math.isfinite(x[k]))

    o = next(x for x in orderings() if x["n_cells"] == 400 and x["mode"] == "velocity")
    of = next(x for x in orderings() if x["n_cells"] == 400 and x["mode"] == "force")
    st = {x["config"]: x for x in studies()}
    p, q = st.get("configs/paper.yaml"), st.get("configs/paper_replicates.yaml")
    text = (
        f"- The default test (η = 1, 400 cells, velocity-driven at 0.04 m/s, h = 4 ms, tol = {v400['tol']:.2g}, "
        f"NSGS with momentum) gives σ_c/C_n = {r['sigma_c_over_Cn']:.3f} and σ_y/C_n = "
        f"{v400['sigma_y_over_Cn']:.4f} in {r['run_s_median']:.2f} s of run time on one core "
        f"({num(r['steps'])} steps, {num(r['sweeps'])} sweeps; `benchmarks/bench_run.py`, {machine_of([r])}; "
        "docs/benchmarks.md).\n"
        f"- The stopping rule against a 4× tighter stopping test at {sizes} cells: under the velocity test "
        f"F_c moves by at most {pct(worst('d_F_c', 'velocity'), False)} and σ_y by at most "
        f"{pct(worst('d_sigma_y_over_Cn', 'velocity'), False)}; under the paper's force ramp by up to "
        f"{pct(worst('d_F_c', 'force'), False)} and {pct(worst('d_sigma_y_over_Cn', 'force'), False)} (its peak "
        "carries the platen's inertia, flagged `force_ramp_inertia`: use the velocity test for a strength to "
        "defend; docs/accuracy.md, \"The stopping rule\"). E_c, a count of the bonds broken up to the split, "
        f"moves by up to {pct(worst('d_Ec_over_2gamma_d', 'velocity'), False)} (velocity) and "
        f"{pct(worst('d_Ec_over_2gamma_d', 'force'), False)} (force): no stopping rule bounds it, and over contact "
        f"orderings alone it spreads by {pct(o['Ec_over_2gamma_d_range'], False)} (velocity) and "
        f"{pct(of['Ec_over_2gamma_d_range'], False)} (force) at 400 cells.\n"
        f"- The forces of a rigid hyperstatic assembly are not unique: visiting the contacts in another order "
        f"moves F_c over a range of {pct(o['F_c_range'], False)} and σ_y over {pct(o['sigma_y_over_Cn_range'], False)} "
        "on the default case; a difference between two runs below that is not resolved "
        "(docs/accuracy.md, \"Contact order\"). Different samples of one η differ far more: quote a mean over "
        "seeds (`grid.replicates`).\n")
    base = {x["cells"]: x for x in runs() if x["settings"] == "defaults"}
    two = [x for x in runs() if x["settings"] == "solver.order=banded threads=2" and x["cells"] in base]
    if two:
        sizes = "; ".join(f"{num(x['cells'])} cells {x['run_s_median']:.2f} s against {base[x['cells']]['run_s_median']:.2f} s, "
                          f"σ_c {pct(x['sigma_c_over_Cn'] / base[x['cells']]['sigma_c_over_Cn'] - 1)}" for x in two)
        text += ("- On both cores: `rockcd run --set solver.order=banded` sweeps on 2 threads, the same bits on any "
                 "thread count, against the default order on one (the banded order is another contact order, so "
                 f"σ_c moves by a contact order's amount): {sizes} (docs/solver.md, \"The banded sweep\").\n")
    if p and q:
        text += (f"- The paper's whole study, `configs/paper.yaml` ({p['cases']:.0f} cases), runs in "
                 f"{minutes(p['wall_s'])} on {p['n_jobs']:.0f} cores, {p['censored']:.0f} of its σ_c read at the "
                 f"travel limit (lower bounds); with 5 sample seeds per point (`configs/paper_replicates.yaml`, "
                 f"{q['cases']:.0f} cases) in {minutes(q['wall_s'])} (docs/paper_study.md, which gives the "
                 "verdict on each of the paper's findings and the measured cause of each that fails).\n")
    return text


BLOCKS = {
    "expect": block_expect,
    "stopping": block_stopping,
    "orderings": block_orderings,
    "convergence": block_convergence,
    "gravity": block_gravity,
    "travel": block_travel,
    "runs": block_runs,
    "size-cost": block_size_cost,
    "solver": block_solver,
    "threads": block_threads,
    "banded-runs": block_banded_runs,
    "studies": block_studies,
    "yade": block_yade,
    "strength-checks": block_strength_checks,
    "rule-verdicts": block_rule_verdicts,
    "mesh": block_mesh,
    "verdicts": block_verdicts,
    "laws": block_laws,
    "brittle": block_brittle,
    "resolution": block_resolution,
    "choices": block_choices,
    "loose": block_loose,
    "size-effect": block_size_effect,
}


# ------------------------------------------------------------------------------------------- files

def render(text: str) -> str:
    """``text`` with every numbers block rendered from the CSVs."""
    def one(m: re.Match) -> str:
        name = m.group("name")
        if name not in BLOCKS:
            raise KeyError(f"unknown numbers block {name!r} (known: {', '.join(BLOCKS)})")
        return m.group(1) + BLOCKS[name]() + m.group(4)
    return BLOCK.sub(one, text)


def blocks(text: str) -> dict[str, str]:
    return {m.group("name"): m.group("body") for m in BLOCK.finditer(text)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="rewrite the out-of-date blocks")
    a = ap.parse_args()
    stale = []
    for name in FILES:
        path = ROOT / name
        text = path.read_text()
        new = render(text)
        if new != text:
            stale.append(name)
            if a.write:
                path.write_text(new)
    for name in stale:
        print(("rewrote " if a.write else "out of date: ") + name)
    return 1 if stale and not a.write else 0


if __name__ == "__main__":
    sys.exit(main())
