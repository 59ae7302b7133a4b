"""Reading a sweep's results directory into the per-case table the report works on.

A case file that is missing or corrupt, or that holds another case than the
one listed (its hash or grid values not those of the index: a file copied
over another), is reported (``Results.problems``) and left out; the crack
measures the failure-mode rule uses are computed here from the bonds' state
at the end of each run.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from rockcd.core.case_io import CaseFile, CaseFileError
from rockcd.core.check import check_case
from rockcd.core.config import ConfigError, load_sweep
from rockcd.core.report.findings import CENTRAL_BAND, PLATEN_BAND
from rockcd.core.sweep import INDEX_SUMMARY_KEYS, read_index
from rockcd.solver_ext.binding import BOND_BROKEN_SHEAR, BOND_INTACT

# ---------------------------------------------------------------------------
# Reading the results directory
# ---------------------------------------------------------------------------
@dataclass
class Results:
    results_dir: Path
    name: str
    df: pd.DataFrame                          # one row per readable case
    problems: list = field(default_factory=list)  # {"case_id", "path", "problem"}
    notes: list = field(default_factory=list)
    base: Any = None                          # the sweep's base CaseConfig (or None)
    grid_keys: list = field(default_factory=list)
    n_expected: int = 0

    def path(self, case_id: str) -> Path:
        return self.results_dir / "cases" / f"{case_id}.h5"


def crack_measures(sample, bond_state) -> dict:
    """Where and how the bonds broke (loading frame: load vertical).

    crack_angle: angle [deg] from the vertical of the principal axis of the
    broken points (length-weighted); central_share / platen_share: shares of
    the broken length within CENTRAL_BAND d of the vertical diameter / within
    PLATEN_BAND d of the top or bottom; shear_share: broken points broken in shear.
    """
    state = np.asarray(bond_state)
    pts = np.asarray(sample.bond_ends).reshape(-1, 2)
    w = np.repeat(np.asarray(sample.bond_length) / 2.0, 2)
    st = state.reshape(-1)
    broken = st != BOND_INTACT
    out = {"crack_angle": math.nan, "central_share": math.nan, "platen_share": math.nan,
           "shear_share": math.nan, "broken_length": float(w[broken].sum())}
    if broken.sum() < 2:
        return out
    p, ww = pts[broken], w[broken]
    c = np.average(p, axis=0, weights=ww)
    q = p - c
    cov = (q * ww[:, None]).T @ q / ww.sum()
    evals, evecs = np.linalg.eigh(cov)
    major = evecs[:, int(np.argmax(evals))]
    out["crack_angle"] = float(np.degrees(np.arccos(min(1.0, abs(major[1])))))
    d = float(sample.diameter)
    ctr = np.asarray(sample.center, float)
    out["central_share"] = float(ww[np.abs(p[:, 0] - ctr[0]) < CENTRAL_BAND * d].sum() / ww.sum())
    out["platen_share"] = float(ww[np.abs(p[:, 1] - ctr[1]) > (0.5 - PLATEN_BAND) * d].sum() / ww.sum())
    out["shear_share"] = float((st[broken] == BOND_BROKEN_SHEAR).mean())
    return out


def _case_row(case_id: str, cf, grid: dict) -> dict:
    s = cf.summary
    row = {"case_id": case_id}
    for k, v in s.items():
        if k == "flags":
            row["flags"] = ";".join(v)
        elif v is None or isinstance(v, (int, float)):
            row[k] = math.nan if v is None else v
    for k, v in grid.items():
        if k not in ("sample.eta", "loading.theta", "sample.seed"):
            row[k] = v
    cfg = cf.config
    row["gamma"] = float(cfg["material"]["gamma"])
    row["diameter"] = float(cfg["sample"]["diameter"])
    try:
        sample = cf.sample()
        row.update(crack_measures(sample, cf.state("end")["bond_state"]))
    except Exception as exc:  # noqa: BLE001 - a crack measure must not hide the rest of the case
        sample = None
        row["crack_error"] = f"{type(exc).__name__}: {exc}"
    row.update(_check_fields(cf, sample))
    return row


def _check_fields(cf, sample) -> dict:
    """How far sigma_y moves when the yield offset moves by +/- DEFAULT_SHARE, and the sigma_c a near miss of
    the collapse rule would have given (rockcd.core.check): NaN where there is nothing to read or the
    stored series cannot give it (thinned, another rule)."""
    if cf.config.get("method", "cd") != "cd":
        return {}
    try:
        c = check_case(cf, diameter=None if sample is None else float(sample.diameter))
    except Exception as exc:  # noqa: BLE001 - a re-read must not hide the rest of the case
        return {"sigma_y_offset_spread": math.nan, "sigma_y_offset_lost": False, "sigma_y_offset_low": math.nan,
                "sigma_y_offset_high": math.nan, "sigma_c_near_miss": math.nan,
                "check_error": f"{type(exc).__name__}: {exc}"}
    m, r = c.near_miss, c.yield_offsets
    low, high = r.values[0], r.values[-1]       # the probes at (1 -/+ DEFAULT_SHARE) x the offset, the own between
    return {"sigma_y_offset_spread": r.spread, "sigma_y_offset_lost": bool(r.lost_yield),
            "sigma_y_offset_low": low, "sigma_y_offset_high": high,
            "sigma_c_near_miss": math.nan if m is None else m.sigma_c_there}


def _number(text: str):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return text
    return v


_ID_HASH = re.compile(r"-([0-9a-f]{16})$")


def _id_hash(case_id: str) -> str | None:
    """The case hash a case id ends with (``<prefix>-<16 hex digits>``), or None."""
    m = _ID_HASH.search(case_id)
    return m.group(1) if m else None


def _config_value(config: dict, key: str):
    node = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return _MISSING
        node = node[part]
    return node


_MISSING = object()


def _same(listed, stored) -> bool:
    """A grid value as the index lists it (text, or a number from _number) against the case file's config value."""
    if stored is None:
        return listed in ("", None)
    if isinstance(stored, bool):
        return str(listed).lower() == str(stored).lower()
    if isinstance(stored, (int, float)):
        try:
            return math.isclose(float(listed), float(stored), rel_tol=1e-12, abs_tol=0.0)
        except (TypeError, ValueError):
            return False
    return str(listed) == str(stored) or _number(str(stored)) == listed   # "1" read back as 1.0


def _show(v) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return "null" if v is None or v == "" else str(v)


def other_case(cf, want_hash: str | None, grid: dict) -> str | None:
    """Why the open case file cf is not the case listed with this hash and these grid values, or None."""
    got = cf.h5.attrs.get("case_hash")
    diffs = []
    for key, listed in grid.items():
        stored = _config_value(cf.config, key)
        if stored is _MISSING:
            diffs.append(f"no {key} in the file")
        elif not _same(listed, stored):
            diffs.append(f"{key} = {_show(stored)} in the file, {_show(listed)} in the index")
    if want_hash is not None and got != want_hash:
        diffs.append(f"case hash {got} in the file, {want_hash} in the index")
    if not diffs:
        return None
    return ("holds another case (" + "; ".join(diffs) + "); `rockcd sweep` on the same config "
            "recomputes it")


def load_results(results_dir: str | Path) -> Results:
    """Every readable case of a results directory; missing / corrupt ones go to .problems."""
    fixed = {"case_id", "hash", "status", "run", "flags", "error", *INDEX_SUMMARY_KEYS}

    rd = Path(results_dir)
    cases_dir = rd / "cases"
    if not rd.is_dir():
        raise FileNotFoundError(f"{rd}: no such results directory")
    if not (rd / "sweep.yaml").exists() and not cases_dir.is_dir():
        raise ValueError(f"{rd}: not a results directory (no sweep.yaml, no cases/); run `rockcd sweep` first")
    res = Results(rd, rd.name, pd.DataFrame())
    # (case_id, grid values, the case hash it must carry): each case file is checked against its listing
    expected: list[tuple[str, dict, str | None]] = []
    sweep_yaml = rd / "sweep.yaml"
    if sweep_yaml.exists():
        try:
            sw = load_sweep(sweep_yaml)
            res.name, res.base, res.grid_keys = sw.name, sw.base, sw.grid.keys
            expected = [(cid, values, _id_hash(cid)) for cid, _, values in sw.cases()]
        except ConfigError as exc:
            res.notes.append(f"sweep.yaml is not a valid sweep config for this rockcd ({exc})")
    # index.csv is what the sweep actually ran (its case ids carry the hashes of the rockcd that ran them)
    index = read_index(rd)
    if index:
        grid_cols = [c for c in index[0] if c not in fixed]
        current = {e[0] for e in expected}
        expected = [(r["case_id"], {k: _number(r[k]) for k in grid_cols}, r.get("hash") or _id_hash(r["case_id"]))
                    for r in index]
        stale = len(current - {e[0] for e in expected}) if current else 0
        if stale:
            res.notes.append(f"{stale} case(s) of sweep.yaml, as this rockcd hashes them, are not in index.csv: "
                             "the config or rockcd's parameters changed since the sweep ran; `rockcd sweep "
                             f"{sweep_yaml}` brings the results up to date. Reporting the cases of index.csv.")
    elif not expected:
        expected = [(p.stem, {}, _id_hash(p.stem)) for p in sorted(cases_dir.glob("*.h5"))]
        res.notes.append("no index.csv: reporting every case file in cases/")
    res.n_expected = len(expected)
    known = {e[0] for e in expected}
    if cases_dir.is_dir():
        extra = sorted(p.name for p in cases_dir.glob("*.h5") if p.stem not in known)
        if extra:
            res.notes.append(f"{len(extra)} case file(s) in cases/ are not part of sweep.yaml and are left out: "
                             + ", ".join(extra[:10]) + (" ..." if len(extra) > 10 else ""))
    rows = []
    for cid, values, want_hash in expected:
        path = res.path(cid)
        if not path.exists():
            err = rd / "errors" / f"{cid}.json"
            why = "missing (not run yet, or interrupted)"
            if err.exists():
                try:
                    e = json.loads(err.read_text(encoding="utf-8"))
                    why = f"errored: {e.get('type')}: {e.get('message')}"
                except (OSError, ValueError):
                    why = "errored (unreadable error record)"
            res.problems.append({"case_id": cid, "path": str(path), "problem": why})
            continue
        try:
            with CaseFile(path) as cf:
                other = other_case(cf, want_hash, values)
                if other is not None:
                    res.problems.append({"case_id": cid, "path": str(path), "problem": other})
                    continue
                rows.append(_case_row(cid, cf, values))
        except (CaseFileError, OSError, KeyError, ValueError) as exc:
            res.problems.append({"case_id": cid, "path": str(path), "problem": f"unreadable: {exc}"})
    df = pd.DataFrame(rows)
    for col in ("eta", "theta", "seed"):
        if col not in df:
            df[col] = pd.Series(dtype=float)
    res.df = df.sort_values(["eta", "theta", "seed"]).reset_index(drop=True) if len(df) else df
    return res


