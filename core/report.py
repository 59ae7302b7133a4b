"""The report of a sweep: tables, the paper's figures, and a verdict on each finding.

``make_report(results_dir)`` reads the case files of a sweep's results
directory (docs/sweeps.md) and writes ``results_dir/report/``:

- tables (CSV): ``strength.csv``, ``energy.csv``, ``coordination.csv``,
  ``runs.csv`` (one row per case), ``strength_mean.csv`` (per eta, theta:
  mean and std over replicates) and ``cracks.csv`` (the crack measures the
  failure-mode rule uses);
- figures (PNG and PDF): ``samples``, ``strength``, ``failure_patterns``,
  ``energy_evolution``, ``energy_totals``, ``coordination``;
- ``findings.json`` and ``index.html``: everything above in one
  self-contained page (images embedded), with the section "Findings of the
  paper (MODEL.md §6)" that judges each finding from these data.

Each finding is decided by one small function ``finding1(df)`` ..
``finding8(df)`` on the per-case table, with its thresholds as module
constants, stated in the HTML next to the verdict.  A case file that is
missing or corrupt is reported and left out.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd

__all__ = [
    "Finding",
    "Results",
    "load_results",
    "make_report",
    "FINDINGS",
    "FINDING_TEXT",
    "SUPPORTED",
    "NOT_SUPPORTED",
    "NOT_ENOUGH",
    "crack_measures",
] + [f"finding{i}" for i in range(1, 9)]

SUPPORTED, NOT_SUPPORTED, NOT_ENOUGH = "supported", "not supported", "not enough data"

FINDING_TEXT = {
    1: "η = 1: σ_c stays near C_n for every θ.",
    2: "η > 1 and θ in [0°, 70°]: σ_c below C_n, similar for all η.",
    3: "θ ≥ 75°: σ_c rises fast, and higher for larger η.",
    4: "The minimum strength of anisotropic samples lies at diagonal-like θ (around 30°).",
    5: "Failure modes (η = 2): θ = 0° mostly vertical cracks between the platens; θ = 30°, 60° diagonal, "
       "shear-dominated paths; θ = 90° complex, with damage near the platens plus vertical cracks.",
    6: "E_c/(2γd) is about the same for every η; more energy goes to shear than to traction; E_t/E_n stays "
       "about the same for all η, θ; both grow slightly with θ.",
    7: "Energy is consumed progressively up to failure: no burst at t_c.",
    8: "Z_0 ≈ 6 for η = 1 (hexagon-like CVT); Z* falls as θ and η grow.",
}

# ---------------------------------------------------------------------------
# Thresholds of the rules (stated in the HTML)
# ---------------------------------------------------------------------------
F1_TOL = 0.20            # eta = 1: max |sigma_c/C_n - 1| over theta allowed
F2_THETA_MAX = 70.0      # "theta in [0, 70]"
F2_BELOW_SHARE = 0.9     # share of (eta > 1, theta <= 70) points with sigma_c/C_n < 1
F2_CV = 0.15             # CV across eta > 1 of the mean sigma_c/C_n over theta <= 70 ("similar")
F3_THETA_MIN = 75.0      # "theta >= 75"
F3_RISE = 1.25           # mean sigma_c(theta >= 75) / mean sigma_c(theta <= 70), every eta > 1
F3_RANK = 0.8            # rank correlation of eta with mean sigma_c(theta >= 75) ("higher for larger eta")
F4_BAND = (15.0, 60.0)   # "diagonal-like" theta
F4_SHARE = 2.0 / 3.0     # share of eta > 1 whose argmin theta lies in the band
F5_TOL = 2.5             # a case counts for theta = 0/30/60/90 when within this many degrees
F5_VERTICAL_ANGLE = 20.0  # theta = 0: principal axis of the broken points within this of the vertical
F5_CENTRAL = 0.5         # theta = 0: share of broken length within 0.15 d of the vertical diameter
F5_DIAG = (20.0, 70.0)   # theta = 30, 60: principal axis angle from the vertical
F5_SHEAR = 0.5           # theta = 30, 60: share of broken points broken in shear
F5_PLATEN = 0.25         # theta = 90: share of broken length within 0.15 d of the platens
F5_CENTRAL_90 = 0.3      # theta = 90: share of broken length near the vertical diameter
CENTRAL_BAND = 0.15      # |x - x_c| < this * d: near the vertical diameter
PLATEN_BAND = 0.15       # |y - y_c| > (0.5 - this) * d: near a platen
F6_CV = 0.15             # CV across eta of the mean E_c/(2 gamma d)
F6_SHEAR_SHARE = 0.8     # share of cases with E_t > E_n
F6_RATIO_CV = 0.3        # CV of E_t/E_n over all (eta, theta)
F7_MIN_BEFORE = 0.5      # median share of E_c consumed before t_c
F8_Z0 = 6.0
F8_Z0_TOL = 0.5          # |Z_0(eta = 1) - 6| allowed

SAMPLE_ETAS = (1, 2, 3, 4, 5, 6)
PATTERN_WANTS = [(2.0, 0.0), (2.0, 30.0), (2.0, 60.0), (2.0, 90.0)]
ENERGY_WANTS = [(1.0, 0.0), (3.0, 0.0), (6.0, 0.0)]
FIGURES = ("samples", "strength", "failure_patterns", "energy_evolution", "energy_totals", "coordination")
TABLES = ("strength", "energy", "coordination", "runs")


# ---------------------------------------------------------------------------
# Findings: one small rule each
# ---------------------------------------------------------------------------
@dataclass
class Finding:
    number: int
    verdict: str            # supported | not supported | not enough data
    value: str              # the number(s) that decide, in words
    rule: str               # the rule and its threshold
    parts: list = field(default_factory=list)  # (label, passed: bool | None, text)

    @property
    def claim(self) -> str:
        return FINDING_TEXT[self.number]

    def to_dict(self) -> dict:
        return {"number": self.number, "claim": self.claim, "verdict": self.verdict, "value": self.value,
                "rule": self.rule, "parts": [{"check": a, "passed": b, "value": c} for a, b, c in self.parts]}


def _combine(parts: list) -> str:
    """supported if every part passed, not supported if one failed, else not enough data."""
    if any(p[1] is False for p in parts):
        return NOT_SUPPORTED
    if parts and all(p[1] is True for p in parts):
        return SUPPORTED
    return NOT_ENOUGH


def _finding(number: int, parts: list, rule: str) -> Finding:
    value = "; ".join(f"{label}: {text}" for label, _, text in parts) if parts else "no cases"
    return Finding(number, _combine(parts), value, rule, parts)


def _is(a, b) -> np.ndarray:
    return np.isclose(np.asarray(a, float), b)


def _means(df: pd.DataFrame, col: str) -> pd.DataFrame:
    """Mean of col per (eta, theta), NaN rows dropped."""
    d = df[["eta", "theta", col]].dropna()
    if d.empty:
        return pd.DataFrame(columns=["eta", "theta", col])
    return d.groupby(["eta", "theta"], as_index=False)[col].mean()


def _rank_corr(x, y) -> float:
    """Spearman rank correlation (NaN when either side is constant or has < 2 points)."""
    from scipy.stats import rankdata

    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2:
        return math.nan
    rx, ry = rankdata(x), rankdata(y)
    if np.std(rx) == 0 or np.std(ry) == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def _slope(x, y) -> float:
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return math.nan
    return float(np.polyfit(x, y, 1)[0])


def _cv(v) -> float:
    v = np.asarray(v, float)
    if len(v) < 2 or np.mean(v) == 0:
        return math.nan
    return float(np.std(v) / abs(np.mean(v)))


def _g(x: float) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def _deg(x: float) -> str:
    return f"{x:g}°"


def finding1(df: pd.DataFrame) -> Finding:
    rule = f"max over θ of |mean σ_c/C_n − 1| for η = 1 must be ≤ {F1_TOL:g} (needs ≥ 2 values of θ)"
    m = _means(df[_is(df["eta"], 1.0)], "sigma_c_over_Cn")
    if m["theta"].nunique() < 2:
        return _finding(1, [("η = 1", None, f"{m['theta'].nunique()} value(s) of θ")], rule)
    dev = (m["sigma_c_over_Cn"] - 1.0).abs()
    k = int(dev.to_numpy().argmax())
    worst = float(dev.iloc[k])
    text = f"max |σ_c/C_n − 1| = {worst:.3f} at θ = {_deg(m['theta'].iloc[k])} over {len(m)} θ"
    return _finding(1, [("η = 1", worst <= F1_TOL, text)], rule)


def finding2(df: pd.DataFrame) -> Finding:
    rule = (f"for η > 1, θ ≤ {F2_THETA_MAX:g}°: share of (η, θ) points with mean σ_c/C_n < 1 must be ≥ "
            f"{F2_BELOW_SHARE:g}, and the CV across η of the mean σ_c/C_n over those θ must be ≤ {F2_CV:g} "
            "(needs ≥ 2 values of η > 1)")
    sub = df[(df["eta"] > 1.0 + 1e-9) & (df["theta"] <= F2_THETA_MAX + 1e-9)]
    m = _means(sub, "sigma_c_over_Cn")
    if m.empty:
        return _finding(2, [("below C_n", None, "no case with η > 1 and θ ≤ 70°")], rule)
    share = float((m["sigma_c_over_Cn"] < 1.0).mean())
    parts = [("below C_n", share >= F2_BELOW_SHARE,
              f"{share:.0%} of {len(m)} points below 1 (max {m['sigma_c_over_Cn'].max():.3f})")]
    per_eta = m.groupby("eta")["sigma_c_over_Cn"].mean()
    if len(per_eta) < 2:
        parts.append(("similar for all η", None, f"only η = {per_eta.index[0]:g}"))
    else:
        cv = _cv(per_eta.to_numpy())
        detail = ", ".join(f"η={e:g}: {v:.3f}" for e, v in per_eta.items())
        parts.append(("similar for all η", cv <= F2_CV, f"CV = {cv:.3f} ({detail})"))
    return _finding(2, parts, rule)


def finding3(df: pd.DataFrame) -> Finding:
    rule = (f"per η: rise = mean σ_c(θ ≥ {F3_THETA_MIN:g}°) / mean σ_c(θ ≤ {F2_THETA_MAX:g}°) must be ≥ {F3_RISE:g} "
            f"for every η > 1, and the rank correlation of η with mean σ_c(θ ≥ {F3_THETA_MIN:g}°) must be ≥ "
            f"{F3_RANK:g} (needs ≥ 2 values of η)")
    m = _means(df, "sigma_c_over_Cn")
    hi = m[m["theta"] >= F3_THETA_MIN - 1e-9].groupby("eta")["sigma_c_over_Cn"].mean()
    lo = m[m["theta"] <= F2_THETA_MAX + 1e-9].groupby("eta")["sigma_c_over_Cn"].mean()
    both = [e for e in hi.index if e in lo.index]
    aniso = [e for e in both if e > 1.0 + 1e-9]
    parts = []
    if not aniso:
        parts.append(("rises fast", None, "no η > 1 with cases on both sides of 70–75°"))
    else:
        rises = {e: float(hi[e] / lo[e]) for e in aniso}
        parts.append(("rises fast", all(r >= F3_RISE for r in rises.values()),
                      "rise " + ", ".join(f"η={e:g}: ×{r:.2f}" for e, r in rises.items())))
    if len(hi) < 2:
        parts.append(("higher for larger η", None, f"{len(hi)} value(s) of η with θ ≥ 75°"))
    else:
        rho = _rank_corr(hi.index, hi.to_numpy())
        detail = ", ".join(f"η={e:g}: {v:.3f}" for e, v in hi.items())
        parts.append(("higher for larger η", (not math.isnan(rho)) and rho >= F3_RANK,
                      f"rank corr. = {_g(rho)} (mean σ_c/C_n at θ ≥ 75°: {detail})"))
    return _finding(3, parts, rule)


def finding4(df: pd.DataFrame) -> Finding:
    lo, hi = F4_BAND
    rule = (f"per η > 1, the θ of the lowest mean σ_c/C_n must lie in [{lo:g}°, {hi:g}°] for at least "
            f"{F4_SHARE:.0%} of the η > 1 (each needs ≥ 3 values of θ, one of them inside the band)")
    m = _means(df[df["eta"] > 1.0 + 1e-9], "sigma_c_over_Cn")
    argmins, skipped = {}, []
    for e, g in m.groupby("eta"):
        inside = ((g["theta"] >= lo) & (g["theta"] <= hi)).any()
        if g["theta"].nunique() < 3 or not inside:
            skipped.append(e)
            continue
        argmins[e] = float(g["theta"].iloc[int(g["sigma_c_over_Cn"].to_numpy().argmin())])
    if not argmins:
        why = "no η > 1" if m.empty else f"η = {', '.join(f'{e:g}' for e in skipped)}: too few θ"
        return _finding(4, [("argmin θ", None, why)], rule)
    share = float(np.mean([lo <= t <= hi for t in argmins.values()]))
    text = f"{share:.0%} in the band (argmin θ: " + ", ".join(f"η={e:g}: {_deg(t)}" for e, t in argmins.items()) + ")"
    return _finding(4, [("argmin θ", share >= F4_SHARE, text)], rule)


def finding5(df: pd.DataFrame) -> Finding:
    rule = (f"crack measures of the η = 2 cases (broken bond points at the end of the run), mean over replicates: "
            f"θ = 0°: principal axis of the broken points within {F5_VERTICAL_ANGLE:g}° of the vertical and ≥ "
            f"{F5_CENTRAL:.0%} of the broken length within {CENTRAL_BAND:g} d of the vertical diameter; "
            f"θ = 30°, 60°: principal axis {F5_DIAG[0]:g}–{F5_DIAG[1]:g}° from the vertical and ≥ {F5_SHEAR:.0%} of "
            f"the broken points broken in shear; θ = 90°: ≥ {F5_PLATEN:.0%} of the broken length within "
            f"{PLATEN_BAND:g} d of the platens and ≥ {F5_CENTRAL_90:.0%} near the vertical diameter "
            f"(θ within {F5_TOL:g}°; indicative only: the failure-pattern figure is the evidence)")
    need = ["crack_angle", "central_share", "platen_share", "shear_share"]
    d = df[_is(df["eta"], 2.0)]
    parts = []
    for target in (0.0, 30.0, 60.0, 90.0):
        rows = d[(d["theta"] - target).abs() <= F5_TOL]
        label = f"θ = {_deg(target)}"
        if rows.empty or any(c not in rows for c in need) or rows[need].isna().all(axis=None):
            parts.append((label, None, "no η = 2 case"))
            continue
        a, c, p, s = (float(rows[k].mean()) for k in need)
        if target == 0.0:
            ok = a <= F5_VERTICAL_ANGLE and c >= F5_CENTRAL
            text = f"axis {a:.0f}° from vertical, {c:.0%} central"
        elif target == 90.0:
            ok = p >= F5_PLATEN and c >= F5_CENTRAL_90
            text = f"{p:.0%} near the platens, {c:.0%} central"
        else:
            ok = F5_DIAG[0] <= a <= F5_DIAG[1] and s >= F5_SHEAR
            text = f"axis {a:.0f}° from vertical, {s:.0%} shear"
        parts.append((label, bool(ok), text))
    return _finding(5, parts, rule)


def finding6(df: pd.DataFrame) -> Finding:
    rule = (f"CV across η of the mean E_c/(2γd) ≤ {F6_CV:g}; share of cases with E_t > E_n ≥ {F6_SHEAR_SHARE:g}; "
            f"CV of E_t/E_n over all (η, θ) ≤ {F6_RATIO_CV:g}; mean over η of the rank correlation of θ with E_n "
            "and with E_t > 0 (needs ≥ 2 values of η and of θ)")
    parts = []
    ec = _means(df, "Ec_over_2gamma_d").groupby("eta")["Ec_over_2gamma_d"].mean()
    if len(ec) < 2:
        parts.append(("E_c same for all η", None, f"{len(ec)} value(s) of η"))
    else:
        cv = _cv(ec.to_numpy())
        parts.append(("E_c same for all η", cv <= F6_CV,
                      f"CV = {cv:.3f} (" + ", ".join(f"η={e:g}: {v:.2f}" for e, v in ec.items()) + ")"))
    d = df[["eta", "theta", "E_n", "E_t"]].dropna()
    if d.empty:
        parts.append(("E_t > E_n", None, "no cases"))
    else:
        share = float((d["E_t"] > d["E_n"]).mean())
        parts.append(("E_t > E_n", share >= F6_SHEAR_SHARE, f"in {share:.0%} of {len(d)} cases"))
    d = d[d["E_n"] > 0].assign(ratio=lambda x: x["E_t"] / x["E_n"])
    r = _means(d, "ratio")
    if len(r) < 2:
        parts.append(("E_t/E_n constant", None, f"{len(r)} (η, θ) point(s) with E_n > 0"))
    else:
        cv = _cv(r["ratio"].to_numpy())
        parts.append(("E_t/E_n constant", cv <= F6_RATIO_CV,
                      f"CV = {cv:.3f} (range {r['ratio'].min():.2f}–{r['ratio'].max():.2f})"))
    for col in ("E_n", "E_t"):
        m = _means(df, col)
        rhos = [_rank_corr(g["theta"], g[col]) for _, g in m.groupby("eta") if g["theta"].nunique() >= 2]
        rhos = [x for x in rhos if not math.isnan(x)]
        if not rhos:
            parts.append((f"{col} grows with θ", None, "fewer than 2 values of θ"))
        else:
            rho = float(np.mean(rhos))
            parts.append((f"{col} grows with θ", rho > 0, f"mean rank corr. with θ = {rho:.2f}"))
    return _finding(6, parts, rule)


def _energy_shares(df: pd.DataFrame) -> pd.DataFrame:
    """df + E_t_over_E_n and share_before_tc (E at F_c / E at the end of the run; E_n_end, E_t_end when the
    case files have them, else E_n, E_t)."""
    d = df.copy()
    if d.empty:
        return d.assign(E_t_over_E_n=pd.Series(dtype=float), share_before_tc=pd.Series(dtype=float))
    nan = pd.Series(np.nan, index=d.index)
    e_n, e_t = d.get("E_n", nan).astype(float), d.get("E_t", nan).astype(float)
    end_n = d["E_n_end"].astype(float).fillna(e_n) if "E_n_end" in d else e_n
    end_t = d["E_t_end"].astype(float).fillna(e_t) if "E_t_end" in d else e_t
    tot = end_n + end_t
    at_c = d.get("E_n_at_Fc", nan).astype(float) + d.get("E_t_at_Fc", nan).astype(float)
    d["E_t_over_E_n"] = (e_t / e_n.where(e_n > 0)).astype(float)
    d["share_before_tc"] = (at_c / tot.where(tot > 0)).astype(float)
    return d


def finding7(df: pd.DataFrame) -> Finding:
    rule = (f"share of the energy consumed before t_c, (E_n + E_t at F_c) / (E_n + E_t at the end of the run), "
            f"median over the cases, must be ≥ {F7_MIN_BEFORE:g}; a share near 0 means the bonds break in a burst "
            "at/after t_c")
    d = _energy_shares(df).dropna(subset=["share_before_tc"])
    if d.empty:
        return _finding(7, [("consumed before t_c", None, "no case with broken bonds")], rule)
    share = d["share_before_tc"]
    med = float(share.median())
    text = f"median {med:.0%} (range {share.min():.0%}–{share.max():.0%}, {len(share)} cases)"
    return _finding(7, [("consumed before t_c", med >= F7_MIN_BEFORE, text)], rule)


def finding8(df: pd.DataFrame) -> Finding:
    rule = (f"|mean Z_0(η = 1) − {F8_Z0:g}| ≤ {F8_Z0_TOL:g}; slope of Z* with θ (fit per η, averaged) < 0; "
            "slope of Z* with η (fit per θ, averaged) < 0")
    parts = []
    z0 = df.loc[_is(df["eta"], 1.0), "Z0"].dropna()
    if z0.empty:
        parts.append(("Z_0 ≈ 6", None, "no η = 1 case"))
    else:
        parts.append(("Z_0 ≈ 6", abs(float(z0.mean()) - F8_Z0) <= F8_Z0_TOL, f"Z_0 = {z0.mean():.2f}"))
    m = _means(df, "Z_star")
    for label, by, over in (("Z* falls with θ", "eta", "theta"), ("Z* falls with η", "theta", "eta")):
        slopes = [_slope(g[over], g["Z_star"]) for _, g in m.groupby(by) if g[over].nunique() >= 2]
        slopes = [s for s in slopes if not math.isnan(s)]
        if not slopes:
            parts.append((label, None, f"fewer than 2 values of {'θ' if over == 'theta' else 'η'}"))
        else:
            s = float(np.mean(slopes))
            unit = "per degree" if over == "theta" else "per unit η"
            parts.append((label, s < 0, f"slope {s:.3g} {unit}"))
    return _finding(8, parts, rule)


FINDINGS: dict[int, Callable[[pd.DataFrame], Finding]] = {
    1: finding1, 2: finding2, 3: finding3, 4: finding4, 5: finding5, 6: finding6, 7: finding7, 8: finding8,
}


# ---------------------------------------------------------------------------
# Reading the results directory
# ---------------------------------------------------------------------------
@dataclass
class Results:
    results_dir: Path
    name: str
    df: pd.DataFrame                          # one row per readable case
    problems: list = field(default_factory=list)  # {"case_id", "path", "problem"}
    notes: list = field(default_factory=list)
    base: Any = None                          # the sweep's base CaseConfig (or None)
    grid_keys: list = field(default_factory=list)
    n_expected: int = 0

    def path(self, case_id: str) -> Path:
        return self.results_dir / "cases" / f"{case_id}.h5"


def crack_measures(sample, bond_state) -> dict:
    """Where and how the bonds broke (loading frame: load vertical).

    crack_angle: angle [deg] from the vertical of the principal axis of the
    broken points (length-weighted); central_share / platen_share: shares of
    the broken length within CENTRAL_BAND d of the vertical diameter / within
    PLATEN_BAND d of the top or bottom; shear_share: broken points broken in shear.
    """
    from rockcd.solver_ext.binding import BOND_BROKEN_SHEAR, BOND_INTACT

    state = np.asarray(bond_state)
    pts = np.asarray(sample.bond_ends).reshape(-1, 2)
    w = np.repeat(np.asarray(sample.bond_length) / 2.0, 2)
    st = state.reshape(-1)
    broken = st != BOND_INTACT
    out = {"crack_angle": math.nan, "central_share": math.nan, "platen_share": math.nan,
           "shear_share": math.nan, "broken_length": float(w[broken].sum())}
    if broken.sum() < 2:
        return out
    p, ww = pts[broken], w[broken]
    c = np.average(p, axis=0, weights=ww)
    q = p - c
    cov = (q * ww[:, None]).T @ q / ww.sum()
    evals, evecs = np.linalg.eigh(cov)
    major = evecs[:, int(np.argmax(evals))]
    out["crack_angle"] = float(np.degrees(np.arccos(min(1.0, abs(major[1])))))
    d = float(sample.diameter)
    ctr = np.asarray(sample.center, float)
    out["central_share"] = float(ww[np.abs(p[:, 0] - ctr[0]) < CENTRAL_BAND * d].sum() / ww.sum())
    out["platen_share"] = float(ww[np.abs(p[:, 1] - ctr[1]) > (0.5 - PLATEN_BAND) * d].sum() / ww.sum())
    out["shear_share"] = float((st[broken] == BOND_BROKEN_SHEAR).mean())
    return out


def _case_row(case_id: str, cf, grid: dict) -> dict:
    s = cf.summary
    row = {"case_id": case_id}
    for k, v in s.items():
        if k == "flags":
            row["flags"] = ";".join(v)
        elif v is None or isinstance(v, (int, float)):
            row[k] = math.nan if v is None else v
    for k, v in grid.items():
        if k not in ("sample.eta", "loading.theta", "sample.seed"):
            row[k] = v
    cfg = cf.config
    row["gamma"] = float(cfg["material"]["gamma"])
    row["diameter"] = float(cfg["sample"]["diameter"])
    try:
        row.update(crack_measures(cf.sample(), cf.state("end")["bond_state"]))
    except Exception as exc:  # noqa: BLE001 - a crack measure must not hide the rest of the case
        row["crack_error"] = f"{type(exc).__name__}: {exc}"
    return row


def _number(text: str):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return text
    return v


def load_results(results_dir: str | Path) -> Results:
    """Every readable case of a results directory; missing / corrupt ones go to .problems."""
    from rockcd.core.case_io import CaseFile, CaseFileError
    from rockcd.core.config import ConfigError, load_sweep
    from rockcd.core.sweep import INDEX_SUMMARY_KEYS, read_index

    fixed = {"case_id", "hash", "status", "run", "flags", "error", *INDEX_SUMMARY_KEYS}

    rd = Path(results_dir)
    cases_dir = rd / "cases"
    if not rd.is_dir():
        raise FileNotFoundError(f"{rd}: no such results directory")
    if not (rd / "sweep.yaml").exists() and not cases_dir.is_dir():
        raise ValueError(f"{rd}: not a results directory (no sweep.yaml, no cases/); run `rockcd sweep` first")
    res = Results(rd, rd.name, pd.DataFrame())
    expected: list[tuple[str, dict]] = []
    sweep_yaml = rd / "sweep.yaml"
    if sweep_yaml.exists():
        try:
            sw = load_sweep(sweep_yaml)
            res.name, res.base, res.grid_keys = sw.name, sw.base, sw.grid.keys
            expected = [(cid, values) for cid, _, values in sw.cases()]
        except ConfigError as exc:
            res.notes.append(f"sweep.yaml is not a valid sweep config for this rockcd ({exc})")
    # index.csv is what the sweep actually ran (its case ids carry the hashes of the rockcd that ran them)
    index = read_index(rd)
    if index:
        grid_cols = [c for c in index[0] if c not in fixed]
        current = {cid for cid, _ in expected}
        expected = [(r["case_id"], {k: _number(r[k]) for k in grid_cols}) for r in index]
        stale = len(current - {cid for cid, _ in expected}) if current else 0
        if stale:
            res.notes.append(f"{stale} case(s) of sweep.yaml, as this rockcd hashes them, are not in index.csv: "
                             "the config or rockcd's parameters changed since the sweep ran; `rockcd sweep "
                             f"{sweep_yaml}` brings the results up to date. Reporting the cases of index.csv.")
    elif not expected:
        expected = [(p.stem, {}) for p in sorted(cases_dir.glob("*.h5"))]
        res.notes.append("no index.csv: reporting every case file in cases/")
    res.n_expected = len(expected)
    known = {cid for cid, _ in expected}
    if cases_dir.is_dir():
        extra = sorted(p.name for p in cases_dir.glob("*.h5") if p.stem not in known)
        if extra:
            res.notes.append(f"{len(extra)} case file(s) in cases/ are not part of sweep.yaml and are left out: "
                             + ", ".join(extra[:10]) + (" ..." if len(extra) > 10 else ""))
    rows = []
    for cid, values in expected:
        path = res.path(cid)
        if not path.exists():
            err = rd / "errors" / f"{cid}.json"
            why = "missing (not run yet, or interrupted)"
            if err.exists():
                try:
                    e = json.loads(err.read_text(encoding="utf-8"))
                    why = f"errored: {e.get('type')}: {e.get('message')}"
                except (OSError, ValueError):
                    why = "errored (unreadable error record)"
            res.problems.append({"case_id": cid, "path": str(path), "problem": why})
            continue
        try:
            with CaseFile(path) as cf:
                rows.append(_case_row(cid, cf, values))
        except (CaseFileError, OSError, KeyError, ValueError) as exc:
            res.problems.append({"case_id": cid, "path": str(path), "problem": f"unreadable: {exc}"})
    df = pd.DataFrame(rows)
    for col in ("eta", "theta", "seed"):
        if col not in df:
            df[col] = pd.Series(dtype=float)
    res.df = df.sort_values(["eta", "theta", "seed"]).reset_index(drop=True) if len(df) else df
    return res


# ---------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------
_TABLE_COLS = {
    "strength": ["case_id", "eta", "theta", "seed", "n_cells", "F_c", "sigma_c", "sigma_c_over_Cn", "flags"],
    "energy": ["case_id", "eta", "theta", "seed", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_Fc", "E_t_at_Fc",
               "E_n_end", "E_t_end", "E_t_over_E_n", "share_before_tc"],
    "coordination": ["case_id", "eta", "theta", "seed", "Z0", "Z_star"],
    "runs": ["case_id", "eta", "theta", "seed", "n_cells", "n_bonds", "wall_s", "steps", "sweeps",
             "contact_updates", "nonconverged_fraction", "flags"],
    "cracks": ["case_id", "eta", "theta", "seed", "broken_traction", "broken_shear", "shear_share", "crack_angle",
               "central_share", "platen_share", "broken_length"],
}


def _tables(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    d = _energy_shares(df)
    out = {}
    for name, cols in _TABLE_COLS.items():
        out[name] = pd.DataFrame({c: d[c] if c in d else pd.Series([np.nan] * len(d), dtype=float) for c in cols})
    if len(d):
        g = d.groupby(["eta", "theta"])["sigma_c_over_Cn"]
        sm = g.agg(["count", "mean"]).reset_index()
        sm["std"] = g.std(ddof=1).to_numpy() if (sm["count"] > 1).any() else np.nan
        sm.loc[sm["count"] < 2, "std"] = np.nan
        out["strength_mean"] = sm.rename(columns={"count": "n", "mean": "sigma_c_over_Cn_mean",
                                                  "std": "sigma_c_over_Cn_std"})
    else:
        out["strength_mean"] = pd.DataFrame(columns=["eta", "theta", "n", "sigma_c_over_Cn_mean",
                                                     "sigma_c_over_Cn_std"])
    return out


# ---------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------
def _figure(figsize):
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def _no_data(ax, text="no data"):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def _eta_colors(etas):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    etas = sorted(etas)
    n = max(1, len(etas) - 1)
    return {e: cmap(0.9 * k / n) for k, e in enumerate(etas)}


def _nearest(df: pd.DataFrame, eta: float, theta: float):
    """(row, exact) of the case nearest to (eta, theta): eta first, then theta, then the lowest seed."""
    if df.empty:
        return None, False
    key = np.lexsort((df["seed"].to_numpy(), (df["theta"] - theta).abs().to_numpy(),
                      (df["eta"] - eta).abs().to_numpy()))
    row = df.iloc[int(key[0])]
    exact = math.isclose(row["eta"], eta) and math.isclose(row["theta"], theta)
    return row, exact


def _pick(df: pd.DataFrame, wants):
    """Distinct nearest cases for the wanted (eta, theta) points, with notes for substitutes."""
    picks, notes, seen = [], [], set()
    for eta, theta in wants:
        row, exact = _nearest(df, eta, theta)
        if row is None:
            notes.append(f"η = {eta:g}, θ = {theta:g}°: no case")
            continue
        if not exact:
            notes.append(f"η = {eta:g}, θ = {theta:g}° not in the data: nearest available is "
                         f"η = {row['eta']:g}, θ = {row['theta']:g}°")
        if row["case_id"] in seen:
            continue
        seen.add(row["case_id"])
        picks.append(((eta, theta), row, exact))
    return picks, notes


def fig_samples(res: Results):
    """eta = 1..6 side by side: the sample of a case file when there is one, else generated."""
    from rockcd.core import mesh

    df, notes = res.df, []
    samples, source = [], []
    missing = []
    for e in SAMPLE_ETAS:
        rows = df[_is(df["eta"], float(e))] if len(df) else df
        got = None
        if len(rows):
            row, _ = _nearest(rows, float(e), 0.0)
            try:
                from rockcd.core.case_io import CaseFile

                with CaseFile(res.path(row["case_id"])) as cf:
                    got = cf.sample()
                if abs(float(row["theta"])) > 0:
                    got = got.rotated(-float(row["theta"]))
                source.append(f"η = {e}: case {row['case_id']}")
            except Exception as exc:  # noqa: BLE001
                notes.append(f"η = {e}: could not read the sample of {row['case_id']} ({exc})")
                got = None
        if got is None:
            missing.append(e)
        samples.append(got)
    if missing:
        generated = _generate_samples(res.base, missing)
        for e, (s, err) in zip(missing, generated):
            k = SAMPLE_ETAS.index(e)
            if s is None:
                notes.append(f"η = {e}: no case in the data, and the sweep's base sample config could not "
                             f"be generated at this η ({err})")
            else:
                samples[k] = s
                source.append(f"η = {e}: generated from the sweep's base sample config (no case in the data)")
    shown = [s for s in samples if s is not None]
    if not shown:
        fig = _figure((6, 2.5))
        _no_data(fig.add_subplot(), "no sample available")
        return fig, notes + source
    # plot_samples_grid saves the figure itself: into a buffer here, the report saves PNG and PDF
    fig = mesh.plot_samples_grid(shown, io.BytesIO(), ncols=len(shown))
    return fig, source + notes


def _generate_one(base, eta):
    from rockcd.core.config import CaseConfig
    from rockcd.core.run import load_or_generate_sample

    try:
        cfg = (base or CaseConfig()).with_overrides({"sample.eta": float(eta), "sample.file": None})
        return load_or_generate_sample(cfg), None
    except Exception as exc:  # noqa: BLE001 - reported in the figure's notes
        return None, f"{type(exc).__name__}: {exc}"


def _generate_samples(base, etas):
    if len(etas) <= 1:
        return [_generate_one(base, e) for e in etas]
    import joblib

    n = min(len(etas), joblib.cpu_count())
    return joblib.Parallel(n_jobs=n)(joblib.delayed(_generate_one)(base, e) for e in etas)


def fig_strength(df: pd.DataFrame, sm: pd.DataFrame):
    fig = _figure((6.4, 4.4))
    ax = fig.add_subplot()
    if sm.empty:
        _no_data(ax)
        return fig, []
    colors = _eta_colors(sm["eta"].unique())
    for e, g in sm.groupby("eta"):
        g = g.sort_values("theta")
        yerr = g["sigma_c_over_Cn_std"].to_numpy(float)
        has_err = np.isfinite(yerr).any()
        ax.errorbar(g["theta"], g["sigma_c_over_Cn_mean"], yerr=np.nan_to_num(yerr) if has_err else None,
                    marker="o", ms=4, capsize=3, color=colors[e], label=f"η = {e:g}")
    ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("θ [°]")
    ax.set_ylabel("σ_c / C_n")
    ax.set_xlim(-3, 93)
    ax.set_xticks([0, 15, 30, 45, 60, 75, 90])
    ax.legend(fontsize=8, ncols=2)
    n_rep = int(sm["n"].max())
    notes = [f"error bars: std over {n_rep} replicates" if n_rep > 1 else "one replicate per point: no error bars"]
    return fig, notes


def _draw_failure(cf, ax):
    """The failure pattern of a case (rockcd.core.viz.draw_failure), without its per-panel legend."""
    from rockcd.core.viz import draw_failure

    draw_failure(cf, ax, which="end", legend=False)


def fig_failure_patterns(res: Results):
    from rockcd.core.case_io import CaseFile

    picks, notes = _pick(res.df, PATTERN_WANTS)
    n = max(1, len(picks))
    fig = _figure((3.2 * n, 3.9))
    axes = fig.subplots(1, n, squeeze=False).ravel()
    if not picks:
        _no_data(axes[0])
        return fig, notes
    for ax, ((eta, theta), row, exact) in zip(axes, picks):
        try:
            with CaseFile(res.path(row["case_id"])) as cf:
                _draw_failure(cf, ax)
        except Exception as exc:  # noqa: BLE001 - one bad picture must not sink the report
            _no_data(ax, f"cannot draw:\n{type(exc).__name__}")
            notes.append(f"{row['case_id']}: failure pattern not drawn ({exc})")
        shown = f"η = {row['eta']:g}, θ = {row['theta']:g}°"
        ax.set_title(shown if exact else f"{shown}\n(nearest to η = {eta:g}, θ = {theta:g}°)", fontsize=9)
    from matplotlib.lines import Line2D

    from rockcd.core.viz import SHEAR_COLOR, TRACTION_COLOR

    fig.legend(handles=[Line2D([], [], color=TRACTION_COLOR, lw=2, label="broken in traction"),
                        Line2D([], [], color=SHEAR_COLOR, lw=2, label="broken in shear")],
               loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    notes.append("each broken bond point draws its half of the shared edge, at the end of the run")
    return fig, notes


def fig_energy_evolution(res: Results):
    from rockcd.core.case_io import CaseFile

    picks, notes = _pick(res.df, ENERGY_WANTS)
    fig = _figure((6.4, 4.4))
    ax = fig.add_subplot()
    if not picks:
        _no_data(ax)
        return fig, notes
    colors = _eta_colors([row["eta"] for _, row, _ in picks])
    x_max = 1.0
    for _, row, _ in picks:
        try:
            with CaseFile(res.path(row["case_id"])) as cf:
                s = cf.series()
        except Exception as exc:  # noqa: BLE001
            notes.append(f"{row['case_id']}: series not readable ({exc})")
            continue
        if s.empty:  # a limit-analysis case has no time series
            notes.append(f"{row['case_id']}: no time series (method limit)")
            continue
        tc = float(row["t_c"]) if row["t_c"] > 0 else float(s["time"].iloc[-1])
        scale = 2.0 * row["gamma"] * row["diameter"]
        x = s["time"].to_numpy() / tc
        keep = x <= 1.5
        x_max = max(x_max, float(x[keep].max()) if keep.any() else 1.0)
        c = colors[row["eta"]]
        lab = f"η = {row['eta']:g}, θ = {row['theta']:g}°"
        ax.plot(x[keep], s["E_n"].to_numpy()[keep] / scale, color=c, ls="-", label=f"E_n, {lab}")
        ax.plot(x[keep], s["E_t"].to_numpy()[keep] / scale, color=c, ls="--", label=f"E_t, {lab}")
    ax.axvline(1.0, color="0.4", lw=0.8)
    ax.axvspan(1.0, x_max, color="0.92", zorder=0)
    ax.text(1.0, 1.0, " t_c", transform=ax.get_xaxis_transform(), va="top", fontsize=8)
    ax.set_xlim(0, x_max)
    ax.set_xlabel("t / t_c")
    ax.set_ylabel("E / (2γd)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    notes.append("up to t_c (white) and the post-failure part of the run (grey), solid E_n, dashed E_t")
    return fig, notes


def fig_energy_totals(df: pd.DataFrame):
    fig = _figure((9.0, 3.8))
    a1, a2 = fig.subplots(1, 2, sharey=True)
    if df.empty:
        _no_data(a1)
        _no_data(a2)
        return fig, []
    d = df.assign(en=df["E_n"] / (2 * df["gamma"] * df["diameter"]), et=df["E_t"] / (2 * df["gamma"] * df["diameter"]))
    colors = _eta_colors(d["eta"].unique())
    for ax, col, name in ((a1, "en", "E_n"), (a2, "et", "E_t")):
        m = d.groupby(["eta", "theta"], as_index=False)[col].mean()
        for e, g in m.groupby("eta"):
            g = g.sort_values("theta")
            ax.plot(g["theta"], g[col], marker="o", ms=4, color=colors[e], label=f"η = {e:g}")
        ax.set_title(f"{name} (total at the end) / 2γd", fontsize=10)
        ax.set_xlabel("θ [°]")
        ax.set_xticks([0, 15, 30, 45, 60, 75, 90])
    a1.set_ylabel("E / (2γd)")
    a2.legend(fontsize=8, ncols=2)
    return fig, ["mean over replicates"]


def fig_coordination(df: pd.DataFrame):
    fig = _figure((6.4, 4.4))
    ax = fig.add_subplot()
    if df.empty:
        _no_data(ax)
        return fig, []
    m = df.groupby(["eta", "theta"], as_index=False)[["Z_star", "Z0"]].mean()
    from matplotlib import colormaps

    thetas = sorted(m["theta"].unique())
    cmap = colormaps["plasma"]
    for k, (t, g) in enumerate(m.groupby("theta")):
        g = g.sort_values("eta")
        ax.plot(g["eta"], g["Z_star"], marker="o", ms=4, color=cmap(0.85 * k / max(1, len(thetas) - 1)),
                label=f"θ = {t:g}°")
    z0 = m.groupby("eta", as_index=False)["Z0"].mean()
    ax.plot(z0["eta"], z0["Z0"], color="0.3", ls=":", marker="s", ms=3, label="Z_0 (t = 0)")
    ax.set_xlabel("η")
    ax.set_ylabel("Z* (at F_c)")
    ax.legend(fontsize=7, ncols=2)
    return fig, ["mean over replicates; dotted: the intact coordination Z_0"]


# ---------------------------------------------------------------------------
# HTML
# ---------------------------------------------------------------------------
_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1,h2,h3{line-height:1.2} table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}
td,th{border:1px solid #ccc;padding:3px 6px;text-align:right} th{background:#f3f3f3}
td.l,th.l{text-align:left} .supported{background:#d9f2d9} .not-supported{background:#f8d7d7}
.not-enough-data{background:#eee} img{max-width:100%;border:1px solid #eee} .note{color:#555;font-size:0.9em}
figure{margin:1.5em 0} figcaption{font-size:0.9em;color:#444} code{background:#f5f5f5;padding:0 3px}
"""


def _e(x: Any) -> str:
    return html.escape(str(x))


def _df_html(df: pd.DataFrame, max_rows: int | None = None) -> str:
    if df.empty:
        return "<p class='note'>(empty)</p>"
    d = df if max_rows is None else df.head(max_rows)
    return d.to_html(index=False, border=0, float_format=lambda v: f"{v:.4g}", na_rep="", escape=True)


def _findings_html(findings: list[Finding], n_cases: int, n_flagged: int) -> str:
    rows = []
    for f in findings:
        cls = f.verdict.replace(" ", "-")
        parts = "<br>".join(
            f"{_e(lbl)}: <b>{'✔' if ok else ('✘' if ok is False else '?')}</b> {_e(txt)}" for lbl, ok, txt in f.parts)
        rows.append(f"<tr><td>{f.number}</td><td class='l'><b>Finding {f.number}.</b> {_e(f.claim)}</td>"
                    f"<td class='l {cls}'><b>{_e(f.verdict)}</b></td><td class='l'>{parts or _e(f.value)}</td>"
                    f"<td class='l note'>{_e(f.rule)}</td></tr>")
    counts = {v: sum(f.verdict == v for f in findings) for v in (SUPPORTED, NOT_SUPPORTED, NOT_ENOUGH)}
    head = (f"<p>From the {n_cases} readable cases ({n_flagged} of them flagged, included): "
            f"{counts[SUPPORTED]} supported, {counts[NOT_SUPPORTED]} not supported, {counts[NOT_ENOUGH]} not "
            "enough data. Each verdict comes from one rule on the per-case table (means over replicates), with the "
            "threshold in the last column: ✔ passed, ✘ failed, ? could not be decided from these data. A finding is "
            "supported when every check passes, not supported when one fails.</p>")
    return (head + "<table><tr><th>#</th><th class='l'>finding (MODEL.md §6)</th><th class='l'>verdict</th>"
            "<th class='l'>the numbers that decide</th><th class='l'>rule and threshold</th></tr>"
            + "".join(rows) + "</table>")


_CAPTIONS = {
    "samples": "The samples, η = 1..6 (colour: per-cell aspect ratio; titles: target η, measured mean η, cells).",
    "strength": "Strength σ_c/C_n against θ, one line per η (dashed: C_n).",
    "failure_patterns": "Failure patterns of η = 2 at θ = 0, 30, 60, 90°.",
    "energy_evolution": "E_n(t) and E_t(t) / 2γd against t/t_c for η = 1, 3, 6 at θ = 0.",
    "energy_totals": "Total E_n and E_t / 2γd against θ for each η.",
    "coordination": "Coordination Z* at the peak load against η, one line per θ.",
}


def _html(res: Results, findings, figs: dict, tables: dict, report_dir: Path) -> str:
    df = res.df
    n_flagged = int((df["flags"].fillna("") != "").sum()) if "flags" in df else 0
    now = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    out = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>rockcd report: {_e(res.name)}"
           f"</title><style>{_CSS}</style></head><body>",
           f"<h1>rockcd report: {_e(res.name)}</h1>",
           f"<p>Results directory <code>{_e(res.results_dir.resolve())}</code>, written {now}. "
           f"{len(df)} of {res.n_expected} cases readable"
           + (f", <b>{len(res.problems)} missing or unreadable (left out, listed below)</b>" if res.problems else "")
           + (f"; {n_flagged} flagged (included, listed below)" if n_flagged else "") + ".</p>"]
    for note in res.notes:
        out.append(f"<p class='note'>{_e(note)}</p>")
    out.append("<h2 id='findings'>Findings of the paper (MODEL.md §6)</h2>")
    out.append(_findings_html(findings, len(df), n_flagged))
    out.append("<h2>Figures</h2>")
    for name in FIGURES:
        png, notes = figs[name]
        data = base64.b64encode(png.read_bytes()).decode("ascii")
        extra = "".join(f"<br><span class='note'>{_e(n)}</span>" for n in notes)
        out.append(f"<figure id='fig-{name}'><img alt='{name}' src='data:image/png;base64,{data}'>"
                   f"<figcaption><b>{_e(name)}</b>: {_e(_CAPTIONS[name])} (PDF: <code>{name}.pdf</code>){extra}"
                   "</figcaption></figure>")
    out.append("<h2>Tables</h2>")
    sm = tables["strength_mean"]
    if not sm.empty:
        piv = sm.pivot_table(index="eta", columns="theta", values="sigma_c_over_Cn_mean")
        piv.columns = [f"θ={c:g}°" for c in piv.columns]
        piv = piv.reset_index().rename(columns={"eta": "η"})
        out.append("<h3>σ_c/C_n, mean over replicates (η × θ)</h3>" + _df_html(piv))
    for name in (*TABLES, "cracks"):
        out.append(f"<details><summary><b>{name}.csv</b> ({len(tables[name])} rows)</summary>"
                   f"{_df_html(tables[name])}</details>")
    out.append("<h2>Missing, unreadable and flagged cases</h2>")
    if res.problems:
        out.append("<table><tr><th class='l'>case</th><th class='l'>problem</th></tr>" + "".join(
            f"<tr><td class='l'>{_e(p['case_id'])}</td><td class='l'>{_e(p['problem'])}</td></tr>"
            for p in res.problems) + "</table>")
    else:
        out.append("<p>No case is missing or unreadable.</p>")
    if n_flagged:
        from rockcd.core.measure import FLAG_TEXT

        fl = df[df["flags"].fillna("") != ""]
        out.append("<table><tr><th class='l'>case</th><th class='l'>flags</th></tr>" + "".join(
            f"<tr><td class='l'>{_e(r.case_id)}</td><td class='l'>"
            + "; ".join(_e(f"{f}: {FLAG_TEXT.get(f, f)}") for f in str(r.flags).split(";")) + "</td></tr>"
            for r in fl.itertuples()) + "</table>")
    out.append("<p class='note'>Generated by <code>rockcd report</code>; the rules are in rockcd/core/report.py "
               "and docs/sweeps.md.</p></body></html>")
    return "\n".join(out)


# ---------------------------------------------------------------------------
# The report
# ---------------------------------------------------------------------------
def _save(fig, report_dir: Path, name: str) -> Path:
    import warnings

    png = report_dir / f"{name}.png"
    with warnings.catch_warnings():
        # cosmetic: a crowded panel (long legends) only loses the automatic layout
        warnings.filterwarnings("ignore", message="constrained_layout not applied", category=UserWarning)
        fig.savefig(png, dpi=120)
        fig.savefig(report_dir / f"{name}.pdf")
    return png


def _csv(df: pd.DataFrame, path: Path) -> None:
    df.to_csv(path, index=False, float_format="%.10g")


def make_report(results_dir: str | Path) -> Path:
    """Write results_dir/report/ (tables, figures, findings.json, index.html); returns the index.html path."""
    res = load_results(results_dir)
    report_dir = res.results_dir / "report"
    report_dir.mkdir(parents=True, exist_ok=True)
    df = res.df
    tables = _tables(df)
    for name, t in tables.items():
        _csv(t, report_dir / f"{name}.csv")
    findings = [rule(df) if len(df) else _finding(n, [], "no readable cases") for n, rule in FINDINGS.items()]
    makers = {
        "samples": lambda: fig_samples(res),
        "strength": lambda: fig_strength(df, tables["strength_mean"]),
        "failure_patterns": lambda: fig_failure_patterns(res),
        "energy_evolution": lambda: fig_energy_evolution(res),
        "energy_totals": lambda: fig_energy_totals(df),
        "coordination": lambda: fig_coordination(df),
    }
    figs = {}
    for name, make in makers.items():
        fig, notes = make()
        figs[name] = (_save(fig, report_dir, name), notes)
    summary = {
        "name": res.name,
        "results_dir": str(res.results_dir),
        "n_expected": res.n_expected,
        "n_read": int(len(df)),
        "problems": res.problems,
        "findings": [f.to_dict() for f in findings],
        "figure_notes": {k: v[1] for k, v in figs.items()},
    }
    (report_dir / "findings.json").write_text(json.dumps(summary, indent=2, default=str) + "\n", encoding="utf-8")
    index = report_dir / "index.html"
    index.write_text(_html(res, findings, figs, tables, report_dir), encoding="utf-8")
    return index
