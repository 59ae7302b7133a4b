"""The report's tables (CSV): strength, energy, coordination, runs, cracks, strength_mean, and the replicate
statistics: intervals (mean and 95 % interval per eta, theta) and weibull (rockcd.core.report.stats)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from rockcd.core.report.findings import _energy_shares
from rockcd.core.report.stats import intervals, weibull_table

TABLES = ("strength", "energy", "coordination", "runs")
# ---------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------
_TABLE_COLS = {
    "strength": ["case_id", "eta", "theta", "seed", "n_cells", "F_y", "sigma_y", "sigma_y_over_Cn", "disp_y", "t_y",
                 "sigma_y_offset_spread", "sigma_y_offset_lost", "F_c", "sigma_c", "sigma_c_over_Cn",
                 "sigma_c_censored", "sigma_c_near_miss", "disp_c", "t_c", "flags"],
    "energy": ["case_id", "eta", "theta", "seed", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_y", "E_t_at_y",
               "E_n_at_Fc", "E_t_at_Fc", "E_n_end", "E_t_end", "E_t_over_E_n", "share_before_tc"],
    "coordination": ["case_id", "eta", "theta", "seed", "Z0", "Z_y", "Z_star"],
    "runs": ["case_id", "eta", "theta", "seed", "n_cells", "n_bonds", "wall_s", "steps", "sweeps",
             "contact_updates", "nonconverged_fraction", "flags"],
    "cracks": ["case_id", "eta", "theta", "seed", "broken_traction", "broken_shear", "shear_share", "crack_angle",
               "central_share", "platen_share", "broken_length"],
}


def tables(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    d = _energy_shares(df)
    out = {}
    for name, cols in _TABLE_COLS.items():
        out[name] = pd.DataFrame({c: d[c] if c in d else pd.Series([np.nan] * len(d), dtype=float) for c in cols})
    iv = intervals(d)
    # strength_mean: the peak strength's n, mean and std per (eta, theta), read from the intervals
    # (censored: how many of the n are lower bounds, read at a cut-off; then the mean is one too)
    out["strength_mean"] = iv.reindex(columns=["eta", "theta", "sigma_c_over_Cn_n", "sigma_c_over_Cn_mean",
                                               "sigma_c_over_Cn_std", "sigma_c_over_Cn_censored"]).rename(
        columns={"sigma_c_over_Cn_n": "n", "sigma_c_over_Cn_censored": "censored"})
    out["intervals"] = iv
    out["weibull"] = weibull_table(d)
    return out


