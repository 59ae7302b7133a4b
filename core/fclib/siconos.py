"""Load an FCLIB 2D local problem into Siconos without Siconos' own FCLIB reader.

Debian's ``python3-siconos`` 4.4 is built without FCLIB, so
``siconos.numerics.frictionContact_fclib_read`` does not exist there. This
module reads ``/fclib_local`` with h5py and numpy only (no scipy, no rockcd:
it runs under the system Python that has Siconos) and builds Siconos'
sparse-block matrix (``NM_SPARSE_BLOCK``, 2 x 2 blocks, one block row per
contact) from it, the storage ``fc2d_driver`` solves with its NSGS::

    import siconos.numerics as sn
    from rockcd.core.fclib.siconos import friction_contact_problem   # or load this file by path
    problem = friction_contact_problem("problem.hdf5")
    r = np.zeros(2 * problem.numberOfContacts); u = np.zeros_like(r)
    options = sn.SolverOptions(sn.SICONOS_FRICTION_2D_NSGS)
    info = sn.fc2d_driver(problem, r, u, options)

The matrix goes through Siconos' own text format for NumericsMatrix
(``NM_create_from_filename``): the SWIG typemaps of 4.4 convert sparse
matrices only through scipy, which the system Python may lack.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

__all__ = ["read_local", "blocks_2x2", "sbm_text", "friction_contact_problem"]

NM_SPARSE_BLOCK = 1   # Siconos' NumericsMatrix storage type of a sparse-block matrix


def _int(g, name: str) -> int:
    return int(np.asarray(g[name][()]).reshape(-1)[0])


def read_local(path):
    """(W as (rows, cols, values) triplets, shape, q, mu) from an FCLIB file's /fclib_local (2D)."""
    import h5py

    with h5py.File(path, "r") as f:
        if "fclib_local" not in f:
            raise ValueError(f"{path}: no /fclib_local group (only the local form is loaded)")
        g = f["fclib_local"]
        dim = _int(g, "spacedim") if "spacedim" in g else 2
        if dim != 2:
            raise ValueError(f"{path}: spacedim {dim}; this loader builds 2D problems")
        w = g["W"]
        m, n, nz, nzmax = (_int(w, k) for k in ("m", "n", "nz", "nzmax"))
        p = np.asarray(w["p"][()], np.int64).reshape(-1)
        i = np.asarray(w["i"][()], np.int64).reshape(-1)
        x = np.asarray(w["x"][()], float).reshape(-1)
        if nz >= 0:                      # triplet: p rows, i columns
            rows, cols, vals = p[:nz], i[:nz], x[:nz]
        elif nz == -1:                   # compressed columns
            cols = np.repeat(np.arange(n), np.diff(p[: n + 1]))
            rows, vals = i[:nzmax], x[:nzmax]
        elif nz == -2:                   # compressed rows
            rows = np.repeat(np.arange(m), np.diff(p[: m + 1]))
            cols, vals = i[:nzmax], x[:nzmax]
        else:
            raise ValueError(f"{path}: /fclib_local/W has nz = {nz}, no FCLIB matrix type")
        q = np.asarray(g["vectors/q"][()], float).reshape(-1)
        mu = np.asarray(g["vectors/mu"][()], float).reshape(-1)
    if m != n or m != 2 * mu.size or q.size != m:
        raise ValueError(f"{path}: W is {m} x {n}, q has {q.size} values, mu {mu.size}: not a 2D local problem")
    if not (np.isfinite(vals).all() and np.isfinite(q).all() and np.isfinite(mu).all()):
        raise ValueError(f"{path}: non-finite values in W, q or mu")
    return (rows, cols, vals), (m, n), q, mu


def blocks_2x2(triplets, n_contacts: int) -> dict:
    """{(block row, block column): 2 x 2 array} of the nonzero 2 x 2 blocks (duplicates summed)."""
    rows, cols, vals = triplets
    out: dict = {}
    for r, c, v in zip(rows.tolist(), cols.tolist(), vals.tolist()):
        b = out.setdefault((r // 2, c // 2), np.zeros((2, 2)))
        b[r % 2, c % 2] += v
    for k in range(n_contacts):          # NSGS inverts the diagonal blocks: they must be stored
        out.setdefault((k, k), np.zeros((2, 2)))
    return out


def sbm_text(blocks: dict, n_contacts: int) -> str:
    """The NumericsMatrix text of a sparse-block matrix (storage 1) of 2 x 2 blocks, rows in order.

    Layout (Siconos' NM_new_from_file / SBM_new_from_file): storage, size0, size1; number of
    blocks; block rows, block columns; cumulated row sizes; cumulated column sizes; filled1
    (block rows + 1), filled2 (blocks); index1_data (first block of each block row);
    index2_data (block column of each block); then each block: its number, its values by columns.
    """
    keys = sorted(blocks)
    size = 2 * n_contacts
    index1 = np.searchsorted([k[0] for k in keys], np.arange(n_contacts + 1)).tolist()
    cum = " ".join(str(2 * (k + 1)) for k in range(n_contacts))
    lines = [str(NM_SPARSE_BLOCK), str(size), str(size), str(len(keys)), str(n_contacts), str(n_contacts), cum, cum,
             str(n_contacts + 1), str(len(keys)), " ".join(map(str, index1)), " ".join(str(k[1]) for k in keys)]
    for num, k in enumerate(keys):
        lines.append(str(num))
        lines.extend(f"{v:.17e}" for v in blocks[k].flatten(order="F"))
    return "\n".join(lines) + "\n"


def friction_contact_problem(path):
    """A siconos.numerics.FrictionContactProblem (2D, sparse-block W) of the FCLIB file's local problem."""
    import siconos.numerics as sn

    triplets, _, q, mu = read_local(path)
    nc = mu.size
    fd, tmp = tempfile.mkstemp(prefix="rockcd-sbm-", suffix=".txt")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(sbm_text(blocks_2x2(triplets, nc), nc))
        W = sn.NM_create_from_filename(tmp)
    finally:
        os.unlink(tmp)
    if W.storageType != NM_SPARSE_BLOCK or W.size0 != 2 * nc:
        raise RuntimeError(f"Siconos read the matrix as storage {W.storageType}, size {W.size0}; expected a "
                           f"sparse-block {2 * nc} x {2 * nc} matrix")
    problem = sn.FrictionContactProblem(2, nc, W, q, mu)
    problem._rockcd_keep = W             # the problem refers to W's storage: keep it alive with it
    return problem
