"""Strength against the disc's size in cells, across studies: two size-effect laws fitted with intervals.

``size_effect(results_dirs, out_dir)`` (the command ``rockcd size-effect``)
reads finished sweeps of the same grid at different reference cell counts
and disc sizes (``configs/resolution_*.yaml``) and writes to ``out_dir``:

- ``size_points.csv``: per loading, (eta, theta), reference cell count and
  diameter: the mean of sigma_y and sigma_c over the seeds with its 95 %
  interval (rockcd.core.report.stats.mean_interval);
- ``size_effect.csv``: per loading, (eta, theta) and strength, the two laws
  fitted to the cases of every cell count at one diameter;
- ``size_effect.png`` / ``.pdf``: the points and the fitted laws.

The size is the number of cells across the diameter, n = sqrt(4 N / pi) for
N reference cells (the cell of an eta = 1 sample is a disc of the same area:
d / n is its diameter). Both laws are stated in n:

- **Bazant's size-effect law**, type 1 (failure at crack initiation, no
  notch; r = 1): sigma(n) = sigma_inf (1 + n_b / n). Linear in 1/n, fitted by
  least squares over the cases: sigma_inf is the strength of an infinitely
  fine disc, n_b the size (in cells across) at which the boundary layer
  doubles it (its interval unbounded where sigma_inf's holds 0).
- **Weibull's weakest link** in 2D: sigma(n) = sigma_1 (n / n_ref)^(-2/m), the
  cell count (n^2) the number of links; fitted as a line in log-log. m is the
  Weibull modulus the size effect implies (n_ref: the smallest n fitted); a
  strength that does not fall with size has no finite m (reported as inf).

The 95 % intervals come from resampling the cases (bootstrap, stratified by
cell count: each resample draws as many cases of each count as there are,
with replacement), BOOTSTRAP resamples with a fixed seed, percentile
intervals. A peak read at a cut-off (sigma_c_censored, a lower bound) is left
out of the fits and counted (``n_lower_bounds``). A fit needs values at
MIN_SIZES cell counts or more; with fewer its numbers are NaN.

The same two laws are fitted in d, the diameter, over discs of one cell size
(d / n the same: d = 1, 2, 4 m at 100, 400, 1,600 cells), where the sample
grows as a rock specimen does, grains and delta_c fixed: rows of series
``diameter`` in ``size_effect.csv`` (d_b in metres for n_b, d_ref for n_ref;
the rows of series ``cells`` hold the fits in n at the smallest d; ``sizes`` lists
the reference cell counts, or the diameter:cells pairs, a fit read), and
``size_effect_d.png``. Weibull's modulus is the same in both: at a fixed
cell size the cell count grows as d^2.

Discs of one cell count at several diameters (at fixed n: only d / delta_c
changes) are compared by ``size_ratio`` in ``size_effect.csv``: the mean
strength at the largest d over that at the smallest, with its bootstrap
interval, at the cell count whose diameters differ most.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from rockcd.core.report.load import load_results
from rockcd.core.report.stats import censored_mask, mean_interval

STRENGTHS = ("sigma_y_over_Cn", "sigma_c_over_Cn")
BOOTSTRAP = 1000
BOOTSTRAP_SEED = 12345
MIN_SIZES = 3          # cell counts a law is fitted over, at the least
CONFIDENCE = 0.95


def cells_across(n_ref_cells) -> np.ndarray:
    """n = sqrt(4 N / pi): the cells across the diameter of a disc of N reference cells."""
    return np.sqrt(4.0 * np.asarray(n_ref_cells, float) / math.pi)


# the settings the studies of one size-effect fit may differ in (besides the grid's own keys)
SIZE_KEYS = ("sample.n_cells", "sample.diameter", "loading.mode", "loading.velocity", "loading.force_rate")


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def read_studies(results_dirs) -> pd.DataFrame:
    """One row per readable case of the studies: mode, ref_cells, diameter, eta, theta, seed, the
    strengths and sigma_c_censored. ValueError when a study has no readable case, when two studies'
    base cases differ in a setting other than SIZE_KEYS (their strengths would not be one size series), or
    when two are of the same size and loading (e.g. one disc at two loading rates)."""
    frames, first, points = [], None, {}
    for d in results_dirs:
        res = load_results(d)
        if res.df.empty:
            raise ValueError(f"{d}: no readable case")
        base = res.base
        flat = {k: v for k, v in _flat(base.to_dict()).items()
                if k not in SIZE_KEYS and not k.startswith(("output.", "execution.")) and k not in res.grid_keys}
        if first is None:
            first = (d, flat)
        else:
            diff = sorted(k for k in set(flat) | set(first[1]) if flat.get(k) != first[1].get(k))
            if diff:
                k = diff[0]
                raise ValueError(f"{d} and {first[0]} are not one size series: they differ in {k} "
                                 f"({flat.get(k)!r} against {first[1].get(k)!r})"
                                 + (f" and {len(diff) - 1} more setting(s)" if len(diff) > 1 else ""))
        point = (base.loading.mode, base.sample.n_cells, base.sample.diameter)
        if point in points:
            raise ValueError(f"{d} and {points[point]} are the same size ({point[1]} cells, d = {point[2]:g} m, "
                             f"{point[0]} loading): one size series holds one study a size")
        points[point] = d
        df = res.df.copy()
        df["study"] = res.name
        df["mode"] = base.loading.mode
        df["ref_cells"] = base.sample.n_cells
        df["delta_c"] = base.material.delta_c or 2.0 * base.material.gamma / base.material.cn
        frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    df["n_across"] = cells_across(df["ref_cells"])
    return df


def size_points(df: pd.DataFrame) -> pd.DataFrame:
    """Per (mode, eta, theta, ref_cells, diameter): n, mean, 95 % half-width of each strength."""
    rows = []
    for key, g in df.groupby(["mode", "eta", "theta", "ref_cells", "diameter"]):
        row = dict(zip(("mode", "eta", "theta", "ref_cells", "diameter"), key))
        row["n_across"] = float(cells_across(row["ref_cells"]))
        for c in STRENGTHS:
            n, m, _, h = mean_interval(g[c])
            row.update({f"{c}_n": n, f"{c}_mean": m, f"{c}_ci": h,
                        f"{c}_lower_bounds": int(censored_mask(g, c).sum())})
        rows.append(row)
    return pd.DataFrame(rows)


def fit_bazant(n, sigma) -> tuple[float, float]:
    """(sigma_inf, n_b) of sigma = sigma_inf (1 + n_b / n), least squares in 1/n."""
    x = 1.0 / np.asarray(n, float)
    b, a = np.polyfit(x, np.asarray(sigma, float), 1)
    return float(a), float(b / a) if a != 0 else math.nan


def fit_weibull(n, sigma, n_ref: float) -> tuple[float, float]:
    """(sigma_1, slope) of log sigma = log sigma_1 + slope log(n / n_ref), least squares; the Weibull
    modulus is m = -2 / slope (:func:`modulus`)."""
    s, c = np.polyfit(np.log(np.asarray(n, float) / n_ref), np.log(np.asarray(sigma, float)), 1)
    return float(math.exp(c)), float(s)


def modulus(slope: float) -> float:
    """m = -2 / slope; inf when the strength does not fall with n (slope >= 0)."""
    return -2.0 / slope if slope < 0 else math.inf


def _interval(values) -> tuple[float, float]:
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return math.nan, math.nan
    q = 100 * (1 - CONFIDENCE) / 2
    return float(np.percentile(v, q)), float(np.percentile(v, 100 - q))


def fit_laws(n, sigma, resamples: int = BOOTSTRAP, seed: int = BOOTSTRAP_SEED) -> dict:
    """Both laws fitted to (n, sigma) pairs (finite sigma > 0), with stratified bootstrap intervals."""
    n = np.asarray(n, float)
    sigma = np.asarray(sigma, float)
    keep = np.isfinite(sigma) & (sigma > 0)
    n, sigma = n[keep], sigma[keep]
    out = {"n_cases": int(n.size), "n_sizes": int(np.unique(n).size)}
    names = ("sigma_inf", "n_b", "sigma_1", "slope")
    if out["n_sizes"] < MIN_SIZES:
        out.update({k: math.nan for k in (*names, "m", "n_ref")})
        out.update({f"{k}_{e}": math.nan for k in (*names, "m") for e in ("lo", "hi")})
        return out
    n_ref = float(n.min())
    out.update(dict(zip(names, (*fit_bazant(n, sigma), *fit_weibull(n, sigma, n_ref)))))
    out["n_ref"] = n_ref
    rng = np.random.default_rng(seed)
    strata = [np.flatnonzero(n == u) for u in np.unique(n)]
    boot = np.empty((resamples, len(names)))
    for k in range(resamples):
        idx = np.concatenate([rng.choice(st, size=st.size, replace=True) for st in strata])
        boot[k] = (*fit_bazant(n[idx], sigma[idx]), *fit_weibull(n[idx], sigma[idx], n_ref))
    for j, k in enumerate(names):
        out[f"{k}_lo"], out[f"{k}_hi"] = _interval(boot[:, j])
    # n_b = b / sigma_inf: where sigma_inf's interval holds 0 the resampled ratios change sign through
    # infinity, and no percentile of them bounds n_b
    if out["sigma_inf_lo"] <= 0.0 <= out["sigma_inf_hi"]:
        out["n_b_lo"], out["n_b_hi"] = -math.inf, math.inf
    # m falls as the slope steepens: its interval is the slope's, mapped
    out["m"] = modulus(out["slope"])
    out["m_lo"], out["m_hi"] = modulus(out["slope_lo"]), modulus(out["slope_hi"])
    return out


def size_ratio(d: np.ndarray, sigma: np.ndarray, resamples: int = BOOTSTRAP, seed: int = BOOTSTRAP_SEED) -> dict:
    """Mean sigma at the largest d over the mean at the smallest, with a bootstrap interval."""
    d, sigma = np.asarray(d, float), np.asarray(sigma, float)
    keep = np.isfinite(sigma)
    d, sigma = d[keep], sigma[keep]
    if np.unique(d).size < 2:
        return {"d_small": math.nan, "d_large": math.nan, "size_ratio": math.nan, "size_ratio_lo": math.nan,
                "size_ratio_hi": math.nan}
    small, large = sigma[d == d.min()], sigma[d == d.max()]
    rng = np.random.default_rng(seed)
    boot = [rng.choice(large, large.size).mean() / rng.choice(small, small.size).mean() for _ in range(resamples)]
    lo, hi = _interval(boot)
    return {"d_small": float(d.min()), "d_large": float(d.max()), "size_ratio": float(large.mean() / small.mean()),
            "size_ratio_lo": lo, "size_ratio_hi": hi}


def cell_size(df: pd.DataFrame) -> pd.Series:
    """d / n: the diameter of a cell of the disc's mean cell area, rounded so that equal sizes compare equal."""
    return (df["diameter"] / df["n_across"]).round(9)


def _diameter_series(g: pd.DataFrame) -> pd.DataFrame:
    """The cases of the cell size that the most diameters share (empty when no size has two)."""
    h = cell_size(g)
    per = g.groupby(h)["diameter"].nunique()
    if per.empty or per.max() < 2:
        return g.iloc[0:0]
    return g[h == per.idxmax()]


def size_fits(df: pd.DataFrame) -> pd.DataFrame:
    """Per (mode, eta, theta, strength): the laws over the cell counts at the smallest diameter (series
    'cells', with the size ratio at a cell count that has more than one diameter, if any), and over the
    diameters at one cell size (series 'diameter', where two or more diameters share one)."""
    rows = []
    for (mode, eta, theta), g in df.groupby(["mode", "eta", "theta"]):
        d0 = g["diameter"].min()
        at_d0 = g[g["diameter"] == d0]
        by_d = _diameter_series(g)
        for c in STRENGTHS:
            low = censored_mask(at_d0, c)
            row = {"mode": mode, "eta": eta, "theta": theta, "strength": c, "series": "cells", "diameter": d0,
                   "sizes": " ".join(f"{n:g}" for n in sorted(at_d0["ref_cells"].unique())),
                   "n_lower_bounds": int(low.sum())}
            row.update(fit_laws(at_d0["n_across"].to_numpy()[~low], at_d0[c].to_numpy()[~low]))
            span = g.groupby("ref_cells")["diameter"].agg(lambda d: d.max() / d.min())
            span = span[span > 1]
            if len(span):   # the cell count whose diameters differ most (the larger count on a tie)
                cells = max(span.index, key=lambda k: (span[k], k))
                sub = g[g["ref_cells"] == cells]
                sub = sub[~censored_mask(sub, c)]
                row["ratio_ref_cells"] = int(cells)
                row.update(size_ratio(sub["diameter"].to_numpy(), sub[c].to_numpy()))
            rows.append(row)
            if by_d.empty:
                continue
            low = censored_mask(by_d, c)
            row = {"mode": mode, "eta": eta, "theta": theta, "strength": c, "series": "diameter",
                   "cell_size": float(cell_size(by_d).iloc[0]),
                   "sizes": " ".join(f"{d:g}:{n:g}" for d, n in sorted(set(zip(by_d["diameter"], by_d["ref_cells"])))),
                   "n_lower_bounds": int(low.sum())}
            fit = fit_laws(by_d["diameter"].to_numpy()[~low], by_d[c].to_numpy()[~low])
            row.update({{"n_b": "d_b", "n_b_lo": "d_b_lo", "n_b_hi": "d_b_hi", "n_ref": "d_ref"}.get(k, k): v
                        for k, v in fit.items()})
            rows.append(row)
    return pd.DataFrame(rows)


def fig_size_effect(points: pd.DataFrame, fits: pd.DataFrame, series: str = "cells"):
    """Mean strength against size (log axes) per loading and strength, with both fitted laws: against the
    cells across at the smallest diameter (series 'cells'), or against d at one cell size ('diameter')."""
    from matplotlib import colormaps
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from rockcd.core.figures import new_figure

    x_col, b_col, ref_col = ("n_across", "n_b", "n_ref") if series == "cells" else ("diameter", "d_b", "d_ref")
    fits = fits[fits["series"] == series]
    modes = sorted(points["mode"].unique())
    fig = new_figure((5.0 * len(STRENGTHS), 3.8 * len(modes)))
    axes = np.atleast_2d(fig.subplots(len(modes), len(STRENGTHS), squeeze=False))
    groups = sorted({(e, t) for e, t in zip(points["eta"], points["theta"])})
    cmap = colormaps["tab10"]
    for i, mode in enumerate(modes):
        for j, c in enumerate(STRENGTHS):
            ax = axes[i, j]
            for k, (eta, theta) in enumerate(groups):
                p = points[(points["mode"] == mode) & (points["eta"] == eta) & (points["theta"] == theta)]
                if series == "cells":
                    p = p[p["diameter"] == p["diameter"].min()]
                else:
                    p = _diameter_series(p)
                p = p.sort_values(x_col)
                if p.empty:
                    continue
                color = cmap(k % 10)
                ax.errorbar(p[x_col], p[f"{c}_mean"], yerr=p[f"{c}_ci"].fillna(0.0), fmt="o", color=color,
                            ms=3, capsize=2, label=f"η = {eta:g}, θ = {theta:g}°")
                f = fits[(fits["mode"] == mode) & (fits["eta"] == eta) & (fits["theta"] == theta)
                         & (fits["strength"] == c)]
                if len(f) and math.isfinite(f["sigma_inf"].iloc[0]):
                    r = f.iloc[0]
                    x = np.geomspace(p[x_col].min(), p[x_col].max(), 50)
                    ax.plot(x, r["sigma_inf"] * (1 + r[b_col] / x), "-", color=color, lw=0.8)
                    ax.plot(x, r["sigma_1"] * (x / r[ref_col]) ** r["slope"], ":", color=color, lw=0.8)
            ax.set_xscale("log")
            ax.set_yscale("log")   # both laws' power-law tails are lines; the layered discs' 90° points span decades
            sizes = sorted(points.loc[points["mode"] == mode, x_col].unique())
            if series == "diameter" or len(sizes) <= 8:
                ax.set_xticks(sizes)
                ax.xaxis.set_major_formatter(ScalarFormatter())
                ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel("cells across the diameter, n = √(4N/π)" if series == "cells"
                          else "diameter d [m], at one cell size")
            ax.set_ylabel(("σ_y" if c.startswith("sigma_y") else "σ_c") + " / C_n")
            ax.set_title(f"{mode} loading: {'yield' if c.startswith('sigma_y') else 'peak'} strength "
                         "(solid: Bažant, dotted: Weibull)", fontsize=8)
            ax.legend(fontsize=6, ncol=2)
    return fig


SIZE_COLUMNS = ("study", "mode", "ref_cells", "diameter", "eta", "theta", "seed") + STRENGTHS + ("sigma_c_censored",)


def write_size_effect(df: pd.DataFrame, out_dir) -> dict:
    """Write size_points.csv, size_effect.csv and size_effect.png/.pdf to out_dir from one row per case
    (SIZE_COLUMNS: read_studies' frame, or the same columns saved from it); returns their paths."""
    from rockcd.core.report.make import _csv, _save

    missing = [c for c in SIZE_COLUMNS if c not in df]
    if missing:
        raise ValueError(f"the cases lack the column(s) {', '.join(missing)}")
    per_size = df.groupby(["mode", "ref_cells", "diameter"])["study"].unique()
    for (mode, cells, d), studies in per_size.items():
        if len(studies) > 1:
            raise ValueError(f"{' and '.join(map(str, studies))} are the same size ({cells:g} cells, d = {d:g} m, "
                             f"{mode} loading): one size series holds one study a size")
    df = df.assign(n_across=cells_across(df["ref_cells"]))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    points, fits = size_points(df), size_fits(df)
    _csv(points, out / "size_points.csv")
    _csv(fits, out / "size_effect.csv")
    written = {"points": out / "size_points.csv", "fits": out / "size_effect.csv",
               "figure": _save(fig_size_effect(points, fits), out, "size_effect")}
    if (fits["series"] == "diameter").any():
        written["figure_d"] = _save(fig_size_effect(points, fits, "diameter"), out, "size_effect_d")
    return written


def size_effect(results_dirs, out_dir) -> dict:
    """Write size_points.csv, size_effect.csv and size_effect.png/.pdf to out_dir; returns their paths."""
    return write_size_effect(read_studies(results_dirs), out_dir)
