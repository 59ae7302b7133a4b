"""Argument checks of the sample generator, against the config schema's specs (one table of
bounds and defaults for ``rockcd mesh``, ``generate_sample`` and a case's ``sample`` section)."""

from __future__ import annotations

import numpy as np

from rockcd.core.config import check_value, field_spec

ETA_MIN, ETA_MAX = field_spec("sample.eta").lo, field_spec("sample.eta").hi
N_CELLS_MIN, N_CELLS_MAX = field_spec("sample.n_cells").lo, field_spec("sample.n_cells").hi
DEFAULT_SEED = field_spec("sample.seed").default
DEFAULT_N_REF_CELLS = field_spec("sample.n_cells").default
DEFAULT_LLOYD_TOL = field_spec("sample.lloyd_tol").default


def check_eta(eta) -> float:
    return check_value("sample.eta", eta, "eta")


def check_diameter(diameter) -> float:
    return check_value("sample.diameter", diameter, "diameter")


def check_seed(seed) -> int:
    return check_value("sample.seed", seed, "seed")


def check_lloyd_tol(lloyd_tol) -> float:
    return check_value("sample.lloyd_tol", lloyd_tol, "lloyd_tol")


def check_count(n, name: str) -> int:
    """A cell count (an integer-valued float is accepted) within the schema's n_cells bounds."""
    if isinstance(n, float) and n.is_integer():
        n = int(n)
    if isinstance(n, np.integer):
        n = int(n)
    return check_value("sample.n_cells", n, name)
