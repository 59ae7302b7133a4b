"""The paper's figures, drawn from the cases of a results directory (matplotlib, no pyplot).

Each ``fig_*`` returns (Figure, notes). The samples figure shows the samples
of the sweep's cases; an eta without a case is left out and said so (the
report reads samples, it does not generate them).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from rockcd.core.case_io import CaseFile
from rockcd.core.figures import new_figure
from rockcd.core.report.load import Results
from rockcd.core.sample.plot import samples_grid_figure
from rockcd.core.report.findings import _is
from rockcd.core.viz import SHEAR_COLOR, TRACTION_COLOR, draw_failure

SAMPLE_ETAS = (1, 2, 3, 4, 5, 6)
PATTERN_WANTS = [(2.0, 0.0), (2.0, 30.0), (2.0, 60.0), (2.0, 90.0)]
ENERGY_WANTS = [(1.0, 0.0), (3.0, 0.0), (6.0, 0.0)]
FIGURES = ("samples", "strength", "replicates", "failure_patterns", "energy_evolution", "energy_totals",
           "coordination")


# ---------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------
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
    """eta = 1..6 side by side: the sample of a case of each eta (an eta without a case is left out)."""
    df, notes, samples, source = res.df, [], [], []
    for e in SAMPLE_ETAS:
        rows = df[_is(df["eta"], float(e))] if len(df) else df
        if not len(rows):
            notes.append(f"η = {e}: no case in the data")
            continue
        row, _ = _nearest(rows, float(e), 0.0)
        try:
            with CaseFile(res.path(row["case_id"])) as cf:
                got = cf.sample()
        except Exception as exc:  # noqa: BLE001 - one unreadable sample must not sink the report
            notes.append(f"η = {e}: could not read the sample of {row['case_id']} ({exc})")
            continue
        if abs(float(row["theta"])) > 0:
            got = got.rotated(-float(row["theta"]))
        samples.append(got)
        source.append(f"η = {e}: case {row['case_id']}")
    if not samples:
        fig = new_figure((6, 2.5))
        _no_data(fig.add_subplot(), "no sample available")
        return fig, notes + source
    fig = samples_grid_figure(samples, ncols=len(samples))
    return fig, source + notes


def _interval_panel(ax, iv: pd.DataFrame, col: str, colors, label: str):
    """mean of col per (eta, theta) against theta, one line per eta, with the 95 % interval as error bars."""
    has_err = False
    if f"{col}_mean" not in iv or not np.isfinite(iv[f"{col}_mean"].to_numpy(float)).any():
        _no_data(ax, f"no {label}")
        return False
    for e, g in iv.groupby("eta"):
        g = g.sort_values("theta")
        yerr = g[f"{col}_ci"].to_numpy(float)
        err = np.isfinite(yerr).any()
        has_err |= bool(err)
        ax.errorbar(g["theta"], g[f"{col}_mean"], yerr=np.nan_to_num(yerr) if err else None,
                    marker="o", ms=4, capsize=3, color=colors[e], label=f"η = {e:g}")
        if f"{col}_censored" in g:       # means that are lower bounds (peaks read at a cut-off): open triangles
            b = g[g[f"{col}_censored"].fillna(0) > 0]
            ax.plot(b["theta"], b[f"{col}_mean"], ls="none", marker="^", ms=9, mfc="none", color=colors[e])
    ax.set_xlabel("θ [°]")
    ax.set_ylabel(label)
    ax.set_xlim(-3, 93)
    ax.set_xticks([0, 15, 30, 45, 60, 75, 90])
    lo = iv[f"{col}_lo"].where(iv[f"{col}_lo"] > 0, iv[f"{col}_mean"]).to_numpy(float)
    hi = iv[f"{col}_hi"].fillna(iv[f"{col}_mean"]).to_numpy(float)
    if np.isfinite(lo).any() and np.nanmin(lo) > 0 and np.nanmax(hi) / np.nanmin(lo) > 8.0:
        ax.set_yscale("log")          # strengths spanning more than a decade: the low ones stay readable
    return has_err


def _interval_note(iv: pd.DataFrame, col: str, has_err: bool) -> str:
    n = iv[f"{col}_n"].to_numpy(int) if f"{col}_n" in iv else np.zeros(0, int)
    if not has_err or not len(n):
        return "one replicate per point: no error bars"
    return f"error bars: 95 % t interval of the mean over {n.min()}–{n.max()} replicates (sample seeds)"


def _two_panels(size, empty: bool, sharey: bool = True):
    """A figure of two side-by-side panels (sharing y unless told not to); both say "no data" when there is none."""
    fig = new_figure(size)
    a1, a2 = fig.subplots(1, 2, sharey=sharey)
    if empty:
        _no_data(a1)
        _no_data(a2)
    return fig, a1, a2


def fig_strength(df: pd.DataFrame, iv: pd.DataFrame):
    """Yield strength sigma_y and peak strength sigma_c against theta, side by side, with 95 % intervals."""
    fig, a1, a2 = _two_panels((10.0, 4.2), iv.empty)
    if iv.empty:
        return fig, []
    colors = _eta_colors(iv["eta"].unique())
    e1 = _interval_panel(a1, iv, "sigma_y_over_Cn", colors, "σ_y / C_n (yield: first flow)")
    e2 = _interval_panel(a2, iv, "sigma_c_over_Cn", colors, "σ_c / C_n (peak)")
    if "log" in (a1.get_yscale(), a2.get_yscale()):
        a1.set_yscale("log")
        a2.set_yscale("log")
    for ax, t in ((a1, "yield strength σ_y"), (a2, "peak strength σ_c")):
        ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
        ax.set_title(t, fontsize=10)
    a2.yaxis.set_tick_params(labelleft=True)
    a2.legend(fontsize=8, ncols=2)
    notes = [_interval_note(iv, "sigma_c_over_Cn", e1 or e2)]
    k = int(iv["sigma_c_over_Cn_censored"].fillna(0).gt(0).sum()) if "sigma_c_over_Cn_censored" in iv else 0
    if k:
        notes.append(f"open triangles: {k} (η, θ) points whose mean σ_c is a lower bound (some peaks read at a "
                     "cut-off, the load still rising)")
    return fig, notes


def fig_replicates(df: pd.DataFrame, iv: pd.DataFrame):
    """E_c/(2 gamma d) and Z* against theta with 95 % intervals over the replicates."""
    fig, a1, a2 = _two_panels((10.0, 4.0), iv.empty, sharey=False)   # two quantities: each its own y axis
    if iv.empty:
        return fig, []
    colors = _eta_colors(iv["eta"].unique())
    e1 = _interval_panel(a1, iv, "Ec_over_2gamma_d", colors, "E_c / (2γd)")
    _interval_panel(a2, iv, "Z_star", colors, "Z* (at F_c)")
    a2.legend(fontsize=8, ncols=2)
    return fig, [_interval_note(iv, "Ec_over_2gamma_d", e1)]


def _draw_failure(cf, ax):
    """The failure pattern of a case (rockcd.core.viz.draw_failure), without its per-panel legend."""
    draw_failure(cf, ax, which="end", legend=False)


def fig_failure_patterns(res: Results):
    picks, notes = _pick(res.df, PATTERN_WANTS)
    n = max(1, len(picks))
    fig = new_figure((3.2 * n, 3.9))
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

    fig.legend(handles=[Line2D([], [], color=TRACTION_COLOR, lw=2, label="broken in traction"),
                        Line2D([], [], color=SHEAR_COLOR, lw=2, label="broken in shear")],
               loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    notes.append("each broken bond point draws its half of the shared edge, at the end of the run")
    return fig, notes


def fig_energy_evolution(res: Results):
    picks, notes = _pick(res.df, ENERGY_WANTS)
    fig = new_figure((6.4, 4.4))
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
    fig, a1, a2 = _two_panels((9.0, 3.8), df.empty)
    if df.empty:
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
    fig = new_figure((6.4, 4.4))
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


