"""The FCLIB format's names, and the assembled problem: H, M^-1 and the Delassus operator W."""

from __future__ import annotations

import numpy as np
from scipy import sparse

FORMAT = "rockcd-fclib"
FORMAT_VERSION = 1
QUAD_NORM = "Quad: sqrt(sum_c dr_c.W_cc dr_c / sum_c r_c.W_cc r_c), dr_c = change of contact c's impulse over the last sweep"


class FclibError(ValueError):
    """An FCLIB file is missing, truncated, not FCLIB, or cannot be exported/solved."""


# ---------------------------------------------------------------------------
# assembly from the rows of rcd_world_get_problem


def contact_matrix(rows: dict, n_bodies: int) -> sparse.csr_matrix:
    """H: (3 n_bodies, 2 m); column 2c (2c+1) maps body velocities to u_n (u_t) of row c.

    u = H^T v with v = (vx_0, vy_0, w_0, vx_1, ...): u_n = n.(v_b - v_a) + cnb w_b - cna w_a.
    """
    jac = np.asarray(rows["jac"], float)
    ab = np.asarray(rows["bodies"], np.int64)
    m = len(jac)
    cols, rr, vals = [], [], []
    for d, (ex, ey, ca, cb) in enumerate(((0, 1, 4, 6), (2, 3, 5, 7))):  # normal, tangent
        col = 2 * np.arange(m) + d
        for sign, body, cr in ((1.0, ab[:, 1], cb), (-1.0, ab[:, 0], ca)):
            for k, comp in enumerate((jac[:, ex], jac[:, ey], jac[:, cr])):
                rr.append(3 * body + k)
                cols.append(col)
                vals.append(sign * comp)
    H = sparse.coo_matrix((np.concatenate(vals), (np.concatenate(rr), np.concatenate(cols))),
                          shape=(3 * n_bodies, 2 * m)).tocsr()
    H.eliminate_zeros()
    return H


def inverse_mass_matrix(inv_mass: np.ndarray) -> sparse.csr_matrix:
    """M^-1: (3 n_bodies,)^2 block diagonal [[axx, axy, 0], [axy, ayy, 0], [0, 0, inv_i]]."""
    im = np.asarray(inv_mass, float)
    nb = len(im)
    blocks = np.zeros((nb, 3, 3))
    blocks[:, 0, 0], blocks[:, 0, 1], blocks[:, 1, 0] = im[:, 0], im[:, 1], im[:, 1]
    blocks[:, 1, 1], blocks[:, 2, 2] = im[:, 2], im[:, 3]
    return sparse.block_diag(list(blocks), format="csr") if nb else sparse.csr_matrix((0, 0))


def delassus(H: sparse.spmatrix, Minv: sparse.spmatrix) -> sparse.csr_matrix:
    """W = H^T M^-1 H, symmetrised against round-off, canonical CSR."""
    W = (H.T @ (Minv @ H)).tocsr()
    W = ((W + W.T) * 0.5).tocsr()
    W.eliminate_zeros()
    W.sort_indices()
    return W


def reduced_dofs(inv_mass: np.ndarray):
    """Coordinates in which M is invertible: per body, the eigenvectors of its M^-1 block
    with a non-zero eigenvalue (3 for a free body, 1 along the drive for a force-driven
    platen, none for fixed or velocity-driven ones). Returns E (3 nb, nd) and lam (nd,)."""
    rows, cols, vals, lam = [], [], [], []
    nd = 0
    for i, (axx, axy, ayy, ii) in enumerate(np.asarray(inv_mass, float)):
        blk = np.array([[axx, axy, 0.0], [axy, ayy, 0.0], [0.0, 0.0, ii]])
        ev, vec = np.linalg.eigh(blk)
        keep = ev > 1e-12 * max(ev.max(), 0.0) if ev.max() > 0 else np.zeros(3, bool)
        for k in np.flatnonzero(keep):
            for d in range(3):
                if vec[d, k] != 0.0:
                    rows.append(3 * i + d)
                    cols.append(nd)
                    vals.append(vec[d, k])
            lam.append(ev[k])
            nd += 1
    E = sparse.coo_matrix((vals, (rows, cols)), shape=(3 * len(inv_mass), nd)).tocsr()
    return E, np.asarray(lam)


