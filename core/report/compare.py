"""Which modelling choice gives which of the paper's findings: one table over finished studies.

``compare(results_dirs, out_dir)`` (the command ``rockcd compare``) judges each study's findings as
``rockcd report`` does (rockcd.core.report.findings.evaluate: both strengths, seed-resampled
support) and writes one row per study: its bond law (softening and delta_c), loading, reference cell
count, disc diameter, grid points x seeds, and each finding's verdict on sigma_y and sigma_c, shortened to
held / not / undecided (a dash: not enough data). A study of strengths alone (loading.energies: false)
does not measure the cracks and energies findings 5-7 read: they are "not measured". Files:
``choices.csv`` (one row per study, finding and strength: verdict, support, data verdict) and
``choices.md`` (the table).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

ENERGY_FINDINGS = (5, 6, 7)   # read the failure's cracks and energies: not measured by a strength-only study
SHORT_VERDICT = {"supported": "held", "not supported": "not", "undecided": "undecided", "not enough data": "–"}
NOT_MEASURED = "not measured"


def study_design(base, cases) -> dict:
    """What a study holds fixed that the findings may depend on: bond law, loading, resolution, samples.

    ``base`` is the sweep's base CaseConfig, ``cases`` its (case_id, CaseConfig, grid values) list."""
    m = base.material
    delta_c = m.delta_c or 2.0 * m.gamma / m.cn
    rate = base.loading.velocity if base.loading.mode == "velocity" else base.loading.force_rate
    return {"law": f"{m.softening}, δ_c = {1000 * delta_c:g} mm", "mode": base.loading.mode, "rate": float(rate),
            "energies": bool(base.loading.energies), "cells": int(base.sample.n_cells),
            "diameter": float(base.sample.diameter), "seeds": len({c.sample.seed for _, c, _ in cases}),
            "points": len({tuple(sorted((k, v) for k, v in values.items() if k != "sample.seed"))
                           for _, _, values in cases})}


def verdict_cell(design: dict, number: int, on_yield: str | None, on_peak: str | None) -> str:
    """One finding of one study: 'held', 'not', 'undecided', '–', or 'σ_y text, σ_c text' when they differ."""
    if not design["energies"] and number in ENERGY_FINDINGS:
        return NOT_MEASURED
    if on_yield is None or on_peak is None:
        return "not judged"
    y, c = SHORT_VERDICT.get(on_yield, on_yield), SHORT_VERDICT.get(on_peak, on_peak)
    return y if y == c else f"{y}, {c}"


def _order(design: dict) -> tuple:
    return design["law"], design["mode"], design["diameter"], design["rate"], design["cells"], design["seeds"]


def loading_text(design: dict) -> str:
    """The loading and its rate: 'velocity 0.04 m/s', 'force ramp 20,000 N/(m s)'."""
    if design["mode"] == "velocity":
        return f"velocity {design['rate']:g} m/s"
    return f"force ramp {design['rate']:,.0f} N/(m s)"


def choices_markdown(studies: list[tuple[str, dict, dict]]) -> str:
    """The table: ``studies`` as (name, design, {finding number: (verdict on sigma_y, verdict on sigma_c)})."""
    studies = sorted(studies, key=lambda s: _order(s[1]))
    numbers = sorted({n for _, _, v in studies for n in v})
    out = ("| bond law | loading | cells | d [m] | grid points × seeds | "
           + " | ".join(f"{n}: σ_y, σ_c" for n in numbers) + " |\n|---|---|---|---|---|"
           + "---|" * len(numbers) + "\n")
    for _, d, v in studies:
        cells = [verdict_cell(d, n, *v.get(n, (None, None))) for n in numbers]
        out += (f"| {d['law']} | {loading_text(d)} | {d['cells']:,} | "
                f"{d['diameter']:g} | {d['points']} × {d['seeds']} | " + " | ".join(cells) + " |\n")
    return out


def compare(results_dirs, out_dir) -> dict:
    """Judge each study and write choices.csv and choices.md to out_dir; returns their paths and the table."""
    from rockcd.core.config.sweep import load_sweep
    from rockcd.core.files import atomic_write_text
    from rockcd.core.report.findings import evaluate
    from rockcd.core.report.load import load_results
    from rockcd.core.report.make import _csv

    studies, rows = [], []
    for rd in results_dirs:
        res = load_results(rd)
        if res.df.empty:
            raise ValueError(f"{rd}: no readable case")
        sweep_yaml = Path(rd) / "sweep.yaml"
        if res.base is None or not sweep_yaml.exists():
            raise ValueError(f"{rd}: no readable sweep.yaml: the study's settings are not known")
        sw = load_sweep(sweep_yaml)
        design = study_design(sw.base, sw.cases())
        both = evaluate(res.df)
        verdicts = {}
        for strength, key in (("sigma_y", "yield"), ("sigma_c", "peak")):
            for f in both[key]:
                verdicts.setdefault(f.number, [None, None])[0 if strength == "sigma_y" else 1] = f.verdict
                rows.append({"study": res.name, "results_dir": str(rd), **design, "finding": f.number,
                             "strength": strength, "verdict": f.verdict, "support": f.support,
                             "data_verdict": f.data_verdict, "value": f.value})
        studies.append((res.name, design, {n: tuple(v) for n, v in verdicts.items()}))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = choices_markdown(studies)
    _csv(pd.DataFrame(rows), out / "choices.csv")
    atomic_write_text(out / "choices.md", table)
    return {"csv": out / "choices.csv", "md": out / "choices.md", "table": table}
