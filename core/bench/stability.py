"""The stability map (docs/accuracy.md): where contact dynamics stops being trustworthy.

Four parts: (a) time step x loading rate (inertia, the quasi-static limit),
(b) tolerance x sweep cap (a rigid assembly turning "elastic"), (c) bond
ductility down to very brittle (the spread of F_c over contact orderings and
sample seeds), (d) the sample size (the case's solver against its own
tightened reference at each size). Each part states its criterion of
"trustworthy" (:data:`CRITERIA`) and where the boundary lies;
rockcd.core.flags turns the boundaries into a-priori flags.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from rockcd.core.bench.variants import _rel, label_log_axis, run_variants
from rockcd.core.config import CaseConfig
from rockcd.core.figures import new_figure, save_figure
from rockcd.core.progress import say
from rockcd.core.sample import load_or_generate_sample

# ---------------------------------------------------------------------------
# 2. The stability map
# ---------------------------------------------------------------------------
STABILITY_GRID: dict[str, list] = {
    # (a) inertia: time step x platen speed (velocity mode), plus force-ramp rates at the case's h
    "h": [0.002, 0.004, 0.008, 0.016],
    "velocity": [0.01, 0.02, 0.04, 0.08, 0.16],
    "force_rate": [1e4, 2e4, 4e4],
    # (b) the solver stopping early
    "tol": [1e-5, 1e-4, 3e-4, 1e-3, 3e-3],
    "max_sweeps": [30, 100, 300, 1000, 2000],
    # (c) brittleness and non-uniqueness
    "delta_c": [0.01, 0.003, 0.001, 0.0003],
    "orderings": [4],   # shuffled contact orders (order_seed 0..k-1) besides the fixed one
    "seeds": [3],       # further sample seeds (sample.seed + 1 .. + k), fixed order
    # (d) the sample size
    "sizes": [60, 150, 400],
}
PARTS = {"a": "time step x loading rate (inertia)", "b": "tolerance x sweep cap (early stop)",
         "c": "bond ductility: spread over orderings and seeds", "d": "sample size"}
REF_TOL = 0.1            # (d): the reference of a size is the base case's solver at this share of its tol...
REF_CAP = 4              # ...with this many times its sweep cap
TRUST_DF = 0.02          # |dF_c| below this vs the part's reference...
TRUST_KINETIC = 0.05     # ...kinetic energy below this share of the external work at F_c...
TRUST_NONCONV = 0.05     # ...and at most this share of the steps up to F_c at the sweep cap
TRUST_SPREAD = 0.02      # (c): range of F_c over orderings below this share of the mean
CRITERIA = {
    "a": f"|F_c / F_c(smallest h, slowest rate) - 1| < {TRUST_DF:.0%} and kinetic energy at F_c < "
         f"{TRUST_KINETIC:.0%} of W_ext",
    "b": f"|F_c / F_c(tightest tol, largest cap) - 1| < {TRUST_DF:.0%} and at most {TRUST_NONCONV:.0%} of the "
         "steps up to F_c at the sweep cap",
    "c": f"range of F_c over the contact orderings < {TRUST_SPREAD:.0%} of their mean (the seed spread is the "
         "sample's own scatter, reported beside it)",
    "d": f"|F_c / F_c(the base solver at {REF_TOL:g} tol, {REF_CAP} x the cap, same sample) - 1| < {TRUST_DF:.0%} "
         f"and at most {TRUST_NONCONV:.0%} of the steps up to F_c at the sweep cap",
}


STABILITY_BASE = {"sample.n_cells": 150, "sample.exact_cells": True, "output.progress": False}


def _stability_jobs(base, sample, grid: Mapping[str, list], parts: str):
    """[(meta, CaseConfig, sample)] for the parts asked."""
    jobs = []
    g = grid
    if "a" in parts:
        for h in g["h"]:
            for v in g["velocity"]:
                c = base.with_overrides({"solver.h": h, "loading.mode": "velocity", "loading.velocity": v})
                jobs.append(({"part": "a", "variant": f"h={h:g} v={v:g}"}, c, sample))
        for fr in g.get("force_rate", []):
            c = base.with_overrides({"loading.mode": "force", "loading.force_rate": fr})
            jobs.append(({"part": "a", "variant": f"force ramp {fr:g} N/m/s"}, c, sample))
    if "b" in parts:
        for tol in g["tol"]:
            for ms in g["max_sweeps"]:
                c = base.with_overrides({"solver.tol": tol, "solver.max_sweeps": int(ms)})
                jobs.append(({"part": "b", "variant": f"tol={tol:g} max_sweeps={int(ms)}"}, c, sample))
    if "c" in parts:
        k_ord = int(g["orderings"][0])
        k_seed = int(g["seeds"][0])
        d0 = base.delta_c
        for dc in g["delta_c"]:
            # keep the platen travel per step at the case's share of delta_c: only brittleness changes
            h = base.solver.h * min(1.0, dc / d0)
            c0 = base.with_overrides({"material.delta_c": dc, "solver.h": h})
            jobs.append(({"part": "c", "variant": f"delta_c={dc:g} fixed order", "group": "order",
                          "replicate": -1}, c0, sample))
            for j in range(k_ord):
                c = c0.with_overrides({"solver.shuffle": True, "solver.order_seed": j})
                jobs.append(({"part": "c", "variant": f"delta_c={dc:g} order {j}", "group": "order",
                              "replicate": j}, c, sample))
            for j in range(1, k_seed + 1):
                c = c0.with_overrides({"sample.seed": base.sample.seed + j})
                jobs.append(({"part": "c", "variant": f"delta_c={dc:g} seed +{j}", "group": "seed",
                              "replicate": j}, c, None))
            if h < base.solver.h:
                # the same orderings at the case's own h: what a user running a brittle case gets
                c1 = base.with_overrides({"material.delta_c": dc})
                for j in range(-1, k_ord):
                    c = c1 if j < 0 else c1.with_overrides({"solver.shuffle": True, "solver.order_seed": j})
                    name = "fixed order" if j < 0 else f"order {j}"
                    jobs.append(({"part": "c", "variant": f"delta_c={dc:g} h={base.solver.h:g} {name}",
                                  "group": "order_case_h", "replicate": j}, c, sample))
    if "d" in parts:
        for n in g["sizes"]:
            cn = base.with_overrides({"sample.n_cells": int(n)})
            smp = sample if int(n) == sample.n_cells else load_or_generate_sample(cn)
            ref = cn.with_overrides({"solver.tol": REF_TOL * base.solver.tol,
                                     "solver.max_sweeps": REF_CAP * base.solver.max_sweeps})
            jobs.append(({"part": "d", "variant": f"reference n={int(n)}", "cells": smp.n_cells,
                          "role": "reference"}, ref, smp))
            jobs.append(({"part": "d", "variant": f"n={int(n)}", "cells": smp.n_cells, "role": "case"}, cn, smp))
    return jobs


def _trusted(ok_df: bool, r: Mapping, kinetic: bool = False, nonconv: bool = False) -> bool:
    if r.get("error") or r.get("diverged"):
        return False
    good = ok_df
    if kinetic:
        good = good and r["kinetic_ratio_at_Fc"] < TRUST_KINETIC
    if nonconv:
        good = good and r["nonconverged_fraction"] <= TRUST_NONCONV
    return bool(good)


def _spread(vals: Sequence[float]) -> tuple[float, float, float]:
    v = np.asarray([x for x in vals if math.isfinite(x)], float)
    if len(v) < 2:
        return (float(v.mean()) if len(v) else math.nan, math.nan, math.nan)
    m = float(v.mean())
    return m, float(v.std(ddof=1) / m), float((v.max() - v.min()) / m)


def _finish_stability(rows: list[dict], grid: Mapping[str, list]) -> None:
    """Add the reference comparison and the trusted column to every row (in place)."""
    a = [r for r in rows if r["part"] == "a"]
    if a:
        vel = [r for r in a if r["loading.mode"] == "velocity" and math.isfinite(r["F_c"])]
        if vel:
            ref = min(vel, key=lambda r: (r["loading.velocity"], r["solver.h"]))
            for r in a:
                r["reference"] = ref["variant"]
                r["dF_c"] = _rel(r["F_c"], ref["F_c"])
                slow = [q for q in vel if q["solver.h"] == r["solver.h"]]
                r["dF_c_vs_slowest_same_h"] = (_rel(r["F_c"], min(slow, key=lambda q: q["loading.velocity"])["F_c"])
                                               if slow and r["loading.mode"] == "velocity" else math.nan)
                r["trusted"] = _trusted(abs(r["dF_c"]) < TRUST_DF, r, kinetic=True)
    b = [r for r in rows if r["part"] == "b" and math.isfinite(r["F_c"])]
    if b:
        ref = min(b, key=lambda r: (r["solver.tol"], -r["solver.max_sweeps"]))
        for r in (r for r in rows if r["part"] == "b"):
            r["reference"] = ref["variant"]
            r["dF_c"] = _rel(r["F_c"], ref["F_c"])
            r["trusted"] = _trusted(abs(r["dF_c"]) < TRUST_DF, r, nonconv=True)
    c = [r for r in rows if r["part"] == "c"]
    for dc in sorted({r["delta_c"] for r in c}):
        grp = [r for r in c if r["delta_c"] == dc]
        order = [r["F_c"] for r in grp if r["group"] == "order"]
        seeds = [r["F_c"] for r in grp if r["group"] == "seed" or (r["group"] == "order" and r["replicate"] == -1)]
        at_h = [r["F_c"] for r in grp if r["group"] == "order_case_h"]
        m, sd, rg = _spread(order)
        ms, sds, rgs = _spread(seeds)
        mh, sdh, rgh = _spread(at_h)
        fixed = next((r for r in grp if r["group"] == "order" and r["replicate"] == -1), None)
        for r in grp:
            r.update(order_mean=m, order_std=sd, order_range=rg, seed_mean=ms, seed_std=sds, seed_range=rgs,
                     order_case_h_mean=mh, order_case_h_std=sdh, order_case_h_range=rgh)
            r["reference"] = fixed["variant"] if fixed else ""
            r["dF_c"] = _rel(r["F_c"], fixed["F_c"]) if fixed else math.nan
            rng = rgh if r["group"] == "order_case_h" else rg
            r["trusted"] = bool(math.isfinite(rng) and rng < TRUST_SPREAD and not r.get("error"))
    d = [r for r in rows if r["part"] == "d"]
    for n in sorted({r["cells"] for r in d}):
        grp = [r for r in d if r["cells"] == n]
        ref = next((r for r in grp if r["role"] == "reference" and math.isfinite(r["F_c"])), None)
        for r in grp:
            r["reference"] = ref["variant"] if ref else ""
            r["dF_c"] = _rel(r["F_c"], ref["F_c"]) if ref and not r.get("diverged") else math.nan
            r["trusted"] = (r["role"] == "reference"
                            or _trusted(math.isfinite(r["dF_c"]) and abs(r["dF_c"]) < TRUST_DF, r, nonconv=True))
    for r in rows:
        r.setdefault("dF_c", math.nan)
        r.setdefault("trusted", False)



def stability_boundaries(rows: Sequence[Mapping]) -> list[dict]:
    """Where each part stops being trustworthy: one row per part (criterion, trusted, untrusted, boundary)."""
    out = []

    def names(sel):
        return "; ".join(r["variant"] for r in sel) or "-"

    for part in PARTS:
        rs = [r for r in rows if r["part"] == part]
        if not rs:
            continue
        good = [r for r in rs if r["trusted"]]
        bad = [r for r in rs if not r["trusted"]]
        rec = {"part": part, "study": PARTS[part], "criterion": CRITERIA[part], "runs": len(rs),
               "trusted_runs": len(good)}
        if part == "a":
            vel = [r for r in rs if r["loading.mode"] == "velocity"]
            tps_good = [r["travel_per_step_over_delta_c"] for r in vel if r["trusted"]]
            tps_bad = [r["travel_per_step_over_delta_c"] for r in vel if not r["trusted"]]
            rec["boundary"] = (f"trusted velocity runs: travel per step / delta_c <= {max(tps_good):.3g}"
                               if tps_good else "no velocity run trusted")
            if tps_bad:
                rec["boundary"] += f"; untrusted from {min(tps_bad):.3g}"
            frc = [r for r in rs if r["loading.mode"] == "force"]
            if frc:
                rec["boundary"] += ("; force ramp: " + ", ".join(
                    f"{r['loading.force_rate']:g} N/m/s K/W={r['kinetic_ratio_at_Fc']:.3g} dF_c={100 * r['dF_c']:+.1f}%"
                    for r in frc))
        elif part == "b":
            worst_ok_tol = max((r["solver.tol"] for r in good), default=math.nan)
            min_ok_cap = min((r["solver.max_sweeps"] for r in good), default=math.nan)
            rec["boundary"] = f"largest trusted tol {worst_ok_tol:g}; smallest trusted sweep cap {min_ok_cap:g}"
            ref = next((r for r in rs if r["variant"] == rs[0].get("reference")), None)
            if ref is not None:
                rec["boundary"] += (f"; the reference ({ref['variant']}) has {100 * ref['nonconverged_fraction']:.0f}% "
                                    "of its steps at the cap")
            rec["boundary"] += "; " + ", ".join(f"{r['variant']}: {100 * r['dF_c']:+.1f}%" for r in rs
                                                if math.isfinite(r["dF_c"]))
        elif part == "c":
            lines = []
            for dc in sorted({r["delta_c"] for r in rs}, reverse=True):
                r0 = next(r for r in rs if r["delta_c"] == dc)
                line = (f"delta_c={dc:g}: orderings range {100 * r0['order_range']:.2f}% "
                        f"(std {100 * r0['order_std']:.2f}%), seeds range {100 * r0['seed_range']:.1f}%")
                if math.isfinite(r0["order_case_h_range"]):
                    line += f", orderings at the case's h range {100 * r0['order_case_h_range']:.2f}%"
                lines.append(line)
            ok_dc = [r["delta_c"] for r in good if r["group"] == "order"]
            rec["boundary"] = (f"smallest trusted delta_c {min(ok_dc):g} m; " if ok_dc else "no delta_c trusted; ") + \
                "; ".join(lines)
        else:
            rec["boundary"] = "; ".join(
                f"{r['variant']}: " + ("ERROR" if r.get("error") else
                                       f"dF_c={100 * r['dF_c']:+.1f}% cpu={r['cpu_s']:.1f}s "
                                       f"sweeps/step={r['sweeps_per_step']:.0f}")
                for r in rs if r["role"] != "reference")
        rec["trusted"] = names(good)
        rec["untrusted"] = names(bad)
        out.append(rec)
    return out


def stability_study(base=None, grid: Mapping[str, list] | None = None, parts: str = "abcd", n_jobs: int = 2,
                    progress=True) -> tuple[list[dict], list[dict]]:
    """Run the stability map; (rows, boundaries). base: a CaseConfig (default: STABILITY_BASE)."""

    if base is None:
        base = CaseConfig().with_overrides(STABILITY_BASE)
    g = dict(STABILITY_GRID)
    if grid:
        unknown = [k for k in grid if k not in STABILITY_GRID]
        if unknown:
            raise ValueError(f"unknown stability grid key(s) {unknown}; known: {', '.join(STABILITY_GRID)}")
        g.update({k: list(v) for k, v in grid.items()})
    bad = set(parts) - set(PARTS)
    if bad or not parts:
        raise ValueError(f"parts must be letters of '{''.join(PARTS)}', got {parts!r}")
    sample = load_or_generate_sample(base)
    jobs = _stability_jobs(base, sample, g, parts)
    say(progress, f"bench stability: parts {parts}, {len(jobs)} runs, {sample.n_cells}-cell sample, "
                   f"{n_jobs} process(es)")
    rows = run_variants(jobs, n_jobs=n_jobs, progress=progress, label="stability")
    _finish_stability(rows, g)
    return rows, stability_boundaries(rows)


def _loglog(ax, xlabel: str, ylabel: str, title: str) -> None:
    ax.set_xscale("log")
    ax.set_yscale("log")
    label_log_axis(ax.xaxis)
    label_log_axis(ax.yaxis)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)


def plot_stability(rows: Sequence[Mapping], path: str | Path) -> Path:
    """One panel per part; untrusted cells hatched / marked x."""
    parts = [p for p in PARTS if any(r["part"] == p for r in rows)]
    ncol = 2 if len(parts) > 1 else 1
    nrow = max(1, math.ceil(len(parts) / ncol))
    fig = new_figure((7.0 * ncol, 5.6 * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False)
    for ax in axes.ravel()[len(parts):]:
        ax.set_axis_off()
    for ax, p in zip(axes.ravel(), parts):
        rs = [r for r in rows if r["part"] == p]
        if p in "ab":
            if p == "a":
                rs = [r for r in rs if r["loading.mode"] == "velocity"]
                xk, yk, xl, yl = "loading.velocity", "solver.h", "platen speed [m/s]", "h [s]"
            else:
                xk, yk, xl, yl = "solver.max_sweeps", "solver.tol", "max_sweeps", "tol"
            xs = sorted({r[xk] for r in rs})
            ys = sorted({r[yk] for r in rs})
            z = np.full((len(ys), len(xs)), np.nan)
            for r in rs:
                z[ys.index(r[yk]), xs.index(r[xk])] = 100 * r["dF_c"]
            lim = max(5.0, np.nanmax(np.abs(z)) if np.isfinite(z).any() else 5.0)
            im = ax.imshow(z, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
            for r in rs:
                i, j = ys.index(r[yk]), xs.index(r[xk])
                extra = (f"K/W {100 * r['kinetic_ratio_at_Fc']:.1f}%" if p == "a"
                         else f"nc {100 * r['nonconverged_fraction']:.0f}%")
                txt = "error" if r.get("error") else f"{100 * r['dF_c']:+.1f}%\n{extra}"
                ax.text(j, i, txt + ("" if r["trusted"] else "\n✗"), ha="center", va="center", fontsize=7)
            ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
            ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
            fig.colorbar(im, ax=ax, label="ΔF_c vs reference [%]", shrink=0.8)
            ax.set_title(f"({p}) {PARTS[p]}\n✗ = untrusted", fontsize=9)
        elif p == "c":
            dcs = sorted({r["delta_c"] for r in rs})
            o = [next(r for r in rs if r["delta_c"] == dc) for dc in dcs]
            ax.plot(dcs, [100 * r["order_range"] for r in o], "o-", label="range over orderings")
            ax.plot(dcs, [100 * r["order_std"] for r in o], "s--", label="std over orderings")
            ax.plot(dcs, [100 * r["seed_range"] for r in o], "^-", label="range over sample seeds")
            if any(math.isfinite(r["order_case_h_range"]) for r in o):
                ax.plot(dcs, [100 * r["order_case_h_range"] for r in o], "v-.",
                        label="range over orderings, the case's h")
            ax.axhline(100 * TRUST_SPREAD, color="0.4", ls=":", lw=1, label="criterion")
            _loglog(ax, "δ_c [m]", "spread of F_c [% of mean]", f"(c) {PARTS['c']}")
        else:
            for role in ("reference", "case"):
                sel = sorted((r for r in rs if r["role"] == role and not r.get("error")), key=lambda r: r["cells"])
                if not sel:
                    continue
                ref = role == "reference"
                ax.plot([r["cells"] for r in sel], [r["cpu_s"] for r in sel], ":" if ref else "o-",
                        color="k" if ref else "C0", label="reference (tol / 10, 4 x the cap)" if ref else "the case")
                for r in sel:
                    if not ref:
                        ax.annotate(f"{100 * r['dF_c']:+.1f}%" + ("" if r["trusted"] else " ✗"),
                                    (r["cells"], r["cpu_s"]), fontsize=7, textcoords="offset points", xytext=(4, -10))
            _loglog(ax, "cells", "CPU time of the run [s]", f"(d) {PARTS['d']}\nlabels: ΔF_c vs the size's "
                    "reference; ✗ untrusted")
    return save_figure(fig, path, dpi=130)


