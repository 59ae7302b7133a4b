"""The report's tables (CSV): strength, energy, coordination, runs, cracks, strength_mean."""

from __future__ import annotations

import numpy as np
import pandas as pd

from rockcd.core.report.findings import _energy_shares

TABLES = ("strength", "energy", "coordination", "runs")
# ---------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------
_TABLE_COLS = {
    "strength": ["case_id", "eta", "theta", "seed", "n_cells", "F_c", "sigma_c", "sigma_c_over_Cn", "flags"],
    "energy": ["case_id", "eta", "theta", "seed", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_Fc", "E_t_at_Fc",
               "E_n_end", "E_t_end", "E_t_over_E_n", "share_before_tc"],
    "coordination": ["case_id", "eta", "theta", "seed", "Z0", "Z_star"],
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
    if len(d):
        g = d.groupby(["eta", "theta"])["sigma_c_over_Cn"]
        sm = g.agg(["count", "mean"]).reset_index()
        sm["std"] = g.std(ddof=1).to_numpy() if (sm["count"] > 1).any() else np.nan
        sm.loc[sm["count"] < 2, "std"] = np.nan
        out["strength_mean"] = sm.rename(columns={"count": "n", "mean": "sigma_c_over_Cn_mean",
                                                  "std": "sigma_c_over_Cn_std"})
    else:
        out["strength_mean"] = pd.DataFrame(columns=["eta", "theta", "n", "sigma_c_over_Cn_mean",
                                                     "sigma_c_over_Cn_std"])
    return out


