"""The report of a sweep: tables, the paper's figures, and a verdict on each finding.

``make_report(results_dir)`` reads the case files of a sweep's results
directory (docs/sweeps.md) and writes ``results_dir/report/``:

- tables (CSV): ``strength.csv``, ``energy.csv``, ``coordination.csv``,
  ``runs.csv`` (one row per case), ``strength_mean.csv`` (per eta, theta:
  mean and std over replicates) and ``cracks.csv`` (the crack measures the
  failure-mode rule uses);
- figures (PNG and PDF): ``samples``, ``strength``, ``failure_patterns``,
  ``energy_evolution``, ``energy_totals``, ``coordination``;
- ``findings.json`` and ``index.html``: everything above in one
  self-contained page (images embedded), with the section "Findings of the
  paper (docs/model.md §6)" that judges each finding from these data.

Each finding is decided by one small function ``finding1(df)`` ..
``finding8(df)`` on the per-case table, with its thresholds as module
constants, stated in the HTML next to the verdict.  A case file that is
missing or corrupt is reported and left out.

One module per job: :mod:`~rockcd.core.report.findings` (the rules),
:mod:`~rockcd.core.report.load` (reading the results directory),
:mod:`~rockcd.core.report.tables`, :mod:`~rockcd.core.report.figures`,
:mod:`~rockcd.core.report.html` and :mod:`~rockcd.core.report.make` (the
whole report).
"""

from rockcd.core.report.figures import FIGURES
from rockcd.core.report.findings import (FINDING_TEXT, FINDINGS, NOT_ENOUGH, NOT_SUPPORTED, SUPPORTED, Finding, evaluate,
                                         finding1, finding2, finding3, finding4, finding5, finding6, finding7,
                                         finding8)
from rockcd.core.report.load import Results, crack_measures, load_results
from rockcd.core.report.make import make_report
from rockcd.core.report.tables import TABLES

__all__ = ["Finding", "Results", "evaluate", "load_results", "make_report", "FINDINGS", "FINDING_TEXT", "SUPPORTED",
           "NOT_SUPPORTED", "NOT_ENOUGH", "crack_measures", "FIGURES", "TABLES"] + [f"finding{i}" for i in range(1, 9)]
