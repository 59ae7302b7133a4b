"""Argument checks of the sample generator, against the config schema's specs (one table of
bounds and defaults for ``rockcd mesh``, ``generate_sample`` and a case's ``sample`` section)."""

from __future__ import annotations

import numpy as np

from rockcd.core.config import check_value, field_spec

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


class SampleError(ValueError):
    """A sample that cannot be loaded between the platens; the message says why."""


def check_load_path(sample, rel_tol: float = 1e-6, where: str = "the sample") -> None:
    """SampleError unless bonds join a cell touching the top platen to one touching the bottom platen.

    The platens are the lines through the sample's highest and lowest vertices
    (vertices within rel_tol d of them touch). Without such a bond path the
    platens press on loose cells, or on one cell alone: whatever load that
    carries is not the strength of a bonded sample (a one-cell sample gave
    sigma_c / C_n = 260,764 with no flag).
    """
    from rockcd.core.failure import fragments
    from rockcd.solver_ext.binding import BOND_INTACT

    n = sample.n_cells
    y = sample.vertices[:, 1]
    tol = rel_tol * sample.diameter
    owner = np.repeat(np.arange(n), np.diff(sample.offsets))
    top = np.unique(owner[y >= y.max() - tol])
    bottom = np.unique(owner[y <= y.min() + tol])
    if sample.n_bonds == 0:
        raise SampleError(f"{where} has {n} cell(s) and no bond: there is no bonded path between the platens, "
                          "so no strength to measure")
    label = fragments(n, sample.bonds, np.full((sample.n_bonds, 2), BOND_INTACT))
    size = np.bincount(label)
    joined = set(label[top][size[label[top]] > 1]) & set(label[bottom][size[label[bottom]] > 1])
    if not joined:
        raise SampleError(f"{where}: no chain of bonded cells joins a cell touching the top platen to one touching "
                          "the bottom platen: the sample falls apart under load, there is no strength to measure")
