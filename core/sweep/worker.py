"""The worker of a sweep: runs one case (in a joblib process or on a Dask worker), writes its
case file or its error record, never raises for a failing case."""

from __future__ import annotations

import os
import time
import traceback
from pathlib import Path

from rockcd.core.case_io import write_case
from rockcd.core.config import CaseConfig
from rockcd.core.config.inputs import pinned_digests
from rockcd.core.files import atomic_write_text, json_text
from rockcd.core.interrupt import protected
from rockcd.core.methods import run_method
from rockcd.core.sample.io import FILE_DIGEST, load_any
from rockcd.core.sweep.store import finished_summary, summary_subset
from rockcd.core.sweep.guard import ORPHAN_EXIT, parent_alive, watch_parent
from rockcd.core.sweep.status import finished_status


def write_error(err_path: Path, case_id: str, case_hash: str, exc_type: str, message: str, tb: str,
                 wall_s: float) -> None:
    record = {"case_id": case_id, "hash": case_hash, "type": exc_type, "message": message,
              "traceback": tb, "wall_s": round(wall_s, 3), "host": os.uname().nodename, "pid": os.getpid(),
              "time": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    atomic_write_text(err_path, json_text(record, indent=2) + "\n")




class InputChanged(ValueError):
    """A case's input file no longer holds the content the sweep planned the case with."""


def run_case_worker(case_id: str, cfg_dict: dict, path: str, err_path: str, reuse: bool = True,
                    parent_pid: int | None = None, expected_hash: str | None = None, sample=None,
                    threads: int | None = None, cores: int | None = None) -> dict:
    """Run one case, write its case file (atomically) or its error record; return a small result dict.

    Never raises for a failing case: the error is written to ``err_path`` and
    returned, so the other cases go on.  A case whose file is already there
    with its hash (a task Dask runs again after a worker was lost) is not
    recomputed, unless ``reuse`` is false (``rockcd sweep --force``).  parent_pid: the sweep process; once it is gone this worker
    stops (rockcd.core.sweep.guard) and writes nothing more.

    sample: the case's sample file as the sweep read it (a Sample carrying the digest of those bytes);
    without it the file is read here, once. The case is hashed with that digest, and expected_hash (the
    hash the sweep planned the case with) must match it: a sample file replaced since is an error
    (InputChanged), never a case computed on one content and filed under the other's hash.
    threads, cores: of the case's banded sweeps (rockcd.core.run.sweep_threads; no result depends on them).
    """
    watch_parent(parent_pid)
    t0 = time.perf_counter()
    case_hash = ""
    try:
        cfg = CaseConfig.from_dict(cfg_dict)
        if sample is None and cfg.sample.file:
            sample = load_any(cfg.sample.file)
        digest = sample.params.get(FILE_DIGEST) if sample is not None and cfg.sample.file else None
        with pinned_digests({cfg.sample.file: digest} if digest else {}):
            case_hash = cfg.hash()
            if expected_hash is not None and case_hash != expected_hash:
                raise InputChanged(f"sample.file {cfg.sample.file} changed since the sweep planned this case: it "
                                   f"now holds {digest}; run the sweep again to compute the cases of its content")
            done = finished_summary(Path(path), case_hash)[0] if reuse else None
            if done is not None:
                return _finished(case_id, done, done.get("wall_s"), reused=True)
            # a Ctrl-C during the run stops it at its next chunk; one during the writing, once written
            with protected():
                result = run_method(cfg, sample=sample, progress=False, threads=threads, cores=cores)
                if not parent_alive(parent_pid):
                    os._exit(ORPHAN_EXIT)   # the sweep is gone: nobody would index this file
                write_case(result, path)
    except Exception as exc:  # noqa: BLE001 - one case's failure must not stop the sweep
        wall = time.perf_counter() - t0
        msg = f"{type(exc).__name__}: {exc}"
        try:
            write_error(Path(err_path), case_id, case_hash, type(exc).__name__, str(exc), traceback.format_exc(),
                        wall)
        except OSError as exc2:   # a full disk takes the error record too: the message still reaches the index
            msg += f" (the error record could not be written either: {exc2})"
        return {"case_id": case_id, "status": "error", "error": msg, "wall_s": wall}
    try:
        os.unlink(err_path)  # a stale record from an earlier failed attempt
    except FileNotFoundError:
        pass
    return _finished(case_id, summary_subset(result.summary), time.perf_counter() - t0)


def _finished(case_id: str, summary: dict, wall_s: float | None, **extra) -> dict:
    """The result dict of a case that finished (now, or before: ``reused=True``)."""
    return {"case_id": case_id, "status": finished_status(summary), "summary": summary, "wall_s": wall_s, **extra}


