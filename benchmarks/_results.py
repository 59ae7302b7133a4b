"""Shared by the benchmark scripts: append result rows to a CSV under results/."""

from __future__ import annotations

import csv
import platform
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def run_variants(machine: str, sets: list[str], variants: list[str], one, line, out) -> list[dict]:
    """One row per variant, ``one(variant)`` run back to back in this process, each printed by
    ``line(row)`` as it finishes and all appended to ``out``; the row names the machine, the date and
    the base case (``sets``)."""
    import time

    rows = []
    for v in variants:
        row = {"machine": machine, "date": time.strftime("%Y-%m-%d"), "case": " ".join(sets) or "default", **one(v)}
        rows.append(row)
        print(line(row), flush=True)
    append_rows(out, rows)
    return rows


def append_rows(path, rows: list[dict]) -> Path:
    """Append rows to a CSV, writing the header if new. Rows whose keys differ from the file's header
    (a script that gained a column) rewrite the file with the union of the columns, the old rows blank
    in the new ones: a row is never written under another row's header."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    old: list[dict] = []
    header: list[str] = []
    if path.exists():
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            header = list(reader.fieldnames or [])
            if set(keys) - set(header):
                old = list(reader)
    if not path.exists() or old or (header and set(keys) - set(header)):
        fields = header + [k for k in keys if k not in header]
        with path.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields, restval="")
            w.writeheader()
            w.writerows(old)
            w.writerows(rows)
        return path
    with path.open("a", newline="") as f:
        csv.DictWriter(f, fieldnames=header, restval="").writerows(rows)
    return path


def emit(rows: list[dict], name: str, write: bool = True) -> None:
    """Print each row as one JSON line and, if ``write``, append them to results/NAME."""
    import json

    for r in rows:
        print(json.dumps(r, ensure_ascii=False), flush=True)
    if write:
        append_rows(RESULTS / name, rows)


def machine() -> str:
    """The CPU model (/proc/cpuinfo's "model name"), else what platform knows: the machine a row was measured on."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()
