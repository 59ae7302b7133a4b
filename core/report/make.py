"""``make_report(results_dir)``: the whole report of a sweep written to ``results_dir/report/``."""

from __future__ import annotations

import warnings
from pathlib import Path

import pandas as pd

from rockcd.core.figures import save_figure
from rockcd.core.files import atomic_write_text, json_text
from rockcd.core.report.figures import (fig_coordination, fig_energy_evolution, fig_energy_totals,
                                        fig_failure_patterns, fig_replicates, fig_samples, fig_strength)
from rockcd.core.report.findings import evaluate
from rockcd.core.report.robust import judge_readings
from rockcd.core.report.html import page
from rockcd.core.report.load import load_results
from rockcd.core.report.tables import tables as make_tables

# ---------------------------------------------------------------------------
# The report
# ---------------------------------------------------------------------------
def _save(fig, report_dir: Path, name: str) -> Path:
    png = report_dir / f"{name}.png"
    with warnings.catch_warnings():
        # cosmetic: a crowded panel (long legends) only loses the automatic layout
        warnings.filterwarnings("ignore", message="constrained_layout not applied", category=UserWarning)
        save_figure(fig, png, dpi=120)
        save_figure(fig, report_dir / f"{name}.pdf")
    return png


def _csv(df: pd.DataFrame, path: Path) -> None:
    atomic_write_text(path, df.to_csv(index=False, float_format="%.10g", lineterminator="\n"))


def make_report(results_dir: str | Path) -> Path:
    """Write results_dir/report/ (tables, figures, findings.json, index.html); returns the index.html path."""
    res = load_results(results_dir)
    report_dir = res.results_dir / "report"
    report_dir.mkdir(parents=True, exist_ok=True)
    df = res.df
    tables = make_tables(df)
    for name, t in tables.items():
        _csv(t, report_dir / f"{name}.csv")
    both = evaluate(df)                 # every finding on the peak and on the yield strength
    readings = judge_readings(df)       # and again with the rules that read the strengths moved
    findings = both["peak"]
    makers = {
        "samples": lambda: fig_samples(res),
        "strength": lambda: fig_strength(df, tables["intervals"]),
        "replicates": lambda: fig_replicates(df, tables["intervals"]),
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
        "findings_yield": [f.to_dict() for f in both["yield"]],
        "readings": {k: {"strength": r["strength"], "label": r["label"], "moved": r["moved"], "lost": r["lost"],
                         "findings": [f.to_dict() for f in r["findings"].values()]} for k, r in readings.items()},
        "figure_notes": {k: v[1] for k, v in figs.items()},
    }
    atomic_write_text(report_dir / "findings.json", json_text(summary, indent=2, default=str) + "\n")
    index = report_dir / "index.html"
    atomic_write_text(index, page(res, both, figs, tables, report_dir, readings))
    return index

