"""Reading any FCLIB 2D file (local or global form; compressed rows, columns or triplets)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
from scipy import sparse
from scipy.sparse.linalg import splu

from rockcd.core.fclib.problem import FORMAT, FORMAT_VERSION, FclibError
from rockcd.core.files import read_h5


# ---------------------------------------------------------------------------
# reading


@dataclass
class GlobalProblem:
    M: sparse.csr_matrix
    H: sparse.csr_matrix
    f: np.ndarray
    w: np.ndarray
    mu: np.ndarray


@dataclass
class FclibProblem:
    """An FCLIB 2D problem u = W r + q (local form; built from the global form if only that is stored)."""

    path: Path
    spacedim: int
    W: sparse.csr_matrix
    q: np.ndarray
    mu: np.ndarray
    title: str | None = None
    description: str | None = None
    math_info: str | None = None
    global_problem: GlobalProblem | None = None
    guess: dict | None = None       # /guesses/1: r, u (and v)
    rockcd: dict | None = None      # /rockcd extras: every array the export writes, W (csr), q, attrs
    attrs: dict = field(default_factory=dict)

    @property
    def n_contacts(self) -> int:
        return len(self.mu)


def _need(g: h5py.Group, name: str, where: str):
    if name not in g:
        raise FclibError(f"{where}: {g.name}/{name} is missing")
    return g[name]


def _scalar_int(g, name, where) -> int:
    a = np.asarray(_need(g, name, where)[()]).reshape(-1)
    if a.size != 1:
        raise FclibError(f"{where}: {g.name}/{name} must hold one integer")
    return int(a[0])


def _vector(g, name, where, size=None) -> np.ndarray:
    a = np.asarray(_need(g, name, where)[()], dtype=float).reshape(-1)
    if size is not None and a.size != size:
        raise FclibError(f"{where}: {g.name}/{name} has {a.size} values, expected {size}")
    if not np.all(np.isfinite(a)):
        raise FclibError(f"{where}: {g.name}/{name} holds non-finite values")
    return a


def _read_matrix(g: h5py.Group, where: str) -> sparse.csr_matrix:
    m, n, nz, nzmax = (_scalar_int(g, k, where) for k in ("m", "n", "nz", "nzmax"))
    p = np.asarray(_need(g, "p", where)[()], np.int64).reshape(-1)
    i = np.asarray(_need(g, "i", where)[()], np.int64).reshape(-1)
    x = _vector(g, "x", where)
    try:
        if nz >= 0:      # triplet: p row indices, i column indices
            A = sparse.coo_matrix((x[:nz], (p[:nz], i[:nz])), shape=(m, n)).tocsr()
        elif nz == -1:   # compressed columns
            A = sparse.csc_matrix((x[:nzmax], i[:nzmax], p[: n + 1]), shape=(m, n)).tocsr()
        elif nz == -2:   # compressed rows
            A = sparse.csr_matrix((x[:nzmax], i[:nzmax], p[: m + 1]), shape=(m, n))
        else:
            raise FclibError(f"{where}: {g.name}/nz = {nz} is no FCLIB matrix type (>= 0, -1 or -2)")
        A.check_format(full_check=True)
    except FclibError:
        raise
    except (ValueError, IndexError) as exc:
        raise FclibError(f"{where}: {g.name} is not a consistent sparse matrix: {exc}") from None
    A.sum_duplicates()
    A.sort_indices()
    return A


def _text(g, name) -> str | None:
    if name not in g:
        return None
    v = g[name][()]
    if isinstance(v, np.ndarray):
        v = v.reshape(-1)[0] if v.size else b""
    return v.decode("utf-8", errors="replace") if isinstance(v, bytes) else str(v)


def read_fclib(path) -> FclibProblem:
    """Read an FCLIB 2D problem; FclibError names what is missing or wrong."""
    path = Path(path)
    with read_h5(path, FclibError, "FCLIB file") as f:
        return _read(f, path, str(path))


def _read(f: h5py.File, path: Path, where: str) -> FclibProblem:
    if "fclib_local" not in f and "fclib_global" not in f:
        raise FclibError(f"{where}: not an FCLIB problem (neither /fclib_local nor /fclib_global is present)")
    glob = None
    if "fclib_global" in f:
        gg = f["fclib_global"]
        M = _read_matrix(_need(gg, "M", where), where)
        H = _read_matrix(_need(gg, "H", where), where)
        vec = _need(gg, "vectors", where)
        if M.shape[0] != M.shape[1] or H.shape[0] != M.shape[0]:
            raise FclibError(f"{where}: /fclib_global M {M.shape} and H {H.shape} do not fit together")
        glob = GlobalProblem(M, H, _vector(vec, "f", where, M.shape[0]), _vector(vec, "w", where, H.shape[1]),
                             _vector(vec, "mu", where))
    info_src = None
    if "fclib_local" in f:
        g = f["fclib_local"]
        spacedim = _scalar_int(g, "spacedim", where)
        W = _read_matrix(_need(g, "W", where), where)
        vec = _need(g, "vectors", where)
        q = _vector(vec, "q", where, W.shape[0])
        mu = _vector(vec, "mu", where)
        info_src = g
    else:
        g = f["fclib_global"]
        spacedim = _scalar_int(g, "spacedim", where)
        lu = splu(glob.M.tocsc())
        MiH = lu.solve(glob.H.toarray()) if glob.H.shape[1] else np.zeros((glob.M.shape[0], 0))
        W = sparse.csr_matrix(glob.H.T @ MiH)
        q = glob.H.T @ lu.solve(glob.f) + glob.w
        mu = glob.mu
        info_src = g
    if spacedim != 2:
        raise FclibError(f"{where}: spacedim = {spacedim}; rockcd solves 2D problems (spacedim 2) only")
    if W.shape[0] != W.shape[1] or W.shape[0] % 2:
        raise FclibError(f"{where}: W is {W.shape}, expected square with 2 rows per contact")
    if mu.size * 2 != W.shape[0]:
        raise FclibError(f"{where}: mu has {mu.size} values for {W.shape[0] // 2} contacts")
    if np.any(mu < 0):
        raise FclibError(f"{where}: negative friction coefficient in mu")
    info = info_src["info"] if "info" in info_src else {}
    prob = FclibProblem(path, spacedim, W, q, mu, _text(info, "title"), _text(info, "description"),
                        _text(info, "math_info"), glob)
    if "guesses" in f and "1" in f["guesses"]:
        g1 = f["guesses"]["1"]
        prob.guess = {k: np.asarray(g1[k][()], float) for k in ("r", "u", "v") if k in g1}
        if prob.guess.get("r") is not None and prob.guess["r"].size != W.shape[0]:
            raise FclibError(f"{where}: /guesses/1/r has {prob.guess['r'].size} values, expected {W.shape[0]}")
    if "rockcd" in f:
        prob.rockcd = _read_rockcd(f["rockcd"], where, W.shape[0] // 2)
    return prob


def _read_rockcd(x: h5py.Group, where: str, n_exported: int) -> dict:
    version = int(x.attrs.get("format_version", -1))
    if x.attrs.get("format") != FORMAT or version < 1:
        raise FclibError(f"{where}: /rockcd is not rockcd's extras group (format attribute missing)")
    if version > FORMAT_VERSION:
        raise FclibError(f"{where}: /rockcd format version {version} is newer than this rockcd reads")
    out = {k: np.asarray(_need(x, k, where)[()]) for k in
           ("bodies", "kind", "bond", "jac", "law", "target", "impulse", "start", "wdiag", "inv_mass", "v_free", "q",
            "fclib_rows")}
    gw = _need(x, "W", where)
    shape = tuple(int(s) for s in gw.attrs["shape"])
    try:
        out["W"] = sparse.csr_matrix((gw["data"][()], gw["indices"][()], gw["indptr"][()]), shape=shape)
        out["W"].check_format(full_check=True)
    except (KeyError, ValueError) as exc:
        raise FclibError(f"{where}: /rockcd/W is damaged: {exc}") from None
    m = len(out["kind"])
    for k, shp in (("law", (m, 3)), ("target", (m, 2)), ("impulse", (m, 2)), ("start", (m, 2)),
                   ("q", (2 * m,))):
        if out[k].shape != shp:
            raise FclibError(f"{where}: /rockcd/{k} has shape {out[k].shape}, expected {shp}")
    nb = len(out["inv_mass"])
    if out["inv_mass"].shape != (nb, 4) or out["v_free"].shape != (nb, 3):
        raise FclibError(f"{where}: /rockcd/inv_mass has shape {out['inv_mass'].shape} and /rockcd/v_free "
                         f"{out['v_free'].shape}, expected (n_bodies, 4) and (n_bodies, 3)")
    if shape != (2 * m, 2 * m) or len(out["fclib_rows"]) != n_exported:
        raise FclibError(f"{where}: /rockcd does not match /fclib_local (rows or W size)")
    out["attrs"] = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in x.attrs.items()}
    return out


