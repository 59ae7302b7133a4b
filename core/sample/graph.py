"""The bond graph of a sample: which cells are still held together, through which interfaces.

The sample layer's own helper (the failure detector, the pictures and the
sample checks all use it): cells are connected through interfaces with at
least one intact bond point.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rockcd.solver_ext.binding import BOND_INTACT


def holding(bond_state) -> np.ndarray:
    """(n_interfaces,) True where an interface still has an intact point (state: (n, 2) per point)."""
    return (np.asarray(bond_state).reshape(-1, 2) == BOND_INTACT).any(axis=1)


def fragments(n_cells: int, bonds, bond_state) -> np.ndarray:
    """(n_cells,) fragment id of each cell, 0 the largest fragment, then by
    decreasing size (ties: lowest cell index first).

    Cells are connected through interfaces with at least one intact point.
    """
    bonds = np.asarray(bonds).reshape(-1, 2)
    p = bonds[holding(bond_state)]
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n_cells, n_cells))
    _, labels = connected_components(g, directed=False)
    sizes = np.bincount(labels)
    first = np.full(sizes.size, n_cells)
    np.minimum.at(first, labels, np.arange(n_cells))
    order = np.lexsort((first, -sizes))          # largest first, then by first cell
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return rank[labels].astype(np.int32)


def intact_state(n_bonds: int) -> np.ndarray:
    """(n_bonds, 2) the bond state of a sample with every point intact."""
    return np.full((n_bonds, 2), BOND_INTACT, dtype=np.int32)
