"""Running variants of one case: the grid syntax and the runner every benchmark study shares.

A grid value is absolute, or ``"*k"``: k times the case's value; the key
``rate`` is the loading rate of the case's mode. :func:`run_variants` runs
(meta, CaseConfig, sample) jobs in joblib processes and returns one flat row
per run (settings, results, cost, flags, error); a diverging run is a row of
the study, never an exception.
"""

from __future__ import annotations

import csv
import math
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import joblib
import numpy as np

from rockcd.core.config import CaseConfig
from rockcd.core.progress import say
from rockcd.core.run import run_case

RATE = "rate"   # grid alias: loading.velocity (velocity mode) or loading.force_rate (force mode)

# the measured quantities and the cost columns of every run row
RESULT_KEYS = ("F_c", "sigma_c_over_Cn", "Ec_over_2gamma_d", "Z_star", "t_c", "steps", "sweeps",
               "contact_updates", "wall_s", "nonconverged_fraction", "kinetic_ratio_at_Fc")
SETTING_KEYS = ("solver.h", "loading.mode", "loading.velocity", "loading.force_rate", "solver.tol",
                "solver.max_sweeps", "solver.acceleration", "solver.shuffle", "solver.order_seed", "sample.seed")


# ---------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------
def _rate_key(cfg) -> str:
    return "loading.velocity" if cfg.loading.mode == "velocity" else "loading.force_rate"


def _resolve_key(cfg, key: str) -> str:
    return _rate_key(cfg) if key == RATE else key


def _resolve_value(cfg, key: str, value: Any) -> Any:
    """A grid value for cfg: '*k' means k times cfg's value (ints stay ints)."""
    if isinstance(value, str) and value.startswith("*"):
        base = cfg.get(key)
        v = float(value[1:]) * base
        return int(round(v)) if isinstance(base, int) and not isinstance(base, bool) else v
    return value


def _parse_scalar(text: str) -> Any:
    t = text.strip()
    if t.startswith("*"):
        float(t[1:])  # validates
        return t
    low = t.lower()
    if low in ("true", "on", "yes"):
        return True
    if low in ("false", "off", "no"):
        return False
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def parse_grid_option(items: Iterable[str]) -> dict[str, list]:
    """``["solver.h=0.002,*2", "solver.shuffle=true"]`` -> {key: [values]} (raises ValueError)."""
    out: dict[str, list] = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--grid {item!r}: expected KEY=V1,V2,...")
        k, v = item.split("=", 1)
        vals = [_parse_scalar(x) for x in v.split(",") if x.strip()]
        if not k.strip() or not vals:
            raise ValueError(f"--grid {item!r}: expected KEY=V1,V2,... with at least one value")
        out[k.strip()] = vals
    return out


# ---------------------------------------------------------------------------
# Running a list of variants of one case (joblib processes)
# ---------------------------------------------------------------------------
def _run_one(meta: dict, cfg_dict: dict, sample) -> dict:
    """One run -> a flat row: meta, the settings, the results, flags, error (never raises)."""

    cfg = CaseConfig.from_dict(cfg_dict)
    row = dict(meta)
    for k in SETTING_KEYS:
        row[k] = cfg.get(k)
    row["delta_c"] = cfg.delta_c
    row["travel_per_step_over_delta_c"] = (cfg.solver.h * cfg.loading.velocity / cfg.delta_c
                                           if cfg.loading.mode == "velocity" else math.nan)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = run_case(cfg, sample=sample, progress=False)
    except Exception as exc:  # noqa: BLE001 - a diverging variant is a result of the study, not a crash
        row.update({k: math.nan for k in RESULT_KEYS})
        row.update(wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0, flags="",
                   error=f"{type(exc).__name__}: {exc}", sweeps_per_step=math.nan, median_error=math.nan,
                   max_error=math.nan, warnings="",
                   diverged=True)
        return row
    # numerical warnings (an overflow of the poses) are evidence of a diverging solver: kept, not shown
    row["warnings"] = "; ".join(sorted({f"{w.category.__name__}: {w.message}" for w in caught}))
    s = r.summary
    for k in RESULT_KEYS:
        v = s.get(k)
        row[k] = math.nan if v is None else v
    row["cpu_s"] = time.process_time() - c0   # this process's CPU time: robust to other jobs on the machine
    st = r.stats
    row["sweeps_per_step"] = float(np.mean(st["sweeps"])) if len(st) else math.nan
    err = np.asarray(st["error"], float) if len(st) else np.zeros(0)
    err = err[np.isfinite(err)]
    row["median_error"] = float(np.median(err)) if len(err) else math.nan
    row["max_error"] = float(np.max(err)) if len(err) else math.nan
    row["flags"] = ";".join(s.get("flags", []))
    row["error"] = ""
    row["diverged"] = diverged(row, cfg)
    return row


def diverged(row: Mapping, cfg) -> bool:
    """A blown-up run: the poses overflowed, the sample never carried a load, or the kinetic energy
    at F_c exceeds the work the platens did (energy a passive, dissipative assembly cannot have:
    the solver made it)."""
    d = cfg.sample.diameter
    k = row.get("kinetic_ratio_at_Fc", math.nan)
    return bool("overflow" in row.get("warnings", "") or not math.isfinite(row["F_c"])
                or row["F_c"] < 1e-3 * cfg.material.cn * d or (math.isfinite(k) and k > 1.0))


def run_variants(jobs: Sequence[tuple[dict, Any, Any]], n_jobs: int = 2,
                 progress: bool | Callable[[str], None] = True, label: str = "run") -> list[dict]:
    """Run (meta, CaseConfig, sample-or-None) jobs; rows back in the jobs' order.

    n_jobs = 1 runs in this process; otherwise joblib processes (as rockcd
    sweep). A progress line per finished run.
    """
    t0 = time.perf_counter()
    rows: list[dict | None] = [None] * len(jobs)
    n = len(jobs)

    def done(k: int, row: dict) -> None:
        rows[k] = row
        m = sum(r is not None for r in rows)
        what = (f"FAILED {row['error']}" if row.get("error") else
                f"F_c={row['F_c']:.5g}  sweeps={row['sweeps']:.0f}  {row['wall_s']:.1f} s"
                + (f"  flags: {row['flags']}" if row.get("flags") else ""))
        say(progress, f"[{label} {m}/{n}] {row.get('variant', '')}  {what}  "
                       f"(elapsed {time.perf_counter() - t0:.0f} s)")

    if n_jobs == 1 or n <= 1:
        for k, (meta, cfg, smp) in enumerate(jobs):
            done(k, _run_one(dict(meta, _k=k), cfg.to_dict(), smp))
    else:
        gen = joblib.Parallel(n_jobs=min(n_jobs, n), return_as="generator_unordered")(
            joblib.delayed(_run_one)(dict(meta, _k=k), cfg.to_dict(), smp) for k, (meta, cfg, smp) in enumerate(jobs))
        for row in gen:
            done(row["_k"], row)
    for r in rows:
        r.pop("_k", None)
    return rows  # type: ignore[return-value]



def _rel(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return math.nan
    return a / b - 1.0



def read_rows(path: str | Path) -> list[dict]:
    """The rows of a CSV written by :func:`rockcd.core.files.write_csv`, numbers and true/false converted back."""
    out = []
    with Path(path).open(newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            row = {}
            for k, v in r.items():
                if v in ("true", "false"):
                    row[k] = v == "true"
                elif v == "":
                    row[k] = math.nan if k not in ("flags", "error", "warnings", "group", "reference") else ""
                else:
                    try:
                        row[k] = int(v) if v.lstrip("-").isdigit() else float(v)
                    except ValueError:
                        row[k] = v
            out.append(row)
    return out


def label_log_axis(axis) -> None:
    """Labelled ticks at 1, 2 and 5 of every decade on a log axis.

    Matplotlib's default labels only the powers of ten; a range inside one
    decade (e.g. wall times of 1.3-5.4 s) then has no label at all.
    """
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FormatStrFormatter("%g"))
    axis.set_minor_formatter(NullFormatter())
