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
    """Append rows (dicts with the same keys) to a CSV, writing the header if new."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        if new:
            w.writeheader()
        w.writerows(rows)
    return path


def machine() -> str:
    """The CPU model (/proc/cpuinfo's "model name"), else what platform knows: the machine a row was measured on."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()
