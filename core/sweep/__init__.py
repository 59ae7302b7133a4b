"""Studies: every case of a sweep config, run in parallel, resumable.

``run_sweep(sweep_cfg)`` runs the cases of a :class:`~rockcd.core.config.SweepConfig`
(joblib processes on this machine, or a Dask distributed cluster) and keeps
the results directory up to date as they arrive (docs/sweeps.md)::

    out_dir/sweep.yaml            the resolved config (every key written out)
    out_dir/cases/<case_id>.h5    one case file per finished case (written atomically
                                  by the worker as soon as the case is done)
    out_dir/errors/<case_id>.json a case that raised: exception type, message, traceback
    out_dir/index.csv             one row per case: id, hash, grid values, status, key numbers

A case of ``method: limit`` computes the limit-analysis load instead of a
contact-dynamics run (:func:`rockcd.core.methods.limit_case`) and is written as a case file too.

Resume: a case whose file exists, is readable and carries the case's hash is
skipped (``force=True`` recomputes).  A case that errored is retried on the
next run.  Since each case is on disk the moment it is done, Ctrl-C, a killed
worker or a lost machine lose only the cases that were running.

One module per job: :mod:`~rockcd.core.sweep.status` (where each case
stands, the run's report), :mod:`~rockcd.core.sweep.store` (the results
directory: paths, sweep.yaml, index.csv, finished cases),
:mod:`~rockcd.core.sweep.worker` (one case, in a worker process),
:mod:`~rockcd.core.sweep.runner` (the run: joblib or Dask).
"""

from rockcd.core.sweep.runner import run_sweep
from rockcd.core.sweep.status import (EXIT_ABORTED, EXIT_CAP, EXIT_INTERRUPTED, INDEX_SUMMARY_KEYS, CaseStatus,
                                      SweepReport)
from rockcd.core.sweep.store import case_path, error_path, read_index, sweep_yaml_text, with_execution
from rockcd.core.sweep.worker import run_case_worker

__all__ = ["CaseStatus", "SweepReport", "run_sweep", "with_execution", "case_path", "error_path", "read_index",
           "sweep_yaml_text", "run_case_worker", "INDEX_SUMMARY_KEYS", "EXIT_CAP", "EXIT_INTERRUPTED",
           "EXIT_ABORTED"]
