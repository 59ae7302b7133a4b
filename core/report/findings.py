"""The paper's findings (docs/model.md §6), each decided by one small rule on the per-case table.

``finding1(df)`` .. ``finding8(df)`` take the table of
:func:`rockcd.core.report.load.load_results` (one row per case) and return a
:class:`Finding`: the verdict (supported / not supported / not enough data),
the numbers that decide it and the rule, with its thresholds as the module
constants below (stated in the HTML next to the verdict).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from scipy.stats import rankdata

from rockcd.core.report.stats import intervals

SUPPORTED, NOT_SUPPORTED, NOT_ENOUGH = "supported", "not supported", "not enough data"
UNDECIDED = "undecided"   # the data's verdict, but the resampled seeds do not agree on it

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

# How sure a verdict is: the seeds resampled (a bootstrap of the replicates of each (eta, theta) point)
BOOTSTRAP = 100          # resamples (the share's Monte Carlo error is 3 % at 0.9)
SURE = 0.9               # a verdict stands when at least this share of the resamples gives it (or at most
                         # 1 - SURE gives "supported", for "not supported"); between, it is "undecided"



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
    censored: tuple = (0, 0)  # (lower bounds among the values it read, values it read): peaks read at a cut-off
    support: float | None = None  # share of the bootstrap resamples in which it is supported (None: not resampled)
    data_verdict: str = ""    # the verdict of the data as they are, before the resampling
    @property
    def claim(self) -> str:
        return FINDING_TEXT[self.number]

    def to_dict(self) -> dict:
        return {"number": self.number, "claim": self.claim, "verdict": self.verdict, "value": self.value,
                "rule": self.rule, "parts": [{"check": a, "passed": b, "value": c} for a, b, c in self.parts],
                "censored": {"lower_bounds": self.censored[0], "values": self.censored[1]},
                "support": self.support, "data_verdict": self.data_verdict or self.verdict}

    @property
    def censored_text(self) -> str:
        """'' or what the verdict stands on that is only a lower bound."""
        k, n = self.censored
        return (f"{k} of the {n} peak values behind this verdict are lower bounds (read at a cut-off: "
                "flag travel_limit or no_failure)") if k else ""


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


def _energies_missing(df: pd.DataFrame) -> str | None:
    """Why the energy findings (6, 7) cannot be judged on df, or None: a strength-only run
    (loading.energies: false) reports the failure's energies only where the crack split the disc before it
    stopped, and a verdict on those cases alone would read the ones that split early."""
    if df.empty or "E_n" not in df or "sigma_c_over_Cn" not in df:
        return None
    has_strength = df["sigma_c_over_Cn"].notna()
    gap = int((has_strength & df["E_n"].isna()).sum())
    if not gap:
        return None
    return (f"the failure's energies not measured in {gap} of {int(has_strength.sum())} cases "
            "(loading.energies: false)")


def finding6(df: pd.DataFrame) -> Finding:
    rule = (f"CV across η of the mean E_c/(2γd) ≤ {F6_CV:g}; share of cases with E_t > E_n ≥ {F6_SHEAR_SHARE:g}; "
            f"CV of E_t/E_n over all (η, θ) ≤ {F6_RATIO_CV:g}; mean over η of the rank correlation of θ with E_n "
            "and with E_t > 0 (needs ≥ 2 values of η and of θ)")
    missing = _energies_missing(df)
    if missing:
        return _finding(6, [("energies", None, missing)], rule)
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
    """df + E_t_over_E_n and share_before_tc (E at F_c / the failure's energies E_n + E_t, read at the split:
    not at the end of the run, so that a tail run for the pictures, loading.post_failure, moves no verdict)."""
    d = df.copy()
    if d.empty:
        return d.assign(E_t_over_E_n=pd.Series(dtype=float), share_before_tc=pd.Series(dtype=float))
    nan = pd.Series(np.nan, index=d.index)
    e_n, e_t = d.get("E_n", nan).astype(float), d.get("E_t", nan).astype(float)
    tot = e_n + e_t
    at_c = d.get("E_n_at_Fc", nan).astype(float) + d.get("E_t_at_Fc", nan).astype(float)
    d["E_t_over_E_n"] = (e_t / e_n.where(e_n > 0)).astype(float)
    d["share_before_tc"] = (at_c / tot.where(tot > 0)).astype(float)
    return d


def finding7(df: pd.DataFrame) -> Finding:
    rule = (f"share of the energy consumed before t_c, (E_n + E_t at F_c) / (E_n + E_t of the failure, at the split), "
            f"median over the cases, must be ≥ {F7_MIN_BEFORE:g}; a share near 0 means the bonds break in a burst "
            "at/after t_c")
    missing = _energies_missing(df)
    if missing:
        return _finding(7, [("consumed before t_c", None, missing)], rule)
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
# The two strengths (docs/sweeps.md, "Verdicts on both strengths")
# ---------------------------------------------------------------------------
STRENGTHS = ("peak", "yield")
# what each rule reads at "failure", per strength: the peak's columns are the rules' own;
# for the yield strength the yield point's columns take their place, the rules are unchanged
_YIELD_VIEW = {"sigma_c_over_Cn": "sigma_y_over_Cn", "Z_star": "Z_y", "E_n_at_Fc": "E_n_at_y",
               "E_t_at_Fc": "E_t_at_y"}
# the quantity whose replicate spread is shown beside each finding's verdict
SPREAD_OF = {1: "sigma_c_over_Cn", 2: "sigma_c_over_Cn", 3: "sigma_c_over_Cn", 4: "sigma_c_over_Cn",
             5: "shear_share", 6: "Ec_over_2gamma_d", 7: "share_before_tc", 8: "Z_star"}


def strength_view(df: pd.DataFrame, strength: str) -> pd.DataFrame:
    """The per-case table as the rules see it for one strength ('peak': as is; 'yield': the yield point's
    sigma, Z and energies in the columns of the peak's)."""
    if strength not in STRENGTHS:
        raise ValueError(f"strength must be one of {STRENGTHS}, got {strength!r}")
    if strength == "peak" or df.empty:
        return df
    d = df.copy()
    for peak_col, yield_col in _YIELD_VIEW.items():
        d[peak_col] = d[yield_col] if yield_col in d else np.nan
    return d


def spread_text(df: pd.DataFrame, number: int) -> str:
    """The replicate spread of the quantity that decides a finding: the 95 % interval half-widths of its
    mean over the (eta, theta) points (median and largest), and the replicates per point."""
    return spread_texts(df, (number,))[number]


def spread_texts(df: pd.DataFrame, numbers=tuple(SPREAD_OF)) -> dict[int, str]:
    """spread_text of each finding in ``numbers``, from one table of intervals."""
    d = _energy_shares(df)
    cols = tuple(dict.fromkeys(SPREAD_OF[k] for k in numbers))
    iv = intervals(d, cols) if not d.empty else None
    return {k: _spread_of(iv, SPREAD_OF[k]) for k in numbers}


def _spread_of(iv: pd.DataFrame | None, col: str) -> str:
    if iv is None or f"{col}_ci" not in iv:
        return "n/a"
    h = iv[f"{col}_ci"].to_numpy(float)
    n = iv[f"{col}_n"].to_numpy(int)
    if not np.isfinite(h).any():
        return f"one case per point ({len(iv)} points): no interval"
    h = h[np.isfinite(h)]
    return (f"±{np.median(h):.3g} (median), ±{h.max():.3g} (largest) 95 % interval of the mean of {col}; "
            f"{n.min()}–{n.max()} replicates per point")


# The cases whose peak values (sigma_c, Z*, energies at F_c) a finding reads, for its count of lower bounds
_READS_PEAK: dict[int, Callable[[pd.DataFrame], pd.Series]] = {
    1: lambda d: _is(d["eta"], 1.0),
    2: lambda d: (d["eta"] > 1.0 + 1e-9) & (d["theta"] <= F2_THETA_MAX + 1e-9),
    3: lambda d: pd.Series(True, index=d.index),
    4: lambda d: d["eta"] > 1.0 + 1e-9,
    7: lambda d: pd.Series(True, index=d.index),
    8: lambda d: pd.Series(True, index=d.index),
}


def _censored_count(df: pd.DataFrame, number: int) -> tuple[int, int]:
    """(lower bounds, cases) among the peak values finding ``number`` reads."""
    if number not in _READS_PEAK or df.empty:
        return 0, 0
    rows = df[_READS_PEAK[number](df)]
    k = int(rows["sigma_c_censored"].fillna(False).astype(bool).sum()) if "sigma_c_censored" in rows else 0
    return k, len(rows)


def _judge(df: pd.DataFrame, strengths=STRENGTHS, numbers=None) -> dict[str, list[Finding]]:
    """Every finding (or those ``numbers``) on both strengths (or those ``strengths``), as the data are."""
    out = {}
    for strength in strengths:
        view = strength_view(df, strength)
        out[strength] = [rule(view) if len(view) else _finding(n, [], "no readable cases")
                         for n, rule in FINDINGS.items() if numbers is None or n in numbers]
    return out


def _groups(df: pd.DataFrame) -> list[np.ndarray]:
    """The row positions of each (eta, theta) point."""
    return [np.asarray(g) for g in df.groupby(["eta", "theta"]).indices.values()] if len(df) else []


def _supported_counts(df: pd.DataFrame, groups: list[np.ndarray], n: int, seed: tuple, strengths=STRENGTHS,
                      numbers=None) -> dict[str, np.ndarray]:
    """How often each finding is supported, per strength, over ``n`` resamples drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    k = len(FINDINGS) if numbers is None else sum(n_ in numbers for n_ in FINDINGS)
    hits = {s: np.zeros(k) for s in strengths}
    for _ in range(n):
        d = df.iloc[np.concatenate([g[rng.integers(0, len(g), len(g))] for g in groups])]
        for s, found in _judge(d, strengths, numbers).items():
            hits[s] += [f.verdict == SUPPORTED for f in found]
    return hits


def support_shares(df: pd.DataFrame, n: int = BOOTSTRAP, seed: int = 0, n_jobs: int = 2, strengths=STRENGTHS,
                   numbers=None) -> dict | None:
    """Per strength, the share of ``n`` bootstrap resamples in which each finding is supported: within each
    (eta, theta) point its cases drawn with replacement (the sample seeds resampled). Deterministic (the
    resamples come in fixed chunks of fixed seeds, whatever n_jobs); None when no point has two cases."""
    groups = _groups(df)
    if not any(len(g) > 1 for g in groups):
        return None
    chunks = [min(25, n - k) for k in range(0, n, 25)]
    parts = Parallel(n_jobs=min(n_jobs, len(chunks)))(
        delayed(_supported_counts)(df, groups, m, (seed, k), strengths, numbers) for k, m in enumerate(chunks))
    return {s: sum(p[s] for p in parts) / n for s in strengths}


def evaluate(df: pd.DataFrame, bootstrap: int | None = None, strengths=STRENGTHS,
             numbers=None) -> dict[str, list[Finding]]:
    """Every finding judged on both strengths: {'peak': [...], 'yield': [...]} (empty table: no cases).

    A peak verdict carries how many of the peak values it read are lower bounds (Finding.censored);
    the yield strength is read at first flow, before any cut-off. With replicates, each verdict also
    carries its support: the share of ``bootstrap`` (default BOOTSTRAP) resamples of the seeds in which it is
    supported. A
    verdict stands when at least SURE of them agree with it; else it is "undecided" (the data's own
    verdict is kept in data_verdict)."""
    out = _judge(df, strengths, numbers)
    for f in out.get("peak", []):
        f.censored = _censored_count(df, f.number)
    bootstrap = BOOTSTRAP if bootstrap is None else bootstrap
    shares = support_shares(df, bootstrap, strengths=strengths, numbers=numbers) if bootstrap else None
    if shares is not None:
        for s in strengths:
            for f, h in zip(out[s], shares[s]):
                f.support, f.data_verdict = float(h), f.verdict
                if f.verdict != NOT_ENOUGH and (1.0 - SURE) < h < SURE:
                    f.verdict = UNDECIDED
    if "yield" in out:
        out["yield"] = [_renamed(f) for f in out["yield"]]
    return out


def _renamed(f: Finding) -> Finding:
    """A yield verdict's texts with the yield point's names (σ_y, Z_y, t_y) in place of the peak's."""
    def r(text: str) -> str:
        return text.replace("σ_c", "σ_y").replace("Z*", "Z_y").replace("t_c", "t_y")
    return Finding(f.number, f.verdict, r(f.value), r(f.rule), [(a, b, r(c)) for a, b, c in f.parts],
                   f.censored, f.support, f.data_verdict)
