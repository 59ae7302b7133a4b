"""The result of one case, whichever method made it (what rockcd.core.case_io writes)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rockcd.core.config import CaseConfig


@dataclass
class CaseResult:
    config: CaseConfig
    sample: object                  # the rotated Sample
    columns: tuple
    series: np.ndarray              # (n_rows, n_columns), see solver_ext columns
    stats: np.ndarray               # per-step solver statistics
    summary: dict
    bonds_at_failure: dict
    bonds_end: dict
    pose_at_failure: np.ndarray
    pose_end: np.ndarray
    snapshots: list = field(default_factory=list)  # (step, time, pose (n,3), bond state (nb,2))
    contacts_end: dict = field(default_factory=dict)
