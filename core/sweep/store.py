"""A sweep's results directory (docs/sweeps.md): paths, sweep.yaml, index.csv, finished cases."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path
from typing import Any

import joblib
import yaml

from rockcd.core.case_io import CaseFile, CaseFileError
from rockcd.core.config import ConfigError, Issue, SweepConfig
from rockcd.core.files import atomic_write_text, csv_text, json_safe
from rockcd.core.sweep.guard import SweepError
from rockcd.core.sweep.status import INDEX_SUMMARY_KEYS, CaseStatus


def case_path(out_dir: str | Path, case_id: str) -> Path:
    return Path(out_dir) / "cases" / f"{case_id}.h5"


def error_path(out_dir: str | Path, case_id: str) -> Path:
    return Path(out_dir) / "errors" / f"{case_id}.json"



def summary_subset(summary: dict) -> dict:
    s = {k: json_safe(summary.get(k), nan_to_none=True) for k in INDEX_SUMMARY_KEYS if k in summary}
    s["flags"] = [str(f) for f in summary.get("flags", [])]
    return s


def with_execution(sweep_cfg: SweepConfig, **changes: Any) -> SweepConfig:
    """The same sweep with some execution keys changed (validated: errors name e.g. execution.n_jobs)."""
    changes = {k: v for k, v in changes.items() if v is not None}
    if not changes:
        return sweep_cfg
    unknown = [k for k in changes if k not in sweep_cfg.execution._specs]
    if unknown:
        raise ConfigError([Issue(f"execution.{k}", "unknown key", "not an execution key") for k in unknown])
    ex = replace(sweep_cfg.execution, **changes)  # __post_init__ validates
    return SweepConfig(base=sweep_cfg.base, grid=sweep_cfg.grid, execution=ex)


def resolved_n_jobs(n_jobs: int) -> int:
    if n_jobs > 0:
        return n_jobs
    return max(1, joblib.cpu_count() + 1 + n_jobs)  # joblib's rule: -1 = all cores, -2 = all but one


def sweep_yaml_text(sweep_cfg: SweepConfig) -> str:
    head = (f"# rockcd sweep '{sweep_cfg.name}': the resolved config (every key written out).\n"
            f"# Rerun or extend with: rockcd sweep {sweep_cfg.out_dir / 'sweep.yaml'}\n")
    return head + yaml.safe_dump(sweep_cfg.to_dict(), sort_keys=False, default_flow_style=None)


def read_index(out_dir: str | Path) -> list[dict[str, str]]:
    """The rows of out_dir/index.csv (strings), [] if there is none."""
    p = Path(out_dir) / "index.csv"
    if not p.exists():
        return []
    fix = "delete it and run the sweep again to rebuild it from the case files"
    try:
        with p.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            header = reader.fieldnames or []
    except UnicodeDecodeError as exc:
        raise SweepError(f"{p}: not a rockcd index (byte {exc.start} is not UTF-8 text); {fix}") from None
    except (csv.Error, OSError) as exc:
        raise SweepError(f"{p}: cannot read the index ({exc}); {fix}") from None
    if not {"case_id", "status"} <= set(header):
        raise SweepError(f"{p}: not a rockcd index (no case_id and status columns); {fix}")
    if any(None in r for r in rows):
        raise SweepError(f"{p}: damaged index (a row has more cells than the header); {fix}")
    return rows


def write_index(out_dir: Path, cases: list[CaseStatus]) -> None:
    text = csv_text([c.row() for c in cases], cell=lambda v: "" if v is None else v)
    atomic_write_text(Path(out_dir) / "index.csv", text)


def finished_summary(path: Path, expected_hash: str) -> tuple[dict | None, str | None]:
    """(summary, None) when path is a readable case file of this hash, else (None, why not)."""
    if not path.exists():
        return None, None
    try:
        with CaseFile(path) as cf:
            got = cf.h5.attrs.get("case_hash")
            if got != expected_hash:
                return None, f"{path.name} holds a different case (hash {got}); recomputing"
            return summary_subset(cf.summary), None
    except CaseFileError as exc:
        return None, f"{exc}; recomputing"


