"""The markdown tables of docs/paper_study.md ("Replicates", "Verdicts on both strengths") from a
replicate study's report: verdicts on sigma_y and sigma_c side by side, the means with their 95 %
intervals, and the Weibull fits.

    rockcd sweep configs/paper_replicates.yaml && rockcd report results/paper_replicates
    python benchmarks/replicate_tables.py results/paper_replicates
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--pivot", action="store_true",
                    help="the intervals and Weibull moduli as theta x eta tables (for a full study)")
    args = ap.parse_args()
    rep = Path(args.results) / "report"
    fj = json.loads((rep / "findings.json").read_text())
    print(f"{fj['n_read']} of {fj['n_expected']} cases read\n")
    print("| # | on σ_y (yield) | the numbers (yield) | on σ_c (peak) | the numbers (peak) |")
    print("|---|---|---|---|---|")
    for fy, fc in zip(fj["findings_yield"], fj["findings"]):
        def cell(f):
            text = "; ".join(f"{p['check']}: {'✔' if p['passed'] else ('✘' if p['passed'] is False else '?')} "
                             f"{p['value']}" for p in f["parts"]) or f["value"]
            return text.replace("|", "\\|")
        print(f"| {fc['number']} | **{fy['verdict']}** | {cell(fy)} | **{fc['verdict']}** | {cell(fc)} |")
    iv = pd.read_csv(rep / "intervals.csv")
    if args.pivot:
        _pivots(iv, pd.read_csv(rep / "weibull.csv"))
        return
    print("\n| η | θ | n | σ_y/C_n | σ_c/C_n | E_c/2γd | Z* |")
    print("|---|---|---|---|---|---|---|")
    for r in iv.itertuples():
        def m(c):
            mean, ci = getattr(r, f"{c}_mean"), getattr(r, f"{c}_ci")
            return f"{mean:.3f} ± {ci:.3f}" if pd.notna(ci) else f"{mean:.3f}"
        print(f"| {r.eta:g} | {r.theta:g} | {r.sigma_c_over_Cn_n} | {m('sigma_y_over_Cn')} | {m('sigma_c_over_Cn')} | "
              f"{m('Ec_over_2gamma_d')} | {m('Z_star')} |")
    wb = pd.read_csv(rep / "weibull.csv").dropna(subset=["modulus"])
    print("\n| η | θ | n (σ_y, σ_c) | σ_y: modulus m [95 %] | σ_y: scale σ_0/C_n [95 %] | σ_c: modulus m [95 %] | "
          "σ_c: scale σ_0/C_n [95 %] |")
    print("|---|---|---|---|---|---|---|")
    for (eta, theta), g in wb.groupby(["eta", "theta"]):
        cells, ns = [], []
        for col in ("sigma_y_over_Cn", "sigma_c_over_Cn"):
            w = g[g["strength"] == col]
            if w.empty:
                cells += ["-", "-"]
                continue
            w = w.iloc[0]
            ns.append(str(int(w.n)))
            cells += [f"{w.modulus:.1f} [{w.modulus_lo:.1f}, {w.modulus_hi:.1f}]",
                      f"{w.scale:.3f} [{w.scale_lo:.3f}, {w.scale_hi:.3f}]"]
        print(f"| {eta:g} | {theta:g} | {', '.join(ns)} | " + " | ".join(cells) + " |")


def _pivot(title: str, table: pd.DataFrame, etas, cell) -> None:
    """One θ × η markdown table: cell(row of (θ, η)) or "-" where the point is missing."""
    print(f"\n{title}\n")
    print("| θ \\ η | " + " | ".join(f"{e:g}" for e in etas) + " |")
    print("|---|" + "---|" * len(etas))
    for theta, g in table.groupby("theta"):
        g = g.set_index("eta")
        print(f"| {theta:g} | " + " | ".join(cell(g.loc[e]) if e in g.index else "-" for e in etas) + " |")


def _interval_cell(col):
    def cell(r):
        m, h = r[f"{col}_mean"], r[f"{col}_ci"]
        return f"{m:.2f} ± {h:.2f}" if pd.notna(h) else (f"{m:.2f}" if pd.notna(m) else "-")
    return cell


def _modulus_cell(r):
    return f"{r['modulus']:.0f} [{r['modulus_lo']:.0f}, {r['modulus_hi']:.0f}]" if pd.notna(r["modulus"]) else "-"


def _pivots(iv: pd.DataFrame, wb: pd.DataFrame) -> None:
    etas = sorted(iv["eta"].unique())
    for col, name in (("sigma_y_over_Cn", "σ_y/C_n"), ("sigma_c_over_Cn", "σ_c/C_n"),
                      ("Ec_over_2gamma_d", "E_c/2γd"), ("Z_star", "Z*")):
        _pivot(f"{name}, mean ± 95 % interval over the seeds", iv, etas, _interval_cell(col))
    for col, name in (("sigma_y_over_Cn", "σ_y"), ("sigma_c_over_Cn", "σ_c")):
        _pivot(f"Weibull modulus m of {name} [95 % interval]", wb[wb["strength"] == col], etas, _modulus_cell)

if __name__ == "__main__":
    main()
