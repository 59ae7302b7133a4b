"""Running a sweep: every case not finished yet, on joblib processes or a Dask cluster."""

from __future__ import annotations

import os
import signal
import time
import traceback
from pathlib import Path
from typing import Any, NamedTuple

import joblib
from joblib.externals.loky.process_executor import TerminatedWorkerError

from rockcd.core.config import ConfigError, Issue, SweepConfig
from rockcd.core.config.inputs import pinned_digests
from rockcd.core.files import atomic_write_text, remove_temp_files
from rockcd.core.progress import Progress
from rockcd.core.sweep.inputs import changed_inputs, digests_of, read_samples, replanned
from rockcd.core.sweep.status import CaseStatus, SweepReport
from rockcd.core.sweep.store import (case_path, error_path, finished_summary, resolved_n_jobs, sweep_yaml_text,
                                     with_execution, write_index)
from rockcd.core.run import available_cores
from rockcd.core.sweep.worker import run_case_worker, write_error
from rockcd.core.interrupt import checkpoint, interrupt_guard
from rockcd.core.sweep.guard import SweepLock, check_writable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)   # each stops a sweep as Ctrl-C does


def run_sweep(sweep_cfg: SweepConfig, force: bool = False, n_jobs: int | None = None, progress: bool = True,
              dry_run: bool = False) -> SweepReport:
    """Run every case of the sweep that is not finished yet; see the module docstring.

    n_jobs overrides ``execution.n_jobs``.  dry_run lists the cases (and which
    are finished already) without writing anything.  Ctrl-C stops cleanly:
    the report comes back with ``interrupted=True``.  Each sample file is read
    once, here: the cases are hashed with the digest of those bytes and run on
    them (rockcd.core.sweep.inputs); one replaced meanwhile is reported in
    ``report.inputs_changed``.
    """
    t0 = time.perf_counter()
    if n_jobs is not None:
        sweep_cfg = with_execution(sweep_cfg, n_jobs=n_jobs)
    samples = read_samples(sweep_cfg)
    digests = digests_of(samples)
    sweep_cfg = replanned(sweep_cfg, digests)
    ex = sweep_cfg.execution
    out_dir = Path(ex.out_dir)
    cases = sweep_cfg.cases()
    statuses: list[CaseStatus] = []
    notes: list[str] = []
    todo: list[tuple[CaseStatus, dict, Any]] = []
    with pinned_digests(digests):   # the hashes of the files as read
        for case_id, cfg, values in cases:
            cs = CaseStatus(case_id, cfg.hash(), dict(values))
            statuses.append(cs)
            if not force:
                summary, why = finished_summary(case_path(out_dir, case_id), cs.hash)
                if summary is not None:
                    cs.finished(summary, "skipped")
                    continue
                if why:
                    notes.append(why)
            todo.append((cs, cfg.to_dict(), samples.get(cfg.sample.file)))
    n_workers = min(resolved_n_jobs(ex.n_jobs), max(1, len(todo)))
    report = SweepReport(sweep_cfg.name, out_dir, ex.backend, n_workers, statuses, dry_run=dry_run)
    if dry_run:
        report.wall_s = time.perf_counter() - t0
        return report

    if todo and ex.backend == "dask":
        _require_dask()
    # one sweep per directory; Ctrl-C, SIGTERM and SIGHUP stop it at a safe point (rockcd.core.interrupt)
    try:
        with SweepLock(out_dir), interrupt_guard(STOP_SIGNALS):
            check_writable(out_dir / "cases", "case files")
            _run_todo(sweep_cfg, report, statuses, todo, notes, n_workers, progress, reuse=not force)
    finally:
        report.inputs_changed = changed_inputs(digests)
    report.wall_s = time.perf_counter() - t0
    return report


def _require_dask() -> None:
    """ConfigError now, before any work, when the dask backend is asked for and not installed."""
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise ConfigError(Issue("execution.backend", "invalid", "'dask' needs dask.distributed, which is not "
                                "installed: pip install 'rockcd[dask]' (or \"dask[distributed]\")"))


def _run_todo(sweep_cfg: SweepConfig, report: SweepReport, statuses: list[CaseStatus], todo: list, notes: list[str],
              n_workers: int, progress: bool, reuse: bool = True) -> None:
    """Run the cases to do; reuse: a worker may serve a finished case file of the same hash (false: --force)."""
    ex = sweep_cfg.execution
    out_dir = Path(ex.out_dir)
    atomic_write_text(out_dir / "sweep.yaml", sweep_yaml_text(sweep_cfg))
    write_index(out_dir, statuses)
    bar = Progress(progress, f"sweep {report.name}", len(todo), counts=True, line_every=None,
                   on_log=report.log.append)
    tally = {"done": 0, "failed": 0}
    for note in notes:
        bar.log(note)
    skipped = len(statuses) - len(todo)
    where = ex.backend if ex.backend == "joblib" else f"dask ({ex.scheduler or 'local cluster'})"
    bar.log(f"sweep {sweep_cfg.name}: {len(statuses)} cases, {skipped} finished already (skipped), "
            f"{len(todo)} to run on {n_workers} {where} worker(s) -> {out_dir}")
    bar.start()
    by_id = {cs.case_id: cs for cs, _, _ in todo}
    cores = case_cores(ex, n_workers)
    jobs = [_Job((cs.case_id, d, str(case_path(out_dir, cs.case_id).resolve()),
                  str(error_path(out_dir, cs.case_id).resolve()), reuse),
                 {"expected_hash": cs.hash, "sample": sample, "threads": ex.threads, "cores": cores}) for cs, d, sample in todo]

    def on_result(res: dict) -> None:
        cs = by_id[res["case_id"]]
        cs.status = res["status"]
        cs.run = "skipped" if res.get("reused") else "computed"
        cs.wall_s = res.get("wall_s")
        cs.error = res.get("error")
        cs.summary = res.get("summary")
        write_index(out_dir, statuses)
        _case_done(bar, tally, cs)
        checkpoint()   # a Ctrl-C whose first KeyboardInterrupt was lost stops here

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
        if report.interrupted or report.aborted:
            _collect_unreported(todo, out_dir)
        if jobs and not (ex.backend == "dask" and ex.scheduler):
            # the local workers are gone (finished, or killed and joined on a stop): a temporary file in
            # their folders is one a killed worker left mid-write
            for folder in ("cases", "errors"):
                remove_temp_files(out_dir / folder)
        try:
            write_index(out_dir, statuses)
        finally:
            # this process holds the directory's lock, so it is the only writer of these two files: a
            # temporary file of theirs is one a killed sweep left, or one a stop cut off (CI once found a
            # .index.csv.*.tmp after a SIGTERM, not reproduced in 70 stressed stops since); removed even
            # when a second signal cuts write_index short
            remove_temp_files(out_dir, names=("index.csv", "sweep.yaml"))


def case_cores(ex, n_workers: int) -> int:
    """The cores each case may use for its banded sweeps when execution.threads is null: this
    machine's cores over the workers running at once, so that cases get cores first (1 on a remote
    Dask cluster, whose cores this process does not know). rockcd.core.run.sweep_threads then gives
    a small disc, or an interleaved sweep, one thread."""
    if ex.backend == "dask" and ex.scheduler:
        return 1
    return max(1, available_cores() // max(1, n_workers))


def _collect_unreported(todo, out_dir: Path) -> None:
    """After a stop: a case a worker finished and wrote while the sweep was stopping (its result
    never arrived) is recorded from its file, so index.csv agrees with cases/."""
    for cs, _, _ in todo:
        if cs.run == "todo":
            summary, _ = finished_summary(case_path(out_dir, cs.case_id), cs.hash)
            if summary is not None:
                cs.finished(summary, "computed")


class _Aborted(RuntimeError):
    """The run could not go on (a worker process died, the cluster went away)."""


class _Job(NamedTuple):
    """One case for a worker: run_case_worker(*args, **kw)."""

    args: tuple      # case_id, config dict, case file path, error record path, reuse
    kw: dict         # expected_hash, sample (the sample file's Sample as the sweep read it, or None)

    @property
    def case_id(self) -> str:
        return self.args[0]

    @property
    def err_path(self) -> str:
        return self.args[3]


def _run_joblib(jobs, n_workers: int, on_result) -> None:
    gen = joblib.Parallel(n_jobs=n_workers, return_as="generator_unordered")(
        joblib.delayed(run_case_worker)(*job.args, **job.kw, parent_pid=os.getpid()) for job in jobs)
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
    from distributed import Client, LocalCluster, as_completed  # optional; _require_dask checked it is there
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
        futures = [client.submit(run_case_worker, *job.args, **job.kw, key=f"rockcd-{job.case_id}", pure=False)
                   for job in jobs]
        owner = {f.key: job for f, job in zip(futures, jobs)}
        for fut in as_completed(futures):
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker (KilledWorker): record it, go on
                job = owner[fut.key]
                case_id = job.case_id
                msg = f"{type(exc).__name__}: {exc}"
                write_error(Path(job.err_path), case_id, job.kw["expected_hash"], type(exc).__name__, str(exc),
                            traceback.format_exc(), 0.0)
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



def _case_done(bar: Progress, tally: dict, cs: CaseStatus) -> None:
    """One finished case: the bar moves on a terminal, a line is logged otherwise."""
    tally["failed" if cs.status == "error" else "done"] += 1
    n = tally["done"] + tally["failed"]
    if bar.bar is not None:
        bar.update(n, f"done {tally['done']} failed {tally['failed']}")
        return
    if cs.status == "error":
        what = f"FAILED {cs.error}"
    else:
        s = cs.summary or {}
        sigma = s.get("sigma_c_over_Cn")
        what = f"{cs.status}  sigma_c/C_n={float('nan') if sigma is None else sigma:.4g}"
        if cs.flags:
            what += f"  flags: {','.join(cs.flags)}"
    wall = f"  {cs.wall_s:.1f} s" if cs.wall_s is not None else ""
    bar.log(f"[{n}/{bar.total}] {cs.case_id}  {what}{wall}  "
            f"(done {tally['done']}, failed {tally['failed']}{bar.eta_text(n)})")
