"""The report's index.html: findings, figures (embedded) and tables in one self-contained page."""

from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path
from typing import Any

import pandas as pd

from rockcd.core.flags import flag_text
from rockcd.core.report.figures import FIGURES
from rockcd.core.report.findings import (BOOTSTRAP, NOT_ENOUGH, NOT_SUPPORTED, SURE, SUPPORTED, UNDECIDED, Finding,
                                         spread_texts, strength_view)
from rockcd.core.report.load import Results
from rockcd.core.report.robust import near_miss_mask, offset_moved_mask
from rockcd.core.report.tables import TABLES
from rockcd.core.check import MOVED
from rockcd.core.near_miss import MARGIN
from rockcd.core.yield_offset import DEFAULT_SHARE

# ---------------------------------------------------------------------------
# HTML
# ---------------------------------------------------------------------------
_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1,h2,h3{line-height:1.2} table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}
td,th{border:1px solid #ccc;padding:3px 6px;text-align:right} th{background:#f3f3f3}
td.l,th.l{text-align:left} .supported{background:#d9f2d9} .not-supported{background:#f8d7d7}
.not-enough-data{background:#eee} .undecided{background:#fdf0c8} img{max-width:100%;border:1px solid #eee} .note{color:#555;font-size:0.9em}
figure{margin:1.5em 0} figcaption{font-size:0.9em;color:#444} code{background:#f5f5f5;padding:0 3px}
"""


def _e(x: Any) -> str:
    return html.escape(str(x))


def _df_html(df: pd.DataFrame, max_rows: int | None = None) -> str:
    if df.empty:
        return "<p class='note'>(empty)</p>"
    d = df if max_rows is None else df.head(max_rows)
    return d.to_html(index=False, border=0, float_format=lambda v: f"{v:.4g}", na_rep="", escape=True)


def _bound(mean: float, censored) -> str:
    """A mean strength as shown: '≥ x' when some of its values are lower bounds."""
    if pd.isna(mean):
        return ""
    return f"≥ {mean:.4g}" if pd.notna(censored) and censored > 0 else f"{mean:.4g}"


def _support_html(f: Finding) -> str:
    """The bootstrap support of a verdict, or nothing when the cases were not resampled."""
    if f.support is None:
        return ""
    own = f" (the data: {_e(f.data_verdict)})" if f.data_verdict and f.data_verdict != f.verdict else ""
    return f"<br><span class='note'>supported in {f.support:.0%} of the resamples{own}</span>"


def _parts_html(f: Finding) -> str:
    return "<br>".join(
        f"{_e(lbl)}: <b>{'✔' if ok else ('✘' if ok is False else '?')}</b> {_e(txt)}" for lbl, ok, txt in f.parts) \
        or _e(f.value)


def _readings_html(readings: dict, strength: str, number: int, verdict: str) -> str:
    """The verdict again under each reading of this strength (rockcd.core.report.robust), bold where it differs."""
    parts = []
    for r in readings.values():
        f = r["findings"].get(number)
        if r["strength"] != strength or f is None:
            continue
        text = f"{r['label']}: {f.verdict}" + (f" ({f.support:.0%})" if f.support is not None else "")
        parts.append(f"<b>{_e(text)}</b>" if f.verdict != verdict else _e(text))
    return ("<br><span class='note'>" + "; ".join(parts) + "</span>") if parts else ""


def _findings_html(both: dict, df: pd.DataFrame, n_cases: int, n_flagged: int, readings: dict | None = None) -> str:
    peak, yld = both["peak"], both["yield"]
    readings = readings or {}
    rows = []
    spreads = {s: spread_texts(strength_view(df, s)) for s in ("peak", "yield")}   # once, not per finding
    for fp, fy in zip(peak, yld):
        cp, cy = fp.verdict.replace(" ", "-"), fy.verdict.replace(" ", "-")
        spread = spreads["peak"][fp.number]
        spread_y = spreads["yield"][fy.number].replace(
            "sigma_c_over_Cn", "sigma_y_over_Cn").replace("Z_star", "Z_y").replace("share_before_tc", "share_before_ty")
        rows.append(f"<tr><td>{fp.number}</td><td class='l'><b>Finding {fp.number}.</b> {_e(fp.claim)}</td>"
                    f"<td class='l {cy}'><b>{_e(fy.verdict)}</b>{_support_html(fy)}"
                    f"{_readings_html(readings, 'yield', fy.number, fy.verdict)}</td><td class='l'>{_parts_html(fy)}"
                    f"<br><span class='note'>spread: {_e(spread_y)}</span></td>"
                    f"<td class='l {cp}'><b>{_e(fp.verdict)}</b>{_support_html(fp)}"
                    f"{_readings_html(readings, 'peak', fp.number, fp.verdict)}</td><td class='l'>{_parts_html(fp)}"
                    + (f"<br><b>{_e(fp.censored_text)}</b>" if fp.censored_text else "")
                    + f"<br><span class='note'>spread: {_e(spread)}</span></td>"
                    f"<td class='l note'>{_e(fp.rule)}</td></tr>")

    def count(fs):
        c = {v: sum(f.verdict == v for f in fs) for v in (SUPPORTED, NOT_SUPPORTED, UNDECIDED, NOT_ENOUGH)}
        return (f"{c[SUPPORTED]} supported, {c[NOT_SUPPORTED]} not supported, {c[UNDECIDED]} undecided, "
                f"{c[NOT_ENOUGH]} not enough data")

    head = (f"<p>From the {n_cases} readable cases ({n_flagged} of them flagged, included). "
            f"On the yield strength σ_y: {count(yld)}; on the peak strength σ_c: {count(peak)}. "
            "Each verdict comes from one rule on the per-case table (means over replicates), with the threshold in "
            "the last column; the yield column applies the same rule to the yield point's σ_y, Z and energies in "
            "place of the peak's (docs/sweeps.md). ✔ passed, ✘ failed, ? could not be decided from these data. A "
            "finding is supported when every check passes, not supported when one fails. With replicates, the "
            f"sample seeds are resampled {BOOTSTRAP} times (a bootstrap within each (η, θ) point) and the verdict "
            f"stands only where at least {SURE:.0%} of the resamples agree with it; else it is undecided (the data's "
            "own verdict and the support are given). Beside each verdict: the 95 % interval of the deciding "
            "quantity's mean over the replicates. Under each verdict, in grey, the verdict again with the rule that "
            "read the strength moved: σ_y at 0.85 and 1.15 × the yield offset, σ_c with each near miss of the "
            "collapse rule read as the collapse (bold where the verdict changes: it depends on that rule, not only "
            "on the samples; docs/paper_study.md).</p>")
    return (head + "<table><tr><th>#</th><th class='l'>finding (docs/model.md §6)</th><th class='l'>on σ_y</th>"
            "<th class='l'>the numbers (yield)</th><th class='l'>on σ_c</th><th class='l'>the numbers (peak)</th>"
            "<th class='l'>rule and threshold</th></tr>" + "".join(rows) + "</table>")


_CAPTIONS = {
    "samples": "The samples, η = 1..6 (colour: per-cell aspect ratio; titles: target η, measured mean η, cells).",
    "strength": "Yield strength σ_y/C_n (left) and peak strength σ_c/C_n (right) against θ, one line per η "
                "(dashed: C_n).",
    "replicates": "E_c/(2γd) and Z* (at F_c) against θ, one line per η, mean over the replicates.",
    "failure_patterns": "Failure patterns of η = 2 at θ = 0, 30, 60, 90°.",
    "energy_evolution": "E_n(t) and E_t(t) / 2γd against t/t_c for η = 1, 3, 6 at θ = 0.",
    "energy_totals": "Total E_n and E_t / 2γd against θ for each η.",
    "coordination": "Coordination Z* at the peak load against η, one line per θ.",
}


def offset_moved(df: pd.DataFrame) -> int:
    """Cases whose sigma_y moves by more than MOVED, or is lost, at the probe offsets (report/load.py)."""
    return int(offset_moved_mask(df).sum())


def near_missed(df: pd.DataFrame) -> int:
    """Cases whose sigma_c a near miss of the collapse rule would read more than MOVED lower (report/load.py)."""
    return int(near_miss_mask(df).sum())


def page(res: Results, both: dict, figs: dict, tables: dict, report_dir: Path, readings: dict | None = None) -> str:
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
    moved = offset_moved(df)
    if moved:
        out.append(f"<p class='note'><b>σ_y of {moved} of the {len(df)} cases depends on the yield offset</b>: "
                   f"read again at {1 - DEFAULT_SHARE:g} and {1 + DEFAULT_SHARE:g} × the offset, σ_y moves by more "
                   f"than {MOVED:.0%} or the rule finds no yield point (the curve climbs in steps, or the "
                   "collapse comes within that travel). Columns sigma_y_offset_spread and sigma_y_offset_lost of "
                   "strength.csv; <code>rockcd check</code> case by case (docs/run.md, 'Two strengths').</p>")
    near = near_missed(df)
    if near:
        out.append(f"<p class='note'><b>σ_c of {near} of the {len(df)} cases rests on a near miss of the collapse "
                   f"rule</b>: before the collapse the reaction fell to within {MARGIN:.0%} of the rule's line "
                   f"(70 % of its peak) and recovered, and a collapse declared there would read σ_c more than "
                   f"{MOVED:.0%} lower; another tolerance or contact order can move such a σ_c that far. Column "
                   "sigma_c_near_miss of strength.csv; <code>rockcd check</code> case by case (docs/run.md, "
                   "'Failure').</p>")
    out.append("<h2 id='findings'>Findings of the paper (docs/model.md §6)</h2>")
    out.append(_findings_html(both, df, len(df), n_flagged, readings or {}))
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
        cells = sm.assign(text=[_bound(m, k) for m, k in zip(sm["sigma_c_over_Cn_mean"], sm["censored"])])
        piv = cells.pivot(index="eta", columns="theta", values="text")
        piv.columns = [f"θ={c:g}°" for c in piv.columns]
        piv = piv.reset_index().rename(columns={"eta": "η"})
        out.append("<h3>σ_c/C_n, mean over replicates (η × θ)</h3><p class='note'>≥: a lower bound, some of the "
                   "point's peaks were read at a cut-off (flag travel_limit or no_failure), the load still rising."
                   "</p>" + _df_html(piv))
    iv = tables["intervals"]
    if not iv.empty:
        show = iv[["eta", "theta"]].copy()
        for c, lab in (("sigma_y_over_Cn", "σ_y/C_n"), ("sigma_c_over_Cn", "σ_c/C_n"),
                       ("Ec_over_2gamma_d", "E_c/2γd"), ("Z_star", "Z*")):
            if f"{c}_mean" in iv:
                cens = iv[f"{c}_censored"] if f"{c}_censored" in iv else pd.Series(0, index=iv.index)
                show[lab] = [(f"≥ {m:.3f} ({int(k)} lower bounds)" if k else
                              f"{m:.3f} ± {h:.3f}" if pd.notna(h) else f"{m:.3f}")
                             for m, h, k in zip(iv[f"{c}_mean"], iv[f"{c}_ci"], cens.fillna(0))]
        if "sigma_c_over_Cn_n" in iv:
            show["n"] = iv["sigma_c_over_Cn_n"]
        out.append("<h3>Mean ± 95 % interval over the replicates (η, θ)</h3>" + _df_html(show))
    wb = tables["weibull"]
    if not wb.empty and wb["modulus"].notna().any():
        w = wb.dropna(subset=["modulus"])
        show = pd.DataFrame({"η": w["eta"], "θ": w["theta"], "strength": w["strength"], "n": w["n"],
                             "of them lower bounds": w["n_censored"],
                             "modulus m": [f"{m:.3g} [{a:.3g}, {b:.3g}]" for m, a, b in
                                           zip(w["modulus"], w["modulus_lo"], w["modulus_hi"])],
                             "scale σ_0/C_n": [f"{m:.3g} [{a:.3g}, {b:.3g}]" for m, a, b in
                                               zip(w["scale"], w["scale_lo"], w["scale_hi"])]})
        out.append("<h3>Weibull fits of the strength per (η, θ): modulus and scale with 95 % intervals</h3>"
                   "<p class='note'>Maximum likelihood (scipy.stats.weibull_min, location 0); intervals ± 1.96 "
                   "asymptotic standard errors. With few replicates the fitted modulus is biased high (about "
                   "×1.4 at n = 5; docs/sweeps.md). Peaks read at a cut-off enter as right-censored values "
                   "(lower bounds), their standard errors from the observed information.</p>" + _df_html(show))
    for name in (*TABLES, "cracks", "intervals", "weibull"):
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
        fl = df[df["flags"].fillna("") != ""]
        out.append("<table><tr><th class='l'>case</th><th class='l'>flags</th></tr>" + "".join(
            f"<tr><td class='l'>{_e(r.case_id)}</td><td class='l'>"
            + "; ".join(_e(f"{f}: {flag_text(f)}") for f in str(r.flags).split(";")) + "</td></tr>"
            for r in fl.itertuples()) + "</table>")
    out.append("<p class='note'>Generated by <code>rockcd report</code>; the rules are in rockcd/core/report/findings.py "
               "and docs/sweeps.md.</p></body></html>")
    return "\n".join(out)


