"""Replicate statistics of a sweep: mean and 95 % interval per (eta, theta), and Weibull fits of the strength.

- :func:`intervals` — per (eta, theta) and per quantity: n, mean, standard
  deviation, and the 95 % confidence interval of the mean, mean ± t(0.975,
  n − 1) s / sqrt(n) (Student's t: with 5 replicates the factor is 2.78, not
  1.96). A point with one case has no interval (NaN). A peak read at a
  cut-off (``sigma_c_censored``) is a lower bound: the point's count of them
  is kept (``<c>_censored``), and with any the mean is a lower bound too, its
  interval open above (``<c>_hi`` NaN).
- :func:`weibull_fit` — the two-parameter Weibull law P(σ) = 1 − exp(−(σ/σ_0)^m)
  fitted by maximum likelihood (``scipy.stats.weibull_min.fit`` with the
  location fixed at 0), with the asymptotic standard errors of the estimates
  from the expected Fisher information: se(m) = 0.7797 m / sqrt(n),
  se(σ_0) = 1.0529 σ_0 / (m sqrt(n)) (the constants are sqrt(6)/π and
  sqrt(1 + 6 (1 − γ_E)² / π²)). The 95 % intervals are ± 1.96 se. With
  n = 5 these are rough: the maximum-likelihood modulus is biased high at
  small n (the tests measure it), which docs/sweeps.md states beside the table.
  With right-censored values (peaks read at a cut-off, lower bounds) the
  likelihood takes their survival probability instead of their density
  (``scipy.stats.CensoredData``), and the standard errors come from the
  observed information (the numerical Hessian of the log-likelihood).
- :func:`weibull_table` — one fit per (eta, theta) and strength.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
from scipy import stats

CONFIDENCE = 0.95
MIN_WEIBULL = 3                     # fewest positive values a Weibull fit is made from
SE_SHAPE = math.sqrt(6.0) / math.pi                                   # 0.7797
SE_SCALE = math.sqrt(1.0 + 6.0 * (1.0 - np.euler_gamma) ** 2 / math.pi ** 2)  # 1.0529
Z95 = float(stats.norm.ppf(0.5 + CONFIDENCE / 2))

# the quantities the replicate study reports with intervals
INTERVAL_COLUMNS = ("sigma_y_over_Cn", "sigma_c_over_Cn", "Ec_over_2gamma_d", "Z_star")
WEIBULL_COLUMNS = ("sigma_y_over_Cn", "sigma_c_over_Cn")
# a quantity read at the peak is a lower bound where the peak was read at a cut-off
CENSORED_BY = {"sigma_c_over_Cn": "sigma_c_censored"}


def censored_mask(df: pd.DataFrame, col: str) -> np.ndarray:
    """(len(df),) True where df's value of col is a lower bound (False for columns never censored)."""
    flag = CENSORED_BY.get(col)
    if flag is None or flag not in df:
        return np.zeros(len(df), bool)
    return df[flag].fillna(False).astype(bool).to_numpy()


def mean_interval(values) -> tuple[int, float, float, float]:
    """(n, mean, std, half-width of the 95 % t interval of the mean) of the finite values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = len(v)
    if n == 0:
        return 0, math.nan, math.nan, math.nan
    if n == 1:
        return 1, float(v[0]), math.nan, math.nan
    s = float(np.std(v, ddof=1))
    return n, float(v.mean()), s, float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1) * s / math.sqrt(n))


def intervals(df: pd.DataFrame, columns=INTERVAL_COLUMNS) -> pd.DataFrame:
    """One row per (eta, theta): for each column c, c_n, c_mean, c_std, c_ci (half-width), c_lo, c_hi."""
    cols = [c for c in columns if c in df]
    rows = []
    if df.empty:
        return pd.DataFrame(columns=["eta", "theta"])
    for (eta, theta), g in df.groupby(["eta", "theta"]):
        row = {"eta": float(eta), "theta": float(theta)}
        for c in cols:
            n, m, s, h = mean_interval(g[c])
            k = int((censored_mask(g, c) & np.isfinite(g[c].to_numpy(float))).sum())
            row.update({f"{c}_n": n, f"{c}_mean": m, f"{c}_std": s, f"{c}_ci": h,
                        f"{c}_lo": m - h if np.isfinite(h) else math.nan,
                        f"{c}_hi": m + h if np.isfinite(h) and not k else math.nan})
            if c in CENSORED_BY:
                row[f"{c}_censored"] = k
        rows.append(row)
    return pd.DataFrame(rows)


def weibull_fit(values, censored=None) -> dict:
    """Maximum-likelihood two-parameter Weibull fit of positive values (module docstring).

    ``censored``: (n,) True where a value is a lower bound (right-censored).
    Returns n, n_censored, modulus m, scale sigma_0, their standard errors and
    95 % intervals; NaN entries when fewer than MIN_WEIBULL positive finite
    values (two of them exact) are given or the values are all equal (no
    spread: the modulus is unbounded).
    """
    v = np.asarray(values, dtype=float)
    c = np.zeros(v.shape, bool) if censored is None else np.asarray(censored, bool)
    keep = np.isfinite(v) & (v > 0)
    v, c = v[keep], c[keep]
    n, k = len(v), int(c.sum())
    out = {"n": n, "n_censored": k, "modulus": math.nan, "scale": math.nan, "modulus_se": math.nan,
           "scale_se": math.nan, "modulus_lo": math.nan, "modulus_hi": math.nan, "scale_lo": math.nan,
           "scale_hi": math.nan}
    if n < MIN_WEIBULL or n - k < 2 or np.ptp(v) <= 1e-12 * float(np.max(v)):
        return out
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if k:
            m, _, s0 = stats.weibull_min.fit(stats.CensoredData.right_censored(v, c), floc=0.0)
        else:
            m, _, s0 = stats.weibull_min.fit(v, floc=0.0)
    if k:
        se_m, se_s = _observed_se(float(m), float(s0), v, c)
    else:
        se_m = SE_SHAPE * m / math.sqrt(n)
        se_s = SE_SCALE * s0 / (m * math.sqrt(n))
    out.update(modulus=float(m), scale=float(s0), modulus_se=se_m, scale_se=se_s,
               modulus_lo=float(m - Z95 * se_m), modulus_hi=float(m + Z95 * se_m),
               scale_lo=float(s0 - Z95 * se_s), scale_hi=float(s0 + Z95 * se_s))
    return out


def _observed_se(m: float, s0: float, v: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """Standard errors of (m, sigma_0) from the observed information of the right-censored Weibull likelihood
    (central differences of the log-likelihood, relative step 1e-4); NaN where it is not positive definite."""
    def loglik(p):
        return float(stats.weibull_min.logpdf(v[~c], p[0], scale=p[1]).sum()
                     + stats.weibull_min.logsf(v[c], p[0], scale=p[1]).sum())

    p0 = np.array([m, s0])
    step = 1e-4 * p0
    hess = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * step[i], np.eye(2)[j] * step[j]
            hess[i, j] = (loglik(p0 + ei + ej) - loglik(p0 + ei - ej) - loglik(p0 - ei + ej)
                          + loglik(p0 - ei - ej)) / (4.0 * step[i] * step[j])
    try:
        cov = np.linalg.inv(-hess)
    except np.linalg.LinAlgError:
        return math.nan, math.nan
    d = np.diag(cov)
    return (float(np.sqrt(d[0])) if d[0] > 0 else math.nan, float(np.sqrt(d[1])) if d[1] > 0 else math.nan)


def weibull_table(df: pd.DataFrame, columns=WEIBULL_COLUMNS) -> pd.DataFrame:
    """One row per (eta, theta, strength): the Weibull fit of that strength over the replicates."""
    rows = []
    cols = [c for c in columns if c in df]
    if not df.empty:
        for (eta, theta), g in df.groupby(["eta", "theta"]):
            for c in cols:
                rows.append({"eta": float(eta), "theta": float(theta), "strength": c,
                             **weibull_fit(g[c], censored_mask(g, c))})
    return pd.DataFrame(rows, columns=["eta", "theta", "strength", "n", "n_censored", "modulus", "modulus_se",
                                       "modulus_lo", "modulus_hi", "scale", "scale_se", "scale_lo", "scale_hi"])
