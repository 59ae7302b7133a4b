"""An eta x theta strength map by limit analysis (docs/limit.md, "Speed"), made of a case's own pieces.

Each point is the LP a case of ``method: limit`` solves (rockcd.core.methods.limit_case),
without its case file: the case schema validates the inputs, the case's sample rule makes
each eta's sample once (:func:`rockcd.core.sample.load_or_generate_sample`: eta = 1 has
``n_cells`` cells, eta > 1 matches its total bond length), and :func:`limit_load_for`
solves the sample rotated by each theta. ``rockcd sweep`` with ``method: limit`` gives the
same loads as resumable case files, with the report.
"""

from __future__ import annotations

import time

import pandas as pd

from rockcd.core.config import CaseConfig
from rockcd.core.limit.lp import limit_load_for
from rockcd.core.sample import load_or_generate_sample

__all__ = ["limit_map", "MAP_COLUMNS"]

MAP_COLUMNS = ["eta", "theta", "F_LA", "sigma_LA_over_Cn", "time_s", "mesh_s", "n_cells", "n_bonds", "shear_share",
               "status"]


def limit_map(etas, thetas, n_cells: int = 400, seed: int = 1, cn: float = 1e4, ct: float = 1e4,
              mu_wall: float = 0.5, diameter: float = 1.0, lloyd_tol: float = 1e-4, platen_tol=None,
              samples: dict | None = None) -> pd.DataFrame:
    """An eta x theta strength map by limit analysis: a pandas DataFrame, one row per (eta, theta).

    The arguments are the case keys sample.n_cells, seed, diameter, lloyd_tol,
    material.cn, ct, mu_wall and loading.theta (a bad value raises the case's
    ConfigError); platen_tol [m] as for limit_load. ``samples`` may map
    eta -> an unrotated Sample to use instead of generating one.
    Columns (MAP_COLUMNS): eta, theta, F_LA, sigma_LA_over_Cn, time_s (the
    LP), mesh_s (making that eta's sample, on its first row: 0 when this
    process had made it already), n_cells, n_bonds, shear_share, status.
    """
    rows = []
    for eta in etas:
        eta = float(eta)
        case = CaseConfig.from_dict({
            "sample": {"eta": eta, "n_cells": n_cells, "seed": seed, "diameter": diameter, "lloyd_tol": lloyd_tol},
            "material": {"cn": cn, "ct": ct, "mu_wall": mu_wall}})
        t0 = time.perf_counter()
        smp = samples[eta] if samples is not None and eta in samples else load_or_generate_sample(case)
        mesh_s = time.perf_counter() - t0
        for k, theta in enumerate(thetas):
            r = limit_load_for(smp, case.with_overrides({"loading.theta": float(theta)}), platen_tol=platen_tol)
            rows.append({"eta": eta, "theta": float(theta), "F_LA": r.F_LA,
                         "sigma_LA_over_Cn": r.sigma_LA_over_Cn, "time_s": r.time_s,
                         "mesh_s": mesh_s if k == 0 else 0.0, "n_cells": r.n_cells, "n_bonds": r.n_bonds,
                         "shear_share": r.summary()["shear_share"], "status": r.status})
    return pd.DataFrame(rows, columns=MAP_COLUMNS)
