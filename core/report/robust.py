"""The report's verdicts again with the rules that read the strengths moved (docs/paper_study.md, "What the
two rules do to the verdicts"):

- ``yield_low``, ``yield_high``: every case's sigma_y read at (1 -/+ DEFAULT_SHARE) x its yield offset
  (columns sigma_y_offset_low / _high of rockcd.core.report.load);
- ``peak_near_miss``: every sigma_c that rests on a near miss of the collapse rule (more than MOVED above
  the sigma_c a collapse there reads, column sigma_c_near_miss) replaced by that reading; t_c, Z* and the
  energies stay the run's.

A verdict that changes under a reading depends on the rule, not only on the samples.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from rockcd.core.check import MOVED
from rockcd.core.report.findings import evaluate
from rockcd.core.yield_offset import DEFAULT_SHARE

STRENGTH_FINDINGS = (1, 2, 3, 4)   # the findings about strength, the only ones a reading of a strength moves
READINGS = {
    "yield_low": ("yield", f"yield offset × {1 - DEFAULT_SHARE:g}"),
    "yield_high": ("yield", f"yield offset × {1 + DEFAULT_SHARE:g}"),
    "peak_near_miss": ("peak", "near misses read as collapses"),
}


def offset_moved_mask(df: pd.DataFrame) -> np.ndarray:
    """(len(df),) True where sigma_y moves by more than MOVED, or is lost, at the probe offsets (False where the
    table has no such columns): CaseCheck.sigma_y_moves on the report's table."""
    if "sigma_y_offset_spread" not in df:
        return np.zeros(len(df), bool)
    lost = df["sigma_y_offset_lost"].fillna(False).astype(bool) if "sigma_y_offset_lost" in df else False
    return np.asarray((df["sigma_y_offset_spread"].astype(float) > MOVED) | lost, bool)


def near_miss_mask(df: pd.DataFrame) -> np.ndarray:
    """(len(df),) True where sigma_c reads more than MOVED above the sigma_c of its near miss (False where the
    table has no such columns): CaseCheck.sigma_c_moves on the report's table."""
    if "sigma_c_near_miss" not in df or "sigma_c_over_Cn" not in df:
        return np.zeros(len(df), bool)
    return (df["sigma_c_over_Cn"].astype(float) > (1.0 + MOVED) * df["sigma_c_near_miss"].astype(float)).to_numpy()


def reading_tables(df: pd.DataFrame) -> dict[str, tuple[pd.DataFrame, int, int]]:
    """Each reading's per-case table, with how many values it moved and how many it left without a value;
    {} when the table has no such columns (a report of cases without stored curves)."""
    out = {}
    if {"sigma_y_offset_low", "sigma_y_offset_high"} <= set(df.columns):
        for key, col in (("yield_low", "sigma_y_offset_low"), ("yield_high", "sigma_y_offset_high")):
            alt = df.copy()
            alt["sigma_y_over_Cn"] = df[col].astype(float)
            moved = int((~np.isclose(alt["sigma_y_over_Cn"], df["sigma_y_over_Cn"].astype(float), rtol=0, atol=0,
                                     equal_nan=True)).sum())
            lost = int((alt["sigma_y_over_Cn"].isna() & df["sigma_y_over_Cn"].notna()).sum())
            out[key] = (alt, moved, lost)
    if "sigma_c_near_miss" in df.columns:
        moved = near_miss_mask(df)
        alt = df.copy()
        alt.loc[moved, "sigma_c_over_Cn"] = df["sigma_c_near_miss"].astype(float)[moved]
        out["peak_near_miss"] = (alt, int(moved.sum()), 0)
    return out


def judge_readings(df: pd.DataFrame, bootstrap: int | None = None) -> dict[str, dict]:
    """{reading: {"strength", "label", "moved", "lost", "findings": {number: Finding}}}: each reading's verdicts
    of the strength findings on its strength (rockcd.core.report.findings.evaluate, with the same bootstrap
    as the report's)."""
    out = {}
    for key, (alt, moved, lost) in reading_tables(df).items():
        strength, label = READINGS[key]
        judged = evaluate(alt, bootstrap, strengths=(strength,), numbers=STRENGTH_FINDINGS)[strength]
        out[key] = {"strength": strength, "label": label, "moved": moved, "lost": lost,
                    "findings": {f.number: f for f in judged}}
    return out
