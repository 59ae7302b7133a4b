"""Speed against accuracy (docs/accuracy.md): one case over a grid of the settings that trade
cost for accuracy, each run measured against a most-refined reference run and the
limit-analysis load F_LA; the Pareto front of error against wall time, and its figure."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from rockcd.core.bench.variants import RATE, _rel, _resolve_key, _resolve_value, label_log_axis, run_variants
from rockcd.core.figures import new_figure, save_figure
from rockcd.core.limit import limit_load_for
from rockcd.core.progress import say
from rockcd.core.sample import load_or_generate_sample

# ---------------------------------------------------------------------------
# The accuracy grid: values are absolute, or "*k" = k times the case's value
# ---------------------------------------------------------------------------
DEFAULT_ACCURACY_GRID: dict[str, list] = {
    "solver.h": ["*2", "*0.5"],
    RATE: ["*2", "*0.5"],
    "solver.tol": ["*10", "*3", "*0.1"],
    "solver.max_sweeps": [100, 300, 1000],
}
# the most refined run every variant is measured against
DEFAULT_REFERENCE: dict[str, Any] = {"solver.h": "*0.25", RATE: "*0.5", "solver.tol": "*0.1",
                                     "solver.max_sweeps": "*5"}
NOISE_ORDERINGS = 2   # default + this many shuffled orderings give the noise floor (non-uniqueness)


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

    if sample is None:
        sample = load_or_generate_sample(cfg)
    variants = accuracy_variants(cfg, grid, reference, noise_orderings)
    say(progress, f"bench accuracy: {len(variants)} runs of one {sample.n_cells}-cell case on {n_jobs} process(es)")
    info: dict[str, Any] = {"n_cells": sample.n_cells, "F_LA": math.nan, "limit_error": ""}
    if limit:
        try:
            lr = limit_load_for(sample, cfg)
            info["F_LA"] = lr.F_LA
            say(progress, f"limit analysis: F_LA = {lr.F_LA:.5g} N/m ({lr.time_s:.2f} s)")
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
    cands = [r for r in rows if r["kind"] != "reference" and math.isfinite(r["wall_s"])]
    fig = new_figure((15, 5.2))
    axes = fig.subplots(1, 3)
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
        for axis in (ax.xaxis, ax.yaxis):
            label_log_axis(axis)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"|error of {name}| vs the reference run")
        ax.grid(True, which="both", alpha=0.25)
        ax.set_title(name)
        ax.legend(fontsize=7, loc="lower left")
    ref_text = info.get("reference", "reference")
    fig.suptitle((title + "\n" if title else "") + f"errors against {ref_text} "
                 f"(F_c,ref = {info.get('F_c_ref', math.nan):.5g} N/m, F_LA = {info.get('F_LA', math.nan):.5g} N/m); "
                 f"errors below {lo:g} drawn at {lo:g}", fontsize=9)
    return save_figure(fig, path, dpi=130)


