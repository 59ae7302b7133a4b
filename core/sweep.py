"""A study: every case of a sweep config, run in parallel, resumable.

``run_sweep(sweep_cfg)`` runs the cases of a :class:`~rockcd.core.config.SweepConfig`
(joblib processes on this machine, or a Dask distributed cluster) and keeps
the results directory up to date as they arrive (docs/sweeps.md)::

    out_dir/sweep.yaml            the resolved config (every key written out)
    out_dir/cases/<case_id>.h5    one case file per finished case (written atomically
                                  by the worker as soon as the case is done)
    out_dir/errors/<case_id>.json a case that raised: exception type, message, traceback
    out_dir/index.csv             one row per case: id, hash, grid values, status, key numbers

A case of ``method: limit`` computes the limit-analysis load instead of a
contact-dynamics run (:func:`limit_case`) and is written as a case file too.

Resume: a case whose file exists, is readable and carries the case's hash is
skipped (``force=True`` recomputes).  A case that errored is retried on the
next run.  Since each case is on disk the moment it is done, Ctrl-C, a killed
worker or a lost machine lose only the cases that were running.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from rockcd.core.config import ConfigError, Issue, SweepConfig
from rockcd.core.h5util import json_safe
from rockcd.core.sweep_guard import SweepLock, check_writable, sigterm_as_interrupt

__all__ = [
    "CaseStatus",
    "SweepReport",
    "run_sweep",
    "with_execution",
    "case_path",
    "error_path",
    "read_index",
    "INDEX_SUMMARY_KEYS",
    "EXIT_CAP",
    "EXIT_INTERRUPTED",
    "EXIT_ABORTED",
]

# summary values copied into index.csv (and kept in memory for the report)
INDEX_SUMMARY_KEYS = (
    "F_c", "sigma_c_over_Cn", "t_c", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_Fc", "E_t_at_Fc",
    "Z0", "Z_star", "n_cells", "n_bonds", "eta_measured", "steps", "sweeps", "wall_s",
)
EXIT_CAP = 100          # the exit status is the number of errored cases, capped here
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)
EXIT_ABORTED = 101      # the run stopped early (a worker process died, the cluster was lost)

STATUSES = ("ok", "flagged", "error", "pending")


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------
@dataclass
class CaseStatus:
    """Where one case of the sweep stands."""

    case_id: str
    hash: str
    grid: dict[str, Any]
    status: str = "pending"     # ok | flagged | error | pending
    run: str = "todo"           # skipped (finished before) | computed (this run) | todo (not run)
    summary: dict | None = None  # the INDEX_SUMMARY_KEYS subset + flags
    error: str | None = None
    wall_s: float | None = None

    @property
    def flags(self) -> list[str]:
        return list((self.summary or {}).get("flags", []))

    def row(self) -> dict[str, Any]:
        """The index.csv row."""
        r: dict[str, Any] = {"case_id": self.case_id, "hash": self.hash}
        r.update(self.grid)
        r["status"] = self.status
        r["run"] = self.run
        s = self.summary or {}
        for k in INDEX_SUMMARY_KEYS:
            r[k] = s.get(k, "")
        r["flags"] = ";".join(self.flags)
        r["error"] = self.error or ""
        return r


@dataclass
class SweepReport:
    """What run_sweep did: one CaseStatus per case, counts, wall time."""

    name: str
    out_dir: Path
    backend: str
    n_jobs: int
    cases: list[CaseStatus]
    wall_s: float = 0.0
    dry_run: bool = False
    interrupted: bool = False     # Ctrl-C
    aborted: str | None = None    # why the run stopped early (worker died, cluster lost), if it did
    log: list[str] = field(default_factory=list)

    @property
    def counts(self) -> dict[str, int]:
        c = {s: 0 for s in STATUSES}
        for cs in self.cases:
            c[cs.status] += 1
        return {
            "total": len(self.cases),
            "ok": c["ok"],
            "flagged": c["flagged"],
            "failed": c["error"],
            "pending": c["pending"],
            "done": c["ok"] + c["flagged"],
            "skipped": sum(cs.run == "skipped" for cs in self.cases),
            "computed": sum(cs.run == "computed" for cs in self.cases),
        }

    @property
    def failed(self) -> list[CaseStatus]:
        return [c for c in self.cases if c.status == "error"]

    @property
    def flagged(self) -> list[CaseStatus]:
        return [c for c in self.cases if c.status == "flagged"]

    @property
    def exit_code(self) -> int:
        """0 all done; N = errored cases (capped at 100); 130 Ctrl-C; 101 stopped early."""
        if self.interrupted:
            return EXIT_INTERRUPTED
        if self.aborted:
            return EXIT_ABORTED
        return min(len(self.failed), EXIT_CAP)

    def to_dict(self) -> dict[str, Any]:
        """The machine-readable summary (``rockcd sweep --json``)."""
        d: dict[str, Any] = {
            "name": self.name,
            "out_dir": str(self.out_dir),
            "backend": self.backend,
            "n_jobs": self.n_jobs,
            "dry_run": self.dry_run,
            "counts": self.counts,
            "wall_s": round(self.wall_s, 3),
            "interrupted": self.interrupted,
            "aborted": self.aborted,
            "exit_code": self.exit_code,
            "errors": [{"case_id": c.case_id, "error": c.error} for c in self.failed],
            "flagged": [{"case_id": c.case_id, "flags": c.flags} for c in self.flagged],
        }
        if self.dry_run:
            d["cases"] = [{"case_id": c.case_id, "grid": c.grid, "would": "skip" if c.run == "skipped" else "run"}
                          for c in self.cases]
        return d

    def text(self) -> str:
        """A few lines for the terminal."""
        c = self.counts
        if self.dry_run:
            lines = [f"sweep {self.name}: {c['total']} cases ({c['skipped']} finished already) -> {self.out_dir}"]
            for cs in self.cases:
                vals = "  ".join(f"{k}={_fmt(v)}" for k, v in cs.grid.items())
                mark = "done" if cs.run == "skipped" else "todo"
                lines.append(f"  [{mark}] {cs.case_id}  {vals}")
            return "\n".join(lines)
        lines = [
            f"sweep {self.name}: {c['done']}/{c['total']} done ({c['ok']} ok, {c['flagged']} flagged), "
            f"{c['failed']} failed, {c['pending']} pending; {c['skipped']} skipped (finished before), "
            f"{c['computed']} computed in {self.wall_s:.1f} s -> {self.out_dir}"
        ]
        for cs in self.flagged:
            lines.append(f"  flagged {cs.case_id}: {', '.join(cs.flags)}")
        for cs in self.failed:
            lines.append(f"  FAILED  {cs.case_id}: {cs.error}  (see {error_path(self.out_dir, cs.case_id)})")
        if self.interrupted:
            lines.append(f"interrupted: the {c['done']} finished cases are on disk in {self.out_dir / 'cases'}; "
                         "run the same command again to resume")
        elif self.aborted:
            lines.append(f"stopped early: {self.aborted}; the {c['done']} finished cases are on disk; "
                         "run the same command again to resume")
        return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


# ---------------------------------------------------------------------------
# Paths and small file helpers
# ---------------------------------------------------------------------------
def case_path(out_dir: str | Path, case_id: str) -> Path:
    return Path(out_dir) / "cases" / f"{case_id}.h5"


def error_path(out_dir: str | Path, case_id: str) -> Path:
    return Path(out_dir) / "errors" / f"{case_id}.json"


def _atomic_write_text(path: Path, text: str) -> None:
    from rockcd.core.atomic import write_bytes_atomic

    write_bytes_atomic(path, text.encode("utf-8"), path.name)


def _summary_subset(summary: dict) -> dict:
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


def _resolved_n_jobs(n_jobs: int) -> int:
    if n_jobs > 0:
        return n_jobs
    import joblib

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
    with p.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _write_index(out_dir: Path, cases: list[CaseStatus]) -> None:
    rows = [c.row() for c in cases]
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, restval="", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    _atomic_write_text(out_dir / "index.csv", buf.getvalue())


def _finished_summary(path: Path, expected_hash: str) -> tuple[dict | None, str | None]:
    """(summary, None) when path is a readable case file of this hash, else (None, why not)."""
    from rockcd.core.case_io import CaseFile, CaseFileError

    if not path.exists():
        return None, None
    try:
        with CaseFile(path) as cf:
            got = cf.h5.attrs.get("case_hash")
            if got != expected_hash:
                return None, f"{path.name} holds a different case (hash {got}); recomputing"
            return _summary_subset(cf.summary), None
    except CaseFileError as exc:
        return None, f"{exc}; recomputing"


# ---------------------------------------------------------------------------
# The worker (runs in a joblib process or on a Dask worker)
# ---------------------------------------------------------------------------
def _write_error(err_path: Path, case_id: str, case_hash: str, exc_type: str, message: str, tb: str,
                 wall_s: float) -> None:
    record = {"case_id": case_id, "hash": case_hash, "type": exc_type, "message": message,
              "traceback": tb, "wall_s": round(wall_s, 3), "host": os.uname().nodename, "pid": os.getpid(),
              "time": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    _atomic_write_text(err_path, json.dumps(record, indent=2) + "\n")


def limit_case(cfg):
    """A case of ``method: limit``: the limit-analysis load of the case's (rotated) sample, as a CaseResult.

    The case file it makes is a regular one (so resume, index.csv and
    ``rockcd report`` read it as any other) with no time series: summary.method
    = 'limit', F_LA and sigma_LA_over_Cn, and F_c / sigma_c / sigma_c_over_Cn
    holding the same values (the report's strength map is then the LA map);
    the CD-only quantities (energies, t_c, Z*) are null, the bonds all intact,
    the poses those of t = 0, the bond forces the LA's static field.
    """
    from rockcd.core.brazil import brazilian_scene
    from rockcd.core.limit import limit_load
    from rockcd.core.run import CaseResult, load_or_generate_sample
    from rockcd.solver_ext import binding as B

    t0 = time.perf_counter()
    sample = load_or_generate_sample(cfg)
    m = cfg.material
    r = limit_load(sample, m.cn, m.ct, m.mu_wall, theta_deg=cfg.loading.theta)
    rotated = r.sample if r.sample is not None else sample.rotated(cfg.loading.theta)
    scene = brazilian_scene(rotated, cfg.sample.density, cfg.loading.platen_mass)
    d = rotated.diameter
    nb, n = rotated.n_bonds, rotated.n_cells
    lsum = r.summary()
    summary = {
        "method": "limit",
        "F_LA": r.F_LA, "sigma_LA_over_Cn": r.sigma_LA_over_Cn, "lp_status": r.status, "lp_s": r.time_s,
        "F_c": r.F_LA, "F_peak_raw": r.F_LA, "sigma_c": 2.0 * r.F_LA / (math.pi * d),
        "sigma_c_over_Cn": r.sigma_LA_over_Cn,
        "t_c": None, "E_n": None, "E_t": None, "Ec_over_2gamma_d": None, "E_n_at_Fc": None, "E_t_at_Fc": None,
        "E_n_end": None, "E_t_end": None, "Z_star": None,
        "Z0": 2.0 * nb / n, "n_cells": n, "n_bonds": int(nb), "eta": float(cfg.sample.eta),
        "eta_measured": float(rotated.eta_mean), "theta": float(cfg.loading.theta), "seed": int(cfg.sample.seed),
        "steps": 0, "sweeps": 0, "contact_updates": 0,
        "n_top_contacts": lsum["n_top_contacts"], "n_bottom_contacts": lsum["n_bottom_contacts"],
        "D_tension": lsum["D_tension"], "D_shear": lsum["D_shear"], "shear_share": lsum["shear_share"],
        "wall_s": time.perf_counter() - t0, "flags": [],
    }
    bonds = {"state": np.full((nb, 2), B.BOND_INTACT, np.int8), "break_step": np.full((nb, 2), -1, np.int32),
             "g_n": np.zeros((nb, 2)), "g_t": np.zeros((nb, 2)), "force": np.asarray(r.bond_forces, float)}
    pose = np.asarray(scene.arrays.pose, float)
    return CaseResult(cfg, rotated, (), np.zeros((0, 0)), np.zeros(0, B.STEP_STATS_DTYPE), summary, bonds,
                      bonds, pose, pose)


def run_case_worker(case_id: str, cfg_dict: dict, path: str, err_path: str, parent_pid: int | None = None) -> dict:
    """Run one case, write its case file (atomically) or its error record; return a small result dict.

    Never raises for a failing case: the error is written to ``err_path`` and
    returned, so the other cases go on.  A case whose file is already there
    with its hash (a task Dask runs again after a worker was lost) is not
    recomputed.  parent_pid: the sweep process; once it is gone this worker
    stops (see rockcd.core.sweep_guard) and writes nothing more.
    """
    from rockcd.core.config import CaseConfig
    from rockcd.core.sweep_guard import ORPHAN_EXIT, parent_alive, watch_parent

    watch_parent(parent_pid)
    t0 = time.perf_counter()
    case_hash = ""
    try:
        cfg = CaseConfig.from_dict(cfg_dict)
        case_hash = cfg.hash()
        done, _ = _finished_summary(Path(path), case_hash)
        if done is not None:
            return {"case_id": case_id, "status": "flagged" if done["flags"] else "ok", "summary": done,
                    "wall_s": done.get("wall_s"), "reused": True}
        from rockcd.core.case_io import write_case
        from rockcd.core.run import run_case

        result = limit_case(cfg) if cfg.method == "limit" else run_case(cfg, progress=False)
        if not parent_alive(parent_pid):
            os._exit(ORPHAN_EXIT)   # the sweep is gone: nobody would index this file
        write_case(result, path)
    except Exception as exc:  # noqa: BLE001 - one case's failure must not stop the sweep
        wall = time.perf_counter() - t0
        _write_error(Path(err_path), case_id, case_hash, type(exc).__name__, str(exc), traceback.format_exc(),
                     wall)
        return {"case_id": case_id, "status": "error", "error": f"{type(exc).__name__}: {exc}", "wall_s": wall}
    try:
        os.unlink(err_path)  # a stale record from an earlier failed attempt
    except FileNotFoundError:
        pass
    summary = _summary_subset(result.summary)
    return {"case_id": case_id, "status": "flagged" if summary["flags"] else "ok", "summary": summary,
            "wall_s": time.perf_counter() - t0}


# ---------------------------------------------------------------------------
# Progress: a click bar on a terminal, plain log lines otherwise
# ---------------------------------------------------------------------------
class _Progress:
    def __init__(self, enabled: bool, total: int, report: SweepReport):
        self.enabled = enabled
        self.total = total
        self.report = report
        self.done = 0
        self.failed = 0
        self.t0 = time.perf_counter()
        self.bar = None

    def start(self) -> None:
        """Show the bar (on a terminal); lines logged before it are printed in any case."""
        if self.enabled and self.total and sys.stderr.isatty():
            import click

            self.bar = click.progressbar(length=self.total, label=f"sweep {self.report.name}", file=sys.stderr,
                                         show_eta=True, show_pos=True, item_show_func=lambda s: s)
            self.bar.__enter__()

    def log(self, text: str) -> None:
        self.report.log.append(text)
        if self.enabled and self.bar is None:
            print(text, file=sys.stderr, flush=True)

    def eta_text(self) -> str:
        n = self.done + self.failed
        if n == 0 or n >= self.total:
            return ""
        left = (time.perf_counter() - self.t0) / n * (self.total - n)
        return f", ETA {left:.0f} s"

    def case_done(self, cs: CaseStatus) -> None:
        if cs.status == "error":
            self.failed += 1
        else:
            self.done += 1
        if self.bar is not None:
            self.bar.update(1, f"done {self.done} failed {self.failed}")
            return
        n = self.done + self.failed
        if cs.status == "error":
            what = f"FAILED {cs.error}"
        else:
            s = cs.summary or {}
            what = f"{cs.status}  sigma_c/C_n={s.get('sigma_c_over_Cn', float('nan')):.4g}"
            if cs.flags:
                what += f"  flags: {','.join(cs.flags)}"
        wall = f"  {cs.wall_s:.1f} s" if cs.wall_s is not None else ""
        self.log(f"[{n}/{self.total}] {cs.case_id}  {what}{wall}  "
                 f"(done {self.done}, failed {self.failed}{self.eta_text()})")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None


# ---------------------------------------------------------------------------
# The sweep
# ---------------------------------------------------------------------------
def run_sweep(sweep_cfg: SweepConfig, force: bool = False, n_jobs: int | None = None, progress: bool = True,
              dry_run: bool = False) -> SweepReport:
    """Run every case of the sweep that is not finished yet; see the module docstring.

    n_jobs overrides ``execution.n_jobs``.  dry_run lists the cases (and which
    are finished already) without writing anything.  Ctrl-C stops cleanly:
    the report comes back with ``interrupted=True``.
    """
    t0 = time.perf_counter()
    if n_jobs is not None:
        sweep_cfg = with_execution(sweep_cfg, n_jobs=n_jobs)
    ex = sweep_cfg.execution
    out_dir = Path(ex.out_dir)
    cases = sweep_cfg.cases()
    statuses: list[CaseStatus] = []
    notes: list[str] = []
    todo: list[tuple[CaseStatus, dict]] = []
    for case_id, cfg, values in cases:
        cs = CaseStatus(case_id, cfg.hash(), dict(values))
        statuses.append(cs)
        if not force:
            summary, why = _finished_summary(case_path(out_dir, case_id), cs.hash)
            if summary is not None:
                cs.summary, cs.run = summary, "skipped"
                cs.status = "flagged" if summary["flags"] else "ok"
                cs.wall_s = summary.get("wall_s")
                continue
            if why:
                notes.append(why)
        todo.append((cs, cfg.to_dict()))
    n_workers = min(_resolved_n_jobs(ex.n_jobs), max(1, len(todo)))
    report = SweepReport(sweep_cfg.name, out_dir, ex.backend, n_workers, statuses, dry_run=dry_run)
    if dry_run:
        report.wall_s = time.perf_counter() - t0
        return report

    if todo and ex.backend == "dask":
        _require_dask()
    with SweepLock(out_dir), sigterm_as_interrupt():
        check_writable(out_dir / "cases", "case files")
        _run_todo(sweep_cfg, report, statuses, todo, notes, n_workers, progress)
    report.wall_s = time.perf_counter() - t0
    return report


def _require_dask() -> None:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ConfigError(Issue("execution.backend", "invalid", "'dask' needs dask.distributed, which is not "
                                "installed: pip install 'rockcd[dask]' (or \"dask[distributed]\")")) from None


def _run_todo(sweep_cfg: SweepConfig, report: SweepReport, statuses: list[CaseStatus], todo: list, notes: list[str],
              n_workers: int, progress: bool) -> None:
    ex = sweep_cfg.execution
    out_dir = Path(ex.out_dir)
    _atomic_write_text(out_dir / "sweep.yaml", sweep_yaml_text(sweep_cfg))
    _write_index(out_dir, statuses)
    bar = _Progress(progress, len(todo), report)
    for note in notes:
        bar.log(note)
    skipped = len(statuses) - len(todo)
    where = ex.backend if ex.backend == "joblib" else f"dask ({ex.scheduler or 'local cluster'})"
    bar.log(f"sweep {sweep_cfg.name}: {len(statuses)} cases, {skipped} finished already (skipped), "
            f"{len(todo)} to run on {n_workers} {where} worker(s) -> {out_dir}")
    bar.start()
    by_id = {cs.case_id: cs for cs, _ in todo}
    jobs = [(cs.case_id, d, str(case_path(out_dir, cs.case_id).resolve()),
             str(error_path(out_dir, cs.case_id).resolve())) for cs, d in todo]

    def on_result(res: dict) -> None:
        cs = by_id[res["case_id"]]
        cs.status = res["status"]
        cs.run = "skipped" if res.get("reused") else "computed"
        cs.wall_s = res.get("wall_s")
        cs.error = res.get("error")
        cs.summary = res.get("summary")
        _write_index(out_dir, statuses)
        bar.case_done(cs)

    try:
        if jobs:
            if ex.backend == "dask":
                _run_dask(jobs, n_workers, ex.scheduler, on_result, out_dir)
            else:
                _run_joblib(jobs, n_workers, on_result)
    except KeyboardInterrupt:
        report.interrupted = True
    except _Aborted as exc:
        report.aborted = str(exc)
    finally:
        bar.close()
        _write_index(out_dir, statuses)


class _Aborted(RuntimeError):
    """The run could not go on (a worker process died, the cluster went away)."""


def _run_joblib(jobs, n_workers: int, on_result) -> None:
    import joblib
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    gen = joblib.Parallel(n_jobs=n_workers, return_as="generator_unordered")(
        joblib.delayed(run_case_worker)(*job, parent_pid=os.getpid()) for job in jobs)
    try:
        for res in gen:
            on_result(res)
    except TerminatedWorkerError as exc:
        raise _Aborted(f"a worker process died ({str(exc).splitlines()[0]})") from None
    finally:
        close = getattr(gen, "close", None)
        if close is not None:
            close()


def _run_dask(jobs, n_workers: int, scheduler: str | None, on_result, out_dir: Path) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - depends on the environment
        raise ConfigError(Issue("execution.backend", "invalid", "'dask' needs dask.distributed: "
                                "pip install 'rockcd[dask]' (or \"dask[distributed]\")")) from None
    cluster = None
    client = None
    futures = []
    try:
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        futures = [client.submit(run_case_worker, *job, key=f"rockcd-{job[0]}", pure=False) for job in jobs]
        owner = {f.key: job for f, job in zip(futures, jobs)}
        for fut in as_completed(futures):
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker (KilledWorker): record it, go on
                case_id, _, _, err = owner[fut.key]
                msg = f"{type(exc).__name__}: {exc}"
                _write_error(Path(err), case_id, "", type(exc).__name__, str(exc), traceback.format_exc(), 0.0)
                res = {"case_id": case_id, "status": "error", "error": msg, "wall_s": None}
            on_result(res)
    except OSError as exc:  # the scheduler cannot be reached / went away
        raise _Aborted(f"Dask cluster problem: {exc}") from None
    finally:
        if client is not None and futures:
            try:
                client.cancel(futures)
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
