"""The disc size study (docs/paper_study.md, "The disc size"): sigma_y, sigma_c, E_c/2gd, the share of
energy consumed before t_c and the travel at the peak against delta_c / d, from the results of
configs/disc_size.yaml.

    rockcd sweep configs/disc_size.yaml --n-jobs 2
    python benchmarks/disc_size.py results/disc_size [--png docs/figures/disc_size.png]

Prints the markdown table and writes the figure.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from rockcd.core.figures import new_figure
from rockcd.core.report.findings import _energy_shares
from rockcd.core.report.load import load_results

ROOT = Path(__file__).resolve().parents[1]


def _delta_c(path) -> float:
    """The debonding distance a stored case ran with (material.delta_c, or 2 gamma / C_n when null)."""
    from rockcd.core.case_io import CaseFile

    with CaseFile(path) as cf:
        m = cf.config["material"]
    return float(m["delta_c"]) if m.get("delta_c") is not None else 2.0 * float(m["gamma"]) / float(m["cn"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--png", default=str(ROOT / "docs" / "figures" / "disc_size.png"))
    args = ap.parse_args()
    res = load_results(args.results)
    df = _energy_shares(res.df)
    if df.empty:
        raise SystemExit(f"{args.results}: no readable case")
    for p in res.problems:
        print(f"left out: {p['case_id']}: {p['problem']}")
    df["delta_c"] = [_delta_c(res.path(c)) for c in df["case_id"]]
    df["dc_over_d"] = df["delta_c"] / df["diameter"]
    df["cell"] = np.sqrt(math.pi * df["diameter"] ** 2 / 4.0 / df["n_cells"])
    df["dc_over_cell"] = df["delta_c"] / df["cell"]
    df["travel_c_over_d"] = df["disp_c"] / df["diameter"]
    df["travel_c_over_dc"] = df["disp_c"] / df["delta_c"]
    df = df.sort_values(["eta", "diameter"])
    print("| η, θ | d [m] | δ_c/d | δ_c/cell | σ_y/C_n | σ_c/C_n | σ_c/σ_y | E_c/2γd | share of E_c before t_c "
          "| travel at F_c / d | travel at F_c / δ_c | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in df.itertuples():
        print(f"| {r.eta:g}, {r.theta:g}° | {r.diameter:g} | {r.dc_over_d:.4f} | {r.dc_over_cell:.2f} | "
              f"{r.sigma_y_over_Cn:.3f} | {r.sigma_c_over_Cn:.3f} | {r.sigma_c_over_Cn / r.sigma_y_over_Cn:.2f} | "
              f"{r.Ec_over_2gamma_d:.2f} | {r.share_before_tc:.0%} | {r.travel_c_over_d:.4f} | "
              f"{r.travel_c_over_dc:.2f} | {str(r.flags).replace(';', ', ') if isinstance(r.flags, str) and r.flags else '-'} |")
    fig = new_figure((10.5, 3.6))
    axes = fig.subplots(1, 3)
    colors = ("tab:blue", "tab:red", "tab:green", "tab:purple")
    for k, ((eta, theta), g) in enumerate(df.groupby(["eta", "theta"])):
        c = colors[k % len(colors)]
        lab = f"η = {eta:g}, θ = {theta:g}°"
        x = g["dc_over_d"]
        axes[0].plot(x, g["sigma_y_over_Cn"], "o--", color=c, label=f"σ_y (yield), {lab}")
        axes[0].plot(x, g["sigma_c_over_Cn"], "s-", color=c, label=f"σ_c (peak), {lab}")
        axes[1].plot(x, g["Ec_over_2gamma_d"], "o-", color=c, label=f"E_c/2γd, {lab}")
        axes[1].plot(x, g["share_before_tc"], "s:", color=c, label=f"share of E_c before t_c, {lab}")
        axes[2].plot(x, g["travel_c_over_d"], "o-", color=c, label=lab)
    axes[0].set_ylabel("σ / C_n")
    axes[1].set_ylabel("E_c / 2γd;  share of E_c before t_c")
    axes[2].set_ylabel("platen travel at F_c / d")
    ticks = sorted(df["dc_over_d"].unique())
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xticks(ticks, [f"{t:.3g}" for t in ticks])
        ax.minorticks_off()
        ax.set_xlabel("δ_c / d  (d = 4 … 0.25 m)")
        ax.legend(fontsize=6)
    axes[2].set_yscale("log")
    fig.suptitle("Disc size d = 0.25 … 4 m at fixed C_n, γ (δ_c = 10 mm) and 400 reference cells", fontsize=9)
    Path(args.png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.png, dpi=120)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
