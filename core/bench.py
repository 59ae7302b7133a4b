"""Speed against accuracy, and where the methods fail (docs/accuracy.md).

Three studies and one rule drawn from them:

* :func:`accuracy_study` -- one case over a grid of the settings that trade
  cost for accuracy (time step, loading rate, tolerance, sweep cap,
  relaxation, warm start, extrapolation), varied one at a time around the
  case's values, each run measured against a most-refined reference run and
  against the limit-analysis load F_LA; :func:`pareto_front` and
  :func:`plot_accuracy` draw error against wall time.
* :func:`stability_study` -- the stability map: (a) time step x loading rate
  (inertia, the quasi-static limit), (b) tolerance x sweep cap (a rigid
  assembly turning "elastic"), (c) bond ductility down to very brittle (the
  spread of F_c over contact orderings and sample seeds), (d) Jacobi against
  Gauss-Seidel with relaxation. Each part states its criterion of
  "trustworthy" (:data:`CRITERIA`) and where the boundary lies.
* :func:`solver_rates` -- NSGS contact updates per second against the number
  of contact points, on a bonded grid of square cells (one core).
* :func:`reliability_flags` -- the a-priori flags a case's settings earn by
  falling in a region the map found unreliable (:data:`RELIABILITY_TEXT`).

Every study runs on one sample generated once (``load_or_generate_sample``)
and passed to every run, so only the settings change between runs.
"""

from __future__ import annotations

import csv
import math
import os
import platform
import statistics
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "DEFAULT_ACCURACY_GRID", "DEFAULT_REFERENCE", "STABILITY_GRID", "CRITERIA", "RELIABILITY_TEXT",
    "THRESHOLDS", "accuracy_variants", "accuracy_study", "pareto_front", "plot_accuracy", "stability_study",
    "stability_boundaries", "plot_stability", "read_rows", "solver_rates", "grid_scene", "machine", "measure_rate",
    "reliability_flags", "parse_grid_option", "write_csv", "run_variants", "RATE",
]

RATE = "rate"   # grid alias: loading.velocity (velocity mode) or loading.force_rate (force mode)

# ---------------------------------------------------------------------------
# The accuracy grid: values are absolute, or "*k" = k times the case's value
# ---------------------------------------------------------------------------
DEFAULT_ACCURACY_GRID: dict[str, list] = {
    "solver.h": ["*2", "*0.5"],
    RATE: ["*2", "*0.5"],
    "solver.tol": ["*10", "*3", "*0.1"],
    "solver.max_sweeps": [100, 300, 1000],
    "solver.omega": [0.8, 1.2],
    "solver.warm_start": [False],
    "solver.extrapolate": [False],
}
# the most refined run every variant is measured against
DEFAULT_REFERENCE: dict[str, Any] = {"solver.h": "*0.25", RATE: "*0.5", "solver.tol": "*0.1",
                                     "solver.max_sweeps": "*5"}
NOISE_ORDERINGS = 2   # default + this many shuffled orderings give the noise floor (non-uniqueness)

# the measured quantities and the cost columns of every run row
RESULT_KEYS = ("F_c", "sigma_c_over_Cn", "Ec_over_2gamma_d", "Z_star", "t_c", "steps", "sweeps",
               "contact_updates", "wall_s", "nonconverged_fraction", "kinetic_ratio_at_Fc")
SETTING_KEYS = ("solver.h", "loading.mode", "loading.velocity", "loading.force_rate", "solver.tol",
                "solver.max_sweeps", "solver.omega", "solver.warm_start", "solver.extrapolate", "solver.jacobi",
                "solver.shuffle", "solver.order_seed", "sample.seed", "solver.method")


# ---------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------
def _rate_key(cfg) -> str:
    return "loading.velocity" if cfg.loading.mode == "velocity" else "loading.force_rate"


def _resolve_key(cfg, key: str) -> str:
    return _rate_key(cfg) if key == RATE else key


def _resolve_value(cfg, key: str, value: Any) -> Any:
    """A grid value for cfg: '*k' means k times cfg's value (ints stay ints)."""
    if isinstance(value, str) and value.startswith("*"):
        base = cfg.get(key)
        v = float(value[1:]) * base
        return int(round(v)) if isinstance(base, int) and not isinstance(base, bool) else v
    return value


def _parse_scalar(text: str) -> Any:
    t = text.strip()
    if t.startswith("*"):
        float(t[1:])  # validates
        return t
    low = t.lower()
    if low in ("true", "on", "yes"):
        return True
    if low in ("false", "off", "no"):
        return False
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def parse_grid_option(items: Iterable[str]) -> dict[str, list]:
    """``["solver.h=0.002,*2", "solver.warm_start=false"]`` -> {key: [values]} (raises ValueError)."""
    out: dict[str, list] = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--grid {item!r}: expected KEY=V1,V2,...")
        k, v = item.split("=", 1)
        vals = [_parse_scalar(x) for x in v.split(",") if x.strip()]
        if not k.strip() or not vals:
            raise ValueError(f"--grid {item!r}: expected KEY=V1,V2,... with at least one value")
        out[k.strip()] = vals
    return out


def write_csv(rows: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """Rows (dicts) to CSV, columns in first-seen order; floats written with 6 significant digits."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)

    def fmt(v):
        if isinstance(v, bool) or v is None:
            return "" if v is None else str(v).lower()
        if isinstance(v, float):
            return "" if not math.isfinite(v) else f"{v:.6g}"
        return v

    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=cols, restval="", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(v) for k, v in r.items()})
    return path


def _log(progress: bool | Callable[[str], None], text: str) -> None:
    if callable(progress):
        progress(text)
    elif progress:
        print(text, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------
# Running a list of variants of one case (joblib processes)
# ---------------------------------------------------------------------------
def _run_one(meta: dict, cfg_dict: dict, sample) -> dict:
    """One run -> a flat row: meta, the settings, the results, flags, error (never raises)."""
    from rockcd.core.config import CaseConfig
    from rockcd.core.run import run_case

    cfg = CaseConfig.from_dict(cfg_dict)
    row = dict(meta)
    for k in SETTING_KEYS:
        row[k] = cfg.get(k)
    row["delta_c"] = cfg.delta_c
    row["travel_per_step_over_delta_c"] = (cfg.solver.h * cfg.loading.velocity / cfg.delta_c
                                           if cfg.loading.mode == "velocity" else math.nan)
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = run_case(cfg, sample=sample, progress=False)
    except Exception as exc:  # noqa: BLE001 - a diverging variant is a result of the study, not a crash
        row.update({k: math.nan for k in RESULT_KEYS})
        row.update(wall_s=time.perf_counter() - t0, flags="", error=f"{type(exc).__name__}: {exc}",
                   sweeps_per_step=math.nan, median_error=math.nan, max_error=math.nan, warnings="",
                   diverged=True)
        return row
    # numerical warnings (an overflow of the poses) are evidence of a diverging solver: kept, not shown
    row["warnings"] = "; ".join(sorted({f"{w.category.__name__}: {w.message}" for w in caught}))
    s = r.summary
    for k in RESULT_KEYS:
        v = s.get(k)
        row[k] = math.nan if v is None else v
    st = r.stats
    row["sweeps_per_step"] = float(np.mean(st["sweeps"])) if len(st) else math.nan
    err = np.asarray(st["error"], float) if len(st) else np.zeros(0)
    err = err[np.isfinite(err)]
    row["median_error"] = float(np.median(err)) if len(err) else math.nan
    row["max_error"] = float(np.max(err)) if len(err) else math.nan
    row["flags"] = ";".join(s.get("flags", []))
    row["error"] = ""
    # diverged: the poses overflowed, or the sample never carried a load (a blown-up assembly)
    d = cfg.sample.diameter
    row["diverged"] = bool("overflow" in row["warnings"] or not math.isfinite(row["F_c"])
                           or row["F_c"] < 1e-3 * cfg.material.cn * d)
    return row


def run_variants(jobs: Sequence[tuple[dict, Any, Any]], n_jobs: int = 2,
                 progress: bool | Callable[[str], None] = True, label: str = "run") -> list[dict]:
    """Run (meta, CaseConfig, sample-or-None) jobs; rows back in the jobs' order.

    n_jobs = 1 runs in this process; otherwise joblib processes (as rockcd
    sweep). A progress line per finished run.
    """
    t0 = time.perf_counter()
    rows: list[dict | None] = [None] * len(jobs)
    n = len(jobs)

    def done(k: int, row: dict) -> None:
        rows[k] = row
        m = sum(r is not None for r in rows)
        what = (f"FAILED {row['error']}" if row.get("error") else
                f"F_c={row['F_c']:.5g}  sweeps={row['sweeps']:.0f}  {row['wall_s']:.1f} s"
                + (f"  flags: {row['flags']}" if row.get("flags") else ""))
        _log(progress, f"[{label} {m}/{n}] {row.get('variant', '')}  {what}  "
                       f"(elapsed {time.perf_counter() - t0:.0f} s)")

    if n_jobs == 1 or n <= 1:
        for k, (meta, cfg, smp) in enumerate(jobs):
            done(k, _run_one(dict(meta, _k=k), cfg.to_dict(), smp))
    else:
        import joblib

        gen = joblib.Parallel(n_jobs=min(n_jobs, n), return_as="generator_unordered")(
            joblib.delayed(_run_one)(dict(meta, _k=k), cfg.to_dict(), smp) for k, (meta, cfg, smp) in enumerate(jobs))
        for row in gen:
            done(row["_k"], row)
    for r in rows:
        r.pop("_k", None)
    return rows  # type: ignore[return-value]


# ---------------------------------------------------------------------------
# 1. Accuracy against cost
# ---------------------------------------------------------------------------
def accuracy_variants(cfg, grid: Mapping[str, Sequence] | None = None,
                      reference: Mapping[str, Any] | None = None, noise_orderings: int = NOISE_ORDERINGS):
    """[(meta, CaseConfig)]: the default, the one-at-a-time variants, the noise runs and the reference.

    meta: variant (label), kind ('default' | 'variant' | 'noise' | 'reference'),
    key and value (the setting changed). Variants equal to the default are
    dropped. ConfigError (naming the key) for a bad key or value.
    """
    grid = DEFAULT_ACCURACY_GRID if grid is None else grid
    reference = DEFAULT_REFERENCE if reference is None else reference
    out = [({"variant": "default", "kind": "default", "key": "", "value": ""}, cfg)]
    seen = {cfg.hash()}
    for key, values in grid.items():
        k = _resolve_key(cfg, key)
        for v in values:
            val = _resolve_value(cfg, k, v)
            c = cfg.with_overrides({k: val})
            if c.hash() in seen:
                continue
            seen.add(c.hash())
            short = k.split(".", 1)[-1]
            out.append(({"variant": f"{short}={val:g}" if isinstance(val, float) else f"{short}={val}",
                         "kind": "variant", "key": k, "value": val}, c))
    for j in range(noise_orderings):
        c = cfg.with_overrides({"solver.shuffle": True, "solver.order_seed": j})
        out.append(({"variant": f"shuffle seed {j}", "kind": "noise", "key": "solver.order_seed", "value": j}, c))
    ref = {}
    for key, v in reference.items():
        k = _resolve_key(cfg, key)
        ref[k] = _resolve_value(cfg, k, v)
    c = cfg.with_overrides(ref)
    text = ", ".join(f"{k.split('.', 1)[-1]}={v:g}" if isinstance(v, float) else f"{k.split('.', 1)[-1]}={v}"
                     for k, v in ref.items())
    out.append(({"variant": f"reference ({text})", "kind": "reference", "key": "", "value": ""}, c))
    return out


def _rel(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return math.nan
    return a / b - 1.0


def accuracy_study(cfg, grid=None, reference=None, n_jobs: int = 2, progress=True, sample=None,
                   noise_orderings: int = NOISE_ORDERINGS, limit: bool = True) -> tuple[list[dict], dict]:
    """Run the accuracy grid of one case; (rows, info).

    Each row: the variant's settings, F_c, E_c/(2 gamma d), Z*, cost (wall_s,
    sweeps, contact_updates), and errors: dF_c, dE_c, dZ_star relative to the
    reference run (signed; err_* the absolute values), F_c_over_F_LA, pareto
    (on |dF_c| against wall time). info: F_LA, the reference row's values,
    the noise floor (largest |dF_c| of the shuffled default orderings against
    the default).
    """
    from rockcd.core.run import load_or_generate_sample

    if sample is None:
        sample = load_or_generate_sample(cfg)
    variants = accuracy_variants(cfg, grid, reference, noise_orderings)
    _log(progress, f"bench accuracy: {len(variants)} runs of one {sample.n_cells}-cell case on {n_jobs} process(es)")
    info: dict[str, Any] = {"n_cells": sample.n_cells, "F_LA": math.nan, "limit_error": ""}
    if limit:
        try:
            from rockcd.core.limit import limit_load

            m = cfg.material
            lr = limit_load(sample, m.cn, m.ct, m.mu_wall, theta_deg=cfg.loading.theta)
            info["F_LA"] = lr.F_LA
            _log(progress, f"limit analysis: F_LA = {lr.F_LA:.5g} N/m ({lr.time_s:.2f} s)")
        except Exception as exc:  # noqa: BLE001 - no F_LA column then, the CD study goes on
            info["limit_error"] = f"{type(exc).__name__}: {exc}"
    rows = run_variants([(meta, c, sample) for meta, c in variants], n_jobs=n_jobs, progress=progress,
                        label="accuracy")
    ref = next(r for r in rows if r["kind"] == "reference")
    dflt = next(r for r in rows if r["kind"] == "default")
    for r in rows:
        r["dF_c"] = _rel(r["F_c"], ref["F_c"])
        r["dE_c"] = _rel(r["Ec_over_2gamma_d"], ref["Ec_over_2gamma_d"])
        r["dZ_star"] = _rel(r["Z_star"], ref["Z_star"])
        for q in ("F_c", "E_c", "Z_star"):
            r[f"err_{q}"] = abs(r[f"d{q}"])
        r["F_LA"] = info["F_LA"]
        r["F_c_over_F_LA"] = r["F_c"] / info["F_LA"] if math.isfinite(info["F_LA"]) and info["F_LA"] > 0 else math.nan
        r["dF_c_vs_default"] = _rel(r["F_c"], dflt["F_c"])
    cands = [r for r in rows if r["kind"] != "reference"]
    mask = pareto_front([r["wall_s"] for r in cands], [r["err_F_c"] for r in cands])
    for r in rows:
        r["pareto"] = False
    for r, p in zip(cands, mask):
        r["pareto"] = bool(p)
    noise = [abs(r["dF_c_vs_default"]) for r in rows if r["kind"] == "noise" and math.isfinite(r["F_c"])]
    info.update(reference=ref["variant"], F_c_ref=ref["F_c"], noise_floor=max(noise) if noise else math.nan,
                default_err_F_c=dflt["err_F_c"], default_err_E_c=dflt["err_E_c"],
                default_err_Z_star=dflt["err_Z_star"], default_wall_s=dflt["wall_s"],
                reference_wall_s=ref["wall_s"])
    return rows, info


def pareto_front(cost: Sequence[float], error: Sequence[float]) -> np.ndarray:
    """Bool mask of the points no other point beats: none has cost <= and error <=, one of them <.

    Points with a NaN cost or error are never on the front (and beat nobody).
    """
    c = np.asarray(cost, float)
    e = np.asarray(error, float)
    ok = np.isfinite(c) & np.isfinite(e)
    out = np.zeros(len(c), bool)
    for i in np.nonzero(ok)[0]:
        dom = ok & (c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i]))
        out[i] = not dom.any()
    return out


def _floor(v, lo=1e-5):
    return np.maximum(np.nan_to_num(np.asarray(v, float), nan=np.nan), lo)


def plot_accuracy(rows: Sequence[Mapping], info: Mapping, path: str | Path, title: str = "") -> Path:
    """Error of F_c, E_c, Z* against wall time (log-log): defaults marked, Pareto front drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cands = [r for r in rows if r["kind"] != "reference" and math.isfinite(r["wall_s"])]
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.2), layout="constrained")
    lo = 1e-5
    for ax, q, name in zip(axes, ("F_c", "E_c", "Z_star"), ("F_c", "E_c / 2γd", "Z*")):
        x = np.array([r["wall_s"] for r in cands])
        y = _floor([r[f"err_{q}"] for r in cands], lo)
        kinds = [r["kind"] for r in cands]
        for kind, style in (("variant", dict(marker="o", color="C0", s=28)),
                            ("noise", dict(marker="^", color="0.5", s=28)),
                            ("default", dict(marker="*", color="C3", s=220, zorder=5))):
            sel = [i for i, k in enumerate(kinds) if k == kind]
            if sel:
                ax.scatter(x[sel], y[sel], label={"variant": "one setting changed", "noise": "default, shuffled order",
                                                  "default": "the config's defaults"}[kind], **style)
        for xi, yi, r in zip(x, y, cands):
            if np.isfinite(yi):
                ax.annotate(r["variant"], (xi, yi), fontsize=6.5, xytext=(3, 3), textcoords="offset points")
        mask = pareto_front(x, y)
        if mask.any():
            order = np.argsort(x[mask])
            px, py = x[mask][order], y[mask][order]
            ax.step(px, py, where="post", color="C2", lw=1.5, label="Pareto front")
        nf = info.get("noise_floor", math.nan)
        if q == "F_c" and math.isfinite(nf) and nf > 0:
            ax.axhline(nf, color="0.5", ls=":", lw=1, label="ordering noise floor")
        ax.set_xscale("log")
        ax.set_yscale("log")
        from matplotlib.ticker import NullFormatter

        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"|error of {name}| vs the reference run")
        ax.grid(True, which="both", alpha=0.25)
        ax.set_title(name)
        ax.legend(fontsize=7, loc="lower left")
    ref_text = info.get("reference", "reference")
    fig.suptitle((title + "\n" if title else "") + f"errors against {ref_text} "
                 f"(F_c,ref = {info.get('F_c_ref', math.nan):.5g} N/m, F_LA = {info.get('F_LA', math.nan):.5g} N/m); "
                 f"errors below {lo:g} drawn at {lo:g}", fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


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
    # (d) Jacobi against Gauss-Seidel
    "omega": [1.0, 0.8, 0.6, 0.4, 0.2],
}
PARTS = {"a": "time step x loading rate (inertia)", "b": "tolerance x sweep cap (early stop)",
         "c": "bond ductility: spread over orderings and seeds", "d": "Jacobi vs Gauss-Seidel, relaxation"}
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
    "d": f"|F_c / F_c(Gauss-Seidel, omega = 1) - 1| < {TRUST_DF:.0%}, at most {TRUST_NONCONV:.0%} of the steps "
         "at the sweep cap, no divergence",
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
                c = base.with_overrides({"solver.tol": tol, "solver.max_sweeps": int(ms),
                                         "solver.min_sweeps": min(base.solver.min_sweeps, int(ms))})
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
        for jac in (False, True):
            for om in g["omega"]:
                c = base.with_overrides({"solver.jacobi": jac, "solver.omega": om})
                name = "Jacobi" if jac else "Gauss-Seidel"
                jobs.append(({"part": "d", "variant": f"{name} omega={om:g}"}, c, sample))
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
    gs = [r for r in d if not r["solver.jacobi"] and r["solver.omega"] == 1.0 and math.isfinite(r["F_c"])]
    if gs:
        ref = gs[0]
        for r in d:
            r["reference"] = ref["variant"]
            r["dF_c"] = math.nan if r.get("diverged") else _rel(r["F_c"], ref["F_c"])
            r["trusted"] = _trusted(math.isfinite(r["dF_c"]) and abs(r["dF_c"]) < TRUST_DF, r, nonconv=True)
    for r in rows:
        r.setdefault("dF_c", math.nan)
        r.setdefault("trusted", False)


def read_rows(path: str | Path) -> list[dict]:
    """The rows of a CSV written by :func:`write_csv`, numbers and true/false converted back."""
    out = []
    with Path(path).open(newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            row = {}
            for k, v in r.items():
                if v in ("true", "false"):
                    row[k] = v == "true"
                elif v == "":
                    row[k] = math.nan if k not in ("flags", "error", "warnings", "group", "reference") else ""
                else:
                    try:
                        row[k] = int(v) if v.lstrip("-").isdigit() else float(v)
                    except ValueError:
                        row[k] = v
            out.append(row)
    return out


def stability_boundaries(rows: Sequence[Mapping]) -> list[dict]:
    """Where each part stops being trustworthy: one row per part (criterion, trusted, untrusted, boundary)."""
    out = []

    def names(sel):
        return "; ".join(r["variant"] for r in sel) or "-"

    for part in ("a", "b", "c", "d"):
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
                f"{r['variant']}: " + ("DIVERGED" if r.get("diverged") else f"dF_c={100 * r['dF_c']:+.1f}%") + f" nonconv={100 * r['nonconverged_fraction']:.0f}% "
                f"sweeps/step={r['sweeps_per_step']:.0f}" + (f" {r['error']}" if r.get("error") else "")
                for r in rs)
        rec["trusted"] = names(good)
        rec["untrusted"] = names(bad)
        out.append(rec)
    return out


def stability_study(base=None, grid: Mapping[str, list] | None = None, parts: str = "abcd", n_jobs: int = 2,
                    progress=True) -> tuple[list[dict], list[dict]]:
    """Run the stability map; (rows, boundaries). base: a CaseConfig (default: STABILITY_BASE)."""
    from rockcd.core.config import CaseConfig
    from rockcd.core.run import load_or_generate_sample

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
        raise ValueError(f"parts must be letters of 'abcd', got {parts!r}")
    sample = load_or_generate_sample(base)
    jobs = _stability_jobs(base, sample, g, parts)
    _log(progress, f"bench stability: parts {parts}, {len(jobs)} runs, {sample.n_cells}-cell sample, "
                   f"{n_jobs} process(es)")
    rows = run_variants(jobs, n_jobs=n_jobs, progress=progress, label="stability")
    _finish_stability(rows, g)
    return rows, stability_boundaries(rows)


def plot_stability(rows: Sequence[Mapping], path: str | Path) -> Path:
    """Four panels, one per part; untrusted cells hatched / marked x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parts = [p for p in "abcd" if any(r["part"] == p for r in rows)]
    ncol = 2 if len(parts) > 1 else 1
    nrow = max(1, math.ceil(len(parts) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(7.0 * ncol, 5.6 * nrow), layout="constrained", squeeze=False)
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
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("δ_c [m]")
            ax.set_ylabel("spread of F_c [% of mean]")
            ax.grid(True, which="both", alpha=0.25)
            ax.legend(fontsize=7)
            ax.set_title(f"(c) {PARTS['c']}", fontsize=9)
        else:
            labels = [r["variant"].replace("Gauss-Seidel", "GS").replace(" omega=", "\nω=") for r in rs]
            x = np.arange(len(rs))
            df = [100 * r["dF_c"] if math.isfinite(r["dF_c"]) else 0.0 for r in rs]
            colors = ["C0" if r["trusted"] else "C3" for r in rs]
            ax.bar(x, df, color=colors)
            ax.axhline(0, color="0.3", lw=0.6)
            ax.set_xticks(x, labels, fontsize=7)
            ax.set_ylabel("ΔF_c vs Gauss-Seidel ω=1 [%] (red: untrusted)")
            lo_y = min(min(df), -5.0)
            ax.set_ylim(1.15 * lo_y, max(5.0, max(df) * 1.2))
            for k, r in enumerate(rs):
                txt = "DIVERGED" if r.get("diverged") else f"{100 * r['nonconverged_fraction']:.0f}% at cap"
                ax.text(k, 0.55 * lo_y if r.get("diverged") else min(df[k], 0) - 0.03 * abs(lo_y), txt,
                        rotation=90, ha="center", va="top" if not r.get("diverged") else "center", fontsize=7)
            ax2 = ax.twinx()
            ax2.plot(x, [r["sweeps_per_step"] for r in rs], "k.-", label="sweeps / step (right)")
            ax2.set_yscale("log")
            ax2.set_ylabel("mean sweeps per step")
            ax2.legend(fontsize=7, loc="lower right")
            ax.set_title(f"(d) {PARTS['d']}", fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------
# 3. Contact updates per second (benchmarks/bench_solver.py calls these)
# ---------------------------------------------------------------------------
def grid_scene(n: int, size: float = 0.01):
    """An n x n block of bonded square cells between two platens (4 n^2 bond points, ~6.8 n^2 contact points)."""
    from rockcd.core.scene import SceneBuilder

    b = SceneBuilder()
    ids = np.zeros((n, n), int)
    for i in range(n):
        for j in range(n):
            ids[i, j] = b.add_box(((j + 0.5) * size, (i + 0.5) * size), size, size)
    for i in range(n):
        for j in range(n):
            x0, y0 = j * size, i * size
            if j + 1 < n:
                b.add_bond(ids[i, j], ids[i, j + 1], (x0 + size, y0), (x0 + size, y0 + size))
            if i + 1 < n:
                b.add_bond(ids[i, j], ids[i + 1, j], (x0, y0 + size), (x0 + size, y0 + size))
    w = n * size
    b.add_box((w / 2, -0.05 * w), 1.6 * w, 0.1 * w, kind="fixed")
    b.add_box((w / 2, 1.05 * w), 1.6 * w, 0.1 * w, kind="driven", mass=1.0)
    return b.arrays()


def machine() -> str:
    """host | CPU model | cores."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()} | {cpu} | {os.cpu_count()} cores"


def measure_rate(n: int, steps: int, sweeps: int, repeats: int) -> tuple[int, float, float, float]:
    """(contact points, median, min, max updates/s) of an n x n grid scene, every step max_sweeps sweeps.

    One update = one exact local solve of one contact point. The scene is
    under a constant compressive load (no failure) and tol is unreachable,
    so every step sweeps exactly ``sweeps`` times over the same contacts.
    """
    from rockcd.solver_ext import DRIVE_FORCE, World, make_settings

    arrays = grid_scene(n)
    rates = []
    points = 0
    for _ in range(repeats):
        s = make_settings(h=1e-3, drive_mode=DRIVE_FORCE, drive_rate=1e6, tol=1e-300, max_sweeps=sweeps,
                          alert=1e-4, record_every=1000)
        with World(s, arrays) as w:
            w.advance(2)  # contacts detected, impulses warm
            t0 = time.perf_counter()
            _, st = w.advance(steps)
            dt = time.perf_counter() - t0
        updates = float((st["sweeps"].astype(np.int64) * st["n_contacts"]).sum())
        points = int(st["n_contacts"][0])
        rates.append(updates / dt)
    return points, statistics.median(rates), min(rates), max(rates)


POINTS_PER_CELL = 6.8   # contact points per cell of the grid scene (large n): 4 bond points + corner contacts


def grid_size_for(points: float) -> int:
    """The n of the n x n grid scene with about ``points`` contact points."""
    return max(2, int(round(math.sqrt(points / POINTS_PER_CELL))))


def solver_rates(points: Sequence[float] = (1e3, 3e3, 1e4, 3e4, 1e5), repeats: int = 3, sweeps: int = 50,
                 updates_per_repeat: float = 2e7, progress=True) -> tuple[list[dict], dict]:
    """Updates per second against contact points, in this process (one core); (rows, scaling).

    scaling: the log-log slope of updates/s against points (0 = linear cost
    per sweep) and the ratio of the rate at the most points to the fewest.
    """
    m = machine()
    rows = []
    for p in points:
        n = grid_size_for(p)
        steps = max(2, int(updates_per_repeat / (POINTS_PER_CELL * n * n * sweeps)))
        pts, med, lo, hi = measure_rate(n, steps, sweeps, repeats)
        rows.append({"machine": m, "date": time.strftime("%Y-%m-%d"), "cells": n * n, "contact_points": pts,
                     "updates_per_s_median": med, "min": lo, "max": hi, "repeats": repeats,
                     "sweeps_per_step": sweeps, "steps": steps,
                     "ns_per_update": 1e9 / med if med > 0 else math.nan})
        _log(progress, f"{n * n:7d} cells {pts:7d} points  {med / 1e6:7.1f} M updates/s "
                       f"(min {lo / 1e6:.1f}, max {hi / 1e6:.1f})")
    scaling = {"machine": m, "slope": math.nan, "ratio": math.nan}
    if len(rows) >= 2:
        x = np.log([r["contact_points"] for r in rows])
        y = np.log([r["updates_per_s_median"] for r in rows])
        scaling["slope"] = float(np.polyfit(x, y, 1)[0]) if np.ptp(x) > 0 else math.nan
        scaling["ratio"] = rows[-1]["updates_per_s_median"] / rows[0]["updates_per_s_median"]
    return rows, scaling


# ---------------------------------------------------------------------------
# 4. A-priori reliability flags for `rockcd run` (thresholds from the stability map)
# ---------------------------------------------------------------------------
THRESHOLDS = {
    "max_tol": 1e-4,                 # loose_tolerance: solver.tol above this
    "min_max_sweeps": 1000,          # few_sweeps: solver.max_sweeps below this
    "max_velocity": 0.05,            # fast_loading: platen speed above this [m/s] (velocity mode)
    "max_h": 5e-3,                   # coarse_step: time step above this [s]...
    "max_travel_per_step": 0.02,     # ...or platen travel per step h * velocity above this share of delta_c
    "min_omega": 0.7,                # under_relaxed: solver.omega below this
}
RELIABILITY_TEXT = {
    "loose_tolerance": "solver.tol above {max_tol:g}: the unconverged NSGS iterate acts as a compliance and the "
                       "sample fails early (F_c -9 % at 3e-4, -16 % at 1e-3; stability map part b)",
    "few_sweeps": "solver.max_sweeps below {min_max_sweeps:g}: steps stop at the cap, the rigid cells turn "
                  "'elastic' and the sample weaker (-10 % at 300, -17 % at 100 sweeps; map part b)",
    "force_ramp_inertia": "loading.mode force: once the first mechanism forms the platen accelerates and the "
                          "peak reaction carries inertia (kinetic energy 6-13 % of the work, F_c +5 to +33 %; "
                          "map part a)",
    "fast_loading": "platen speed above {max_velocity:g} m/s: the reaction carries inertia and rate effects "
                    "(F_c +7 to +49 % at 0.08-0.16 m/s; map part a)",
    "coarse_step": "solver.h above {max_h:g} s or platen travel per step above {max_travel_per_step:g} delta_c: "
                   "too few steps per bond failure (F_c -4 to -12 % at h = 8-16 ms; +10 % and a 42 % spread over "
                   "contact orderings for a brittle delta_c at the default h; map parts a, c)",
    "jacobi_unstable": "solver.jacobi: Jacobi sweeps diverge (omega >= 0.6), stall at the sweep cap (0.4) or "
                       "converge to a much weaker sample (0.2: F_c -21 %); map part d",
    "under_relaxed": "solver.omega below {min_omega:g}: smaller updates per sweep meet the tolerance earlier, "
                     "the sample comes out weaker (Gauss-Seidel: -6 % at 0.6, -11 % at 0.2; map part d)",
}


def reliability_flags(cfg) -> list[str]:
    """The flags a case's *settings* earn by lying in a region the stability map found unreliable.

    Depends on the config only (no run needed): call it before or after
    ``run_case`` and add the result to ``summary['flags']``. Flags, in this
    order, each raised when (thresholds in :data:`THRESHOLDS`, one-line texts
    by :func:`reliability_text`, evidence in docs/accuracy.md):

    - ``loose_tolerance``: solver.tol > max_tol (1e-4);
    - ``few_sweeps``: solver.max_sweeps < min_max_sweeps (1000);
    - ``force_ramp_inertia``: loading.mode == 'force';
    - ``fast_loading``: velocity mode and loading.velocity > max_velocity (0.05 m/s);
    - ``coarse_step``: solver.h > max_h (5 ms), or velocity mode and
      h * loading.velocity / delta_c > max_travel_per_step (0.02), delta_c being
      material.delta_c or 2 gamma / C_n;
    - ``jacobi_unstable``: solver.jacobi (any omega);
    - ``under_relaxed``: solver.omega < min_omega (0.7).

    An empty list means every setting lies inside the region the map trusts
    (the defaults do, at the edge). Returns [] for method 'limit' (no time
    stepping, no solver).
    """
    if getattr(cfg, "method", "cd") == "limit":
        return []
    T = THRESHOLDS
    S, L = cfg.solver, cfg.loading
    velocity = L.mode == "velocity"
    flags = []
    if S.tol > T["max_tol"]:
        flags.append("loose_tolerance")
    if S.max_sweeps < T["min_max_sweeps"]:
        flags.append("few_sweeps")
    if not velocity:
        flags.append("force_ramp_inertia")
    if velocity and L.velocity > T["max_velocity"]:
        flags.append("fast_loading")
    if S.h > T["max_h"] or (velocity and S.h * L.velocity / cfg.delta_c > T["max_travel_per_step"]):
        flags.append("coarse_step")
    if S.jacobi:
        flags.append("jacobi_unstable")
    if S.omega < T["min_omega"]:
        flags.append("under_relaxed")
    return flags


def reliability_text(flag: str) -> str:
    """The one-line explanation of a reliability flag."""
    return RELIABILITY_TEXT[flag].format(**THRESHOLDS)
