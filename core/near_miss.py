"""Whether a finished case's sigma_c rests on a near miss of the collapse rule, read from its stored series.

The collapse is declared at the first armed step whose raw reaction falls below (1 - FAILURE_DROP) of
its running peak (rockcd.core.failure). The reaction of a crushing disc jitters from step to step, so a
dip that stays just above that line and recovers lets the run go on, harden, and report a higher
sigma_c; a run that dips a little deeper there (another tolerance, another contact order) stops and
reports the lower one (docs/paper_study.md: one velocity-test sigma_c moved by 63 % between
tolerances so). This module finds, on the stored curve up to the collapse, the first armed step that
came within ``margin`` of the line and after which the reaction climbed back to a new peak, and
reads the sigma_c the summary's own rule (rockcd.core.measure.peak_fields) gives with the collapse
at that step. Nothing here changes a summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rockcd.core.config import CaseConfig
from rockcd.core.failure import FAILURE_DROP
from rockcd.core.measure import PLATEAU_TOL, SMOOTH_TRAVEL, peak_fields, reaction_curve
from rockcd.core.yield_offset import same_reading

MARGIN = 0.05     # a dip below (1 - FAILURE_DROP + MARGIN) of the running peak is a near miss


@dataclass(frozen=True)
class NearMiss:
    """The first near miss before the collapse: its ratio to the running peak, travel [m], time [s],
    and sigma_c / C_n as the run would have read it had the collapse been declared there."""

    ratio: float
    travel: float
    time: float
    sigma_c_there: float
    sigma_c: float                      # the summary's

    @property
    def rise(self) -> float:
        """sigma_c / the sigma_c the near miss would have given, less one."""
        return self.sigma_c / self.sigma_c_there - 1.0


def near_miss_of_series(cfg: CaseConfig, columns: list, series: np.ndarray, s: dict, diameter: float,
                        n_bonds: int, margin: float = MARGIN, where: str = "the case") -> NearMiss | None:
    """The first near miss of the drop rule on a run's series (rows in time, ``columns`` its names) up to
    its collapse (summary ``s``: t_fail, F_dead, load_start), None when there is none, when the run did
    not collapse, or when it reported no sigma_c. ValueError when the stored curve does not give the
    summary's own F_c back (a thinned series, another version of the rule)."""
    if not 0 < margin < FAILURE_DROP:
        raise ValueError(f"the margin must lie in (0, {FAILURE_DROP}), got {margin!r}")
    t_fail = s.get("t_fail")
    sigma_c = s.get("sigma_c_over_Cn")
    if t_fail is None or sigma_c is None or not math.isfinite(float(sigma_c)) or s.get("failure_rule") is None:
        return None
    col = {c: k for k, c in enumerate(columns)}
    rows = np.asarray(series, dtype=np.float64)
    if rows.ndim != 2 or len(rows) == 0:
        raise ValueError(f"the time series has shape {rows.shape}: no curve to read")
    f_dead = float(s.get("F_dead") or 0.0)
    load_start = float(s.get("load_start") or 0.0)
    settled = None if not cfg.loading.gravity else "not_settled" not in s.get("flags", [])

    def sigma_at(t, rule):
        reaction = reaction_curve(cfg, rows, col, f_dead, t, load_start)
        fields, _, _ = peak_fields(cfg, rows, col, reaction, f_dead=f_dead, t_fail=t, rule=rule, yielded=True,
                                   diameter=diameter, plateau_tol=PLATEAU_TOL, settled=settled)
        return fields["sigma_c_over_Cn"]

    own = sigma_at(t_fail, s["failure_rule"])
    if not same_reading(own, float(s["sigma_c_over_Cn"])):
        raise ValueError(f"{where}: sigma_c read again at the run's own collapse ({own!r} C_n) is not the summary's "
                         f"({s['sigma_c_over_Cn']!r}): the series is not the curve the run read it on")
    t, u = rows[:, col["time"]], rows[:, col["disp"]]
    F = rows[:, col["F_fixed"]] - f_dead
    t_load = t - load_start
    if cfg.loading.mode == "velocity":          # the drop rule's arming (rockcd.core.failure.Watch.observe)
        armed = ((t_load >= cfg.loading.velocity_ramp) & (u >= SMOOTH_TRAVEL * cfg.delta_c)
                 & (rows[:, col["n_intact_points"]] < 2 * n_bonds))
    else:
        armed = t_load > 0.0
    peak = np.maximum.accumulate(np.maximum(F, 0.0))
    k_fail = int(np.nonzero(t <= t_fail)[0][-1])
    floor = 1e-3 * cfg.material.cn * diameter
    close = armed & (peak > floor) & (F < (1.0 - FAILURE_DROP + margin) * peak)
    # the largest reaction after each row, up to the collapse: a dip recovered if it reaches the peak again
    later = np.append(np.maximum.accumulate(F[k_fail:0:-1])[::-1], -np.inf)[:k_fail]
    hit = np.flatnonzero(close[:k_fail] & (later >= peak[:k_fail]))
    if not hit.size:
        return None
    k = int(hit[0])
    return NearMiss(ratio=float(F[k] / peak[k]), travel=float(u[k]), time=float(t[k]),
                    sigma_c_there=float(sigma_at(float(t[k]), "drop")), sigma_c=float(sigma_c))
