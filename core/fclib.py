"""One step's contact problem in the FCLIB exchange format (docs/fclib.md).

FCLIB (the frictional contact library of the Siconos team) stores a
frictional contact problem in HDF5, either in *local* form

    u = W r + q,    r_c in K_mu,  u_c + mu |u_t| e_n in K_mu*,  r_c . (...) = 0

(W the Delassus operator, K_mu the Coulomb cone of each contact: 2D here,
``spacedim`` = 2, contact c at rows 2c (normal) and 2c+1 (tangent)) or in
*global* form  M v = H r + f,  u = H^T v + w.  This module writes and reads
that layout with h5py (its own code, following the layout of fclib.h):

    /fclib_local/spacedim              int [1]
    /fclib_local/W/{nzmax,m,n,nz}      int [1]  (nz = -2: compressed rows)
    /fclib_local/W/{p,i,x}             row pointers, column indices, values
    /fclib_local/vectors/{q,mu}
    /fclib_local/info/{title,description,math_info}   strings
    /fclib_global/{spacedim,M,H,vectors/{f,w,mu},info}
    /guesses/number_of_guesses, /guesses/1/{v,u,r}   rockcd's solution
    /rockcd/...                        rockcd's extras: the whole problem with
                                       its own laws (read only by rockcd)

A rockcd step does not fit FCLIB whole: intact bond points have a tension
cut-off (r_n >= -A) and a Tresca bound (|r_t| <= T0). By default only the
frictional contacts are exported and the bond points' impulses are fixed at
rockcd's values and folded into q; ``include_bonds`` exports every row, with
the cut-off folded in by the shift r_n' = r_n + A and the Tresca bound lost
(said in /fclib_local/info/description).

``export_fclib`` rebuilds the case's scene from its case file (stored config
and sample, the same way as :func:`rockcd.core.run.run_case`), replays it to
step N with the solver, checks that the replay repeats the stored per-step
statistics, and writes the file. ``read_fclib`` reads any FCLIB 2D file (local
or global form; compressed rows, columns or triplets). ``solve_fclib`` solves
one with rockcd's NSGS on the assembled W (rcd_solve_local_problem).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
from scipy import sparse

from rockcd.core.h5util import open_h5
from rockcd.solver_ext import binding as B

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


def _reduced_dofs(inv_mass: np.ndarray):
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


# ---------------------------------------------------------------------------
# writing


def _int1(g: h5py.Group, name: str, value: int) -> None:
    g.create_dataset(name, data=np.array([value], np.int32))


def _string(g: h5py.Group, name: str, text: str) -> None:
    # a scalar fixed-length string with its terminating NUL counted in the size,
    # as H5LTmake_dataset_string writes it (C readers allocate that size and
    # expect a terminated string)
    raw = text.encode("utf-8")
    g.create_dataset(name, data=np.array(raw, dtype=f"S{len(raw) + 1}"))


def _write_matrix(g: h5py.Group, A: sparse.spmatrix) -> None:
    """FCLIB sparse matrix in compressed rows (nz = -2)."""
    A = sparse.csr_matrix(A)
    A.sort_indices()
    _int1(g, "nzmax", A.nnz)
    _int1(g, "m", A.shape[0])
    _int1(g, "n", A.shape[1])
    _int1(g, "nz", -2)
    g.create_dataset("p", data=A.indptr.astype(np.int32))
    g.create_dataset("i", data=A.indices.astype(np.int32))
    g.create_dataset("x", data=A.data.astype(np.float64))


def _ranges(idx) -> str:
    """'0-3, 7, 9-12' for sorted integers."""
    idx = [int(i) for i in idx]
    out, k = [], 0
    while k < len(idx):
        j = k
        while j + 1 < len(idx) and idx[j + 1] == idx[j] + 1:
            j += 1
        out.append(str(idx[k]) if j == k else f"{idx[k]}-{idx[j]}")
        k = j + 1
    return ", ".join(out) if out else "none"


def _which(idx) -> str:
    text = _ranges(idx)
    if text.count(",") < 40:
        return f"contacts {text}"
    return "the contacts c with /rockcd/kind[/rockcd/fclib_rows[c]] == 0"


@dataclass
class ExportInfo:
    path: Path
    step: int
    time: float
    n_rows: int             # rows of the step (bond points + frictional contacts)
    n_exported: int         # contacts in /fclib_local
    n_bonds_exported: int   # of which intact bond points (include_bonds)
    n_bonds_folded: int     # intact bond points folded into q (default)
    nnz: int                # non-zeros of W
    sweeps: int             # rockcd's sweeps at that step
    error: float            # rockcd's Quad norm at that step


def replay(case_path, step: int):
    """Rebuild the case's scene and advance it `step` steps; returns (world, meta).

    Uses the stored config and (already rotated) sample, builds the scene with
    brazilian_scene and the settings with solver_settings, as run_case does,
    repeats run_case's post-failure sweep cap at the detected failure, and
    checks the replayed per-step statistics against the case file's.
    """
    from rockcd.core.brazil import brazilian_scene
    from rockcd.core.case_io import CaseFile, CaseFileError
    from rockcd.core.config import CaseConfig
    from rockcd.core.run import solver_settings

    step = int(step)
    with CaseFile(case_path) as cf:
        try:
            cfg = CaseConfig.from_dict(cf.config)
            sample = cf.sample()
            stored = {k: cf.h5["solver_stats"][k][()] for k in ("sweeps", "error")}
        except KeyError as exc:
            raise CaseFileError(f"{cf.path}: damaged case file: {exc}") from None
        summary = cf.summary
        case_hash = cf.h5.attrs.get("case_hash", "")
    n_steps = len(stored["sweeps"])
    if not 1 <= step <= n_steps:
        raise FclibError(f"--step must lie in [1, {n_steps}] (the steps the case ran), got {step}")
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    settings = solver_settings(cfg, scene.cell_size)
    world = B.World(settings, scene.arrays)
    try:
        stats = []
        done = 0
        t_fail = summary.get("t_fail")
        if t_fail is not None and cfg.solver.post_failure_sweeps is not None:
            k_fail = int(round(t_fail / cfg.solver.h))  # run_case lowers the sweep cap there
            if k_fail < step:
                _, st = world.advance(k_fail)
                stats.append(st)
                done = k_fail
                world.set_solver(cfg.solver.tol, cfg.solver.post_failure_sweeps)
        _, st = world.advance(step - done)
        stats.append(st)
        st = np.concatenate(stats)
        if not (np.array_equal(st["sweeps"], stored["sweeps"][:step])
                and np.allclose(st["error"], stored["error"][:step], rtol=1e-12, atol=0.0)):
            bad = int(np.flatnonzero((st["sweeps"] != stored["sweeps"][:step])
                                     | ~np.isclose(st["error"], stored["error"][:step], rtol=1e-12, atol=0))[0])
            raise FclibError(
                f"{case_path}: replaying the case did not repeat its step {bad + 1} (sweeps {st['sweeps'][bad]} "
                f"against {stored['sweeps'][bad]} stored): the case was run by another build of the solver "
                "or with other settings, so step N cannot be rebuilt exactly")
    except BaseException:
        world.close()
        raise
    meta = dict(cfg=cfg, scene=scene, settings=settings, stats=st[-1], case_hash=str(case_hash))
    return world, meta


def _write_info(group, title: str, description: str, math_info: str) -> None:
    """An FCLIB /info group: title, description, math_info."""
    info = group.create_group("info")
    _string(info, "title", title)
    _string(info, "description", description)
    _string(info, "math_info", math_info)


def export_fclib(case_path, step: int, out_path, include_bonds: bool = False) -> ExportInfo:
    """Write step `step` of a case file as an FCLIB 2D problem (local and global forms)."""
    case_path, out_path = Path(case_path), Path(out_path)
    world, meta = replay(case_path, step)
    try:
        rows = world.problem()
        t = world.time
        nb = world.n_bodies
    finally:
        world.close()
    return write_problem(rows, nb, out_path, include_bonds=include_bonds, step=int(step), time=t,
                         source=str(case_path), stats=meta["stats"], settings=meta["settings"],
                         case_hash=meta["case_hash"])


def write_problem(rows: dict, n_bodies: int, out_path, *, include_bonds: bool = False, step: int = 0,
                  time: float = 0.0, source: str = "", stats=None, settings=None, case_hash: str = "") -> ExportInfo:
    """Write the local problem `rows` (World.problem()) to `out_path` in the FCLIB layout."""
    from rockcd import __version__
    from rockcd.core.case_io import atomic_h5

    out_path = Path(out_path)
    m = len(rows["jac"])
    kind = np.asarray(rows["kind"])
    law = np.asarray(rows["law"], float)
    target = np.asarray(rows["target"], float).reshape(-1)
    r_all = np.asarray(rows["impulse"], float).reshape(-1)
    H = contact_matrix(rows, n_bodies)
    Minv = inverse_mass_matrix(rows["inv_mass"])
    W_all = delassus(H, Minv)
    v_free = np.asarray(rows["v_free"], float).reshape(-1)
    q_all = H.T @ v_free                               # u = W r + q_all, laws on u - b
    bond = kind == B.ROW_BOND
    sel = np.arange(m) if include_bonds else np.flatnonzero(~bond)
    fixed = np.zeros(m, bool) if include_bonds else bond
    if not len(sel):
        raise FclibError(f"step {step} has no frictional contact: nothing to export "
                         "(--include-bonds exports the intact bond points too)")
    dof = np.stack([2 * sel, 2 * sel + 1], axis=1).reshape(-1)
    fdof = np.stack([2 * np.flatnonzero(fixed), 2 * np.flatnonzero(fixed) + 1], axis=1).reshape(-1)
    W = W_all[dof][:, dof].tocsr()
    W.sort_indices()
    # q of the exported rows: targets folded in (u' = u - b), fixed bond impulses folded in
    q = q_all[dof] - target[dof] + (W_all[dof][:, fdof] @ r_all[fdof] if len(fdof) else 0.0)
    shift = np.zeros(2 * len(sel))                     # r' = r + shift: the tension cut-off
    shift[0::2] = np.where(bond[sel], law[sel, 0], 0.0)
    q = q - W @ shift
    mu = law[sel, 2].copy()
    r_guess = r_all[dof] + shift
    u_guess = W @ r_guess + q

    # global form over the coordinates in which M is invertible
    E, lam = _reduced_dofs(rows["inv_mass"])
    Hr = (E.T @ H).tocsr()                             # (nd, 2m)
    v_red = E.T @ v_free
    f_red = v_red / np.where(lam > 0, lam, 1.0)        # M v_free
    if len(fdof):
        f_red = f_red + Hr[:, fdof] @ r_all[fdof]
    Hs = Hr[:, dof].tocsr()
    f_red = f_red - Hs @ shift
    w = q - Hs.T @ (lam * f_red)
    Mred = sparse.diags(1.0 / lam if len(lam) else np.zeros(0), format="csr")
    v_plus = E.T @ (v_free + Minv @ (H @ r_all))

    n_b = int(bond[sel].sum())
    title = f"rockcd Brazilian test, step {step} (t = {time:.6g} s)"
    desc = [
        f"One Moreau-Jean step of rockcd (source: {source or 'a rockcd world'}): 2D frictional contact problem "
        "u = W r + q, impulses per metre of thickness [N s/m], velocities [m/s]. Contact c is rows 2c (normal, "
        "from body a to body b) and 2c+1 (tangent, normal rotated by +90 deg); u is the velocity of b's material "
        "point minus a's at the end of the step, minus rockcd's velocity targets (folded into q).",
    ]
    if include_bonds:
        desc.append(
            f"All {m} contact rows are exported; {n_b} of them are intact bond points ({_which(np.flatnonzero(bond[sel]))}): "
            "their tension cut-off r_n >= -A (A = C_n s h) is folded in by the shift r_n' = r_n + A >= 0, "
            "q' = q - W[:, n] A. Their Tresca limit |r_t| <= C_t s h (+ mu_T max(r_n, 0)) is NOT representable as a "
            "Coulomb cone and is not represented: their mu is rockcd's mu_T (0 unless Mohr-Coulomb), so a FCLIB "
            "solver treats them as unilateral contacts without that shear strength. /rockcd holds the full laws.")
    else:
        desc.append(
            f"Only the {len(sel)} frictional contacts (Signorini-Coulomb: broken bond points, platens, new contacts) "
            f"are exported. The {int(bond.sum())} intact bond points (cohesive: tension cut-off and Tresca bound, "
            "not expressible in FCLIB) are fixed at the impulses rockcd found and folded into q.")
    math_info = ("W = H^T M^-1 H is symmetric positive semi-definite (positive definite on each contact's 2x2 "
                 "block); M, H of /fclib_global are over the free coordinates of the bodies (fixed and "
                 "velocity-driven platens removed, their velocities folded into w); /guesses/1 is rockcd's own "
                 "solution (NSGS to its tolerance, not exact).")

    with atomic_h5(out_path, "FCLIB file") as f:
        g = f.create_group("fclib_local")
        _int1(g, "spacedim", 2)
        _write_matrix(g.create_group("W"), W)
        v = g.create_group("vectors")
        v.create_dataset("q", data=q)
        v.create_dataset("mu", data=mu)
        _write_info(g, title, " ".join(desc), math_info)

        gg = f.create_group("fclib_global")
        _int1(gg, "spacedim", 2)
        _write_matrix(gg.create_group("M"), Mred)
        _write_matrix(gg.create_group("H"), Hs)
        v = gg.create_group("vectors")
        v.create_dataset("f", data=f_red)
        v.create_dataset("w", data=w)
        v.create_dataset("mu", data=mu)
        _write_info(gg, title, " ".join(desc), math_info)

        gs = f.create_group("guesses")
        _int1(gs, "number_of_guesses", 1)
        g1 = gs.create_group("1")
        g1.create_dataset("v", data=v_plus)
        g1.create_dataset("u", data=u_guess)
        g1.create_dataset("r", data=r_guess)

        x = f.create_group("rockcd")
        x.attrs["format"] = FORMAT
        x.attrs["format_version"] = FORMAT_VERSION
        x.attrs["rockcd_version"] = __version__
        x.attrs["source"] = source
        x.attrs["case_hash"] = case_hash
        x.attrs["step"] = int(step)
        x.attrs["time"] = float(time)
        x.attrs["include_bonds"] = bool(include_bonds)
        if settings is not None:
            for k in ("h", "tol", "max_sweeps", "min_sweeps", "omega", "jacobi", "symmetric", "shuffle"):
                x.attrs[k] = getattr(settings, k)
        if stats is not None:
            x.attrs["sweeps"] = int(stats["sweeps"])
            x.attrs["error"] = float(stats["error"])
            x.attrs["converged"] = bool(stats["converged"])
        x.attrs["layout"] = json.dumps({
            "rows": "every contact row of the step, in the sweep's visiting order",
            "kind": "0 intact bond point (cohesive law), 1 frictional (Signorini-Coulomb)",
            "jac": "n_x, n_y, t_x, t_y, cna, cta, cnb, ctb", "law": "A, T0, mu_T [N s/m, N s/m, -]",
            "target": "b_n, b_t [m/s]", "impulse": "r_n, r_t found [N s/m]", "start": "warm start [N s/m]",
            "W": "H^T M^-1 H over all rows (CSR)", "q": "H^T v_free (u = W r + q; laws on u - target)",
            "fclib_rows": "rows exported to /fclib_local, in order",
        })
        for k in ("bodies", "kind", "bond", "jac", "law", "target", "impulse", "start", "wdiag", "inv_mass",
                  "v_free"):
            x.create_dataset(k, data=np.asarray(rows[k]))
        gw = x.create_group("W")
        gw.create_dataset("indptr", data=W_all.indptr.astype(np.int32))
        gw.create_dataset("indices", data=W_all.indices.astype(np.int32))
        gw.create_dataset("data", data=W_all.data)
        gw.attrs["shape"] = np.array(W_all.shape, np.int64)
        x.create_dataset("q", data=q_all)
        x.create_dataset("fclib_rows", data=sel.astype(np.int32))
    return ExportInfo(out_path, int(step), float(time), m, len(sel), n_b, int(fixed.sum()), int(W.nnz),
                      int(stats["sweeps"]) if stats is not None else -1,
                      float(stats["error"]) if stats is not None else float("nan"))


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
    rockcd: dict | None = None      # /rockcd extras: arrays, W (csr), q, attrs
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
    where = str(path)
    f = open_h5(path, FclibError)
    try:
        with f:
            return _read(f, path, where)
    except FclibError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise FclibError(f"{where}: damaged FCLIB file: {exc}") from None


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
        from scipy.sparse.linalg import splu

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
           ("bodies", "kind", "bond", "jac", "law", "target", "impulse", "start", "q", "fclib_rows")}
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
    if shape != (2 * m, 2 * m) or len(out["fclib_rows"]) != n_exported:
        raise FclibError(f"{where}: /rockcd does not match /fclib_local (rows or W size)")
    out["attrs"] = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in x.attrs.items()}
    return out


# ---------------------------------------------------------------------------
# solving


def law_residual(r, u, law=None, target=None, mu=None, wdiag=None) -> np.ndarray:
    """Per-contact natural-map residual of the laws [impulse units], (n, 2).

    e_n = (r_n + A) - max(0, r_n + A - (u_n - b_n) / w_nn),
    e_t = r_t - clip(r_t - (u_t - b_t) / w_tt, -T, T),  T = T0 + mu_T max(r_n, 0):
    zero exactly when r_n >= -A, u_n >= b_n, (r_n + A)(u_n - b_n) = 0 and the
    friction law hold. `law` (n, 3) A, T0, mu_T or `mu` (n,) (A = T0 = 0);
    `wdiag` (n, 2) w_nn, w_tt scale the velocities (default 1).
    """
    r = np.asarray(r, float).reshape(-1, 2)
    u = np.asarray(u, float).reshape(-1, 2)
    n = len(r)
    if law is None:
        law = np.column_stack([np.zeros(n), np.zeros(n), np.asarray(mu, float)])
    law = np.asarray(law, float)
    b = np.zeros((n, 2)) if target is None else np.asarray(target, float).reshape(-1, 2)
    s = np.ones((n, 2)) if wdiag is None else np.asarray(wdiag, float).reshape(-1, 2)
    A, T0, muT = law[:, 0], law[:, 1], law[:, 2]
    rn = r[:, 0] + A
    en = rn - np.maximum(0.0, rn - (u[:, 0] - b[:, 0]) / s[:, 0])
    T = T0 + muT * np.maximum(r[:, 0], 0.0)
    et = r[:, 1] - np.clip(r[:, 1] - (u[:, 1] - b[:, 1]) / s[:, 1], -T, T)
    return np.column_stack([en, et])


def _rel(a, b) -> float:
    scale = max(float(np.linalg.norm(b)), 1e-300)
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / scale)


def solve_fclib(path, tol: float = 1e-8, max_sweeps: int = 10000, omega: float = 1.0, laws: str = "fclib",
                start: str = "zero") -> "SolveResult":
    """Solve an FCLIB file with rockcd's NSGS on the assembled W (rcd_solve_local_problem).

    laws: 'fclib' solves /fclib_local (Signorini-Coulomb, mu); 'rockcd' solves
    the whole step with rockcd's own laws from /rockcd (cohesive bond points
    included). start: 'zero' or 'warm' (rockcd's warm start of that step, from
    /rockcd). The report names the error norm and, when the file holds
    rockcd's solution, gives the distance to it (relative Euclidean, r and u).
    """
    if laws not in ("fclib", "rockcd"):
        raise FclibError(f"laws must be 'fclib' or 'rockcd', got {laws!r}")
    if start not in ("zero", "warm"):
        raise FclibError(f"start must be 'zero' or 'warm', got {start!r}")
    p = read_fclib(path)
    x = p.rockcd
    if (laws == "rockcd" or start == "warm") and x is None:
        raise FclibError(f"{p.path}: no /rockcd group (not written by rockcd): use laws='fclib', start='zero'")
    if laws == "fclib":
        W, q, kw = p.W, p.q, dict(mu=p.mu)
        law_, tgt = None, None
        ref = p.guess
        if start == "warm":
            sel = x["fclib_rows"]
            r0 = x["start"][sel].astype(float).copy()
            if x["attrs"].get("include_bonds"):
                r0[:, 0] += np.where(x["kind"][sel] == B.ROW_BOND, x["law"][sel, 0], 0.0)
            r0 = r0.reshape(-1)
        else:
            r0 = None
    else:
        W, q = x["W"], x["q"].astype(float)
        law_, tgt = x["law"].astype(float), x["target"].astype(float)
        kw = dict(law=law_, target=tgt)
        r_ref = x["impulse"].astype(float).reshape(-1)
        ref = {"r": r_ref, "u": W @ r_ref + q}
        r0 = x["start"].astype(float).reshape(-1) if start == "warm" else None
    t0 = time.perf_counter()
    r, u, st = B.solve_local_problem(W, q, r0=r0, tol=tol, max_sweeps=max_sweeps, omega=omega, **kw)
    wall = time.perf_counter() - t0
    d = W.diagonal()
    res = law_residual(r, u, law=law_, target=tgt, mu=None if law_ is not None else p.mu,
                       wdiag=np.column_stack([d[0::2], d[1::2]]) if len(d) else None)
    scale = max(float(np.abs(r).max()) if r.size else 0.0, 1e-300)
    rep = {
        "file": str(p.path), "laws": laws, "start": start, "n_contacts": int(len(q) // 2), "nnz": int(W.nnz),
        "sweeps": st["sweeps"], "converged": st["converged"], "error": st["error"], "tol": float(tol),
        "norm": QUAD_NORM, "time_s": wall,
        "law_residual": float(np.abs(res).max() / scale) if r.size else 0.0,
        "law_residual_norm": "max_c |natural-map residual of the law| / max |r| (0 when every law holds)",
    }
    if ref is not None and "r" in ref:
        rep["dist_r"] = _rel(r, ref["r"])
        rep["dist_u"] = _rel(u, ref["u"]) if "u" in ref else None
        rep["distance_norm"] = "||x - x_rockcd||_2 / ||x_rockcd||_2, x_rockcd = rockcd's solution of that step"
    if x is not None:
        a = x["attrs"]
        rep["rockcd_sweeps"] = a.get("sweeps")
        rep["rockcd_error"] = a.get("error")
        rep["rockcd_tol"] = a.get("tol")
    return SolveResult(rep, r, u)


@dataclass
class SolveResult:
    report: dict      # JSON-serialisable: sweeps, error and its norm, time, residual, distances
    r: np.ndarray     # (2n,) impulses found
    u: np.ndarray     # (2n,) W r + q there


def format_report(rep: dict) -> str:
    lines = [
        f"{rep['file']}: {rep['n_contacts']} contacts, W nnz {rep['nnz']}, laws {rep['laws']}, start {rep['start']}",
        f"  sweeps {rep['sweeps']}  {'converged' if rep['converged'] else 'NOT converged'}  "
        f"error {rep['error']:.3e} (tol {rep['tol']:.1e})  time {rep['time_s'] * 1e3:.2f} ms",
        f"  error norm: {rep['norm']}",
        f"  law residual {rep['law_residual']:.2e} ({rep['law_residual_norm']})",
    ]
    if "dist_r" in rep:
        du = rep.get("dist_u")
        lines.append(f"  distance to rockcd's solution: r {rep['dist_r']:.3e}, u "
                     f"{'n/a' if du is None else f'{du:.3e}'} ({rep['distance_norm']})")
    if rep.get("rockcd_sweeps") is not None:
        lines.append(f"  rockcd at that step: {rep['rockcd_sweeps']} sweeps, error {rep['rockcd_error']:.3e} "
                     f"(tol {rep['rockcd_tol']:.1e})")
    return "\n".join(lines)
