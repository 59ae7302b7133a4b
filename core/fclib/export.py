"""Writing one step of a case as an FCLIB 2D problem: replay the case to step N, assemble, write."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from scipy import sparse

from rockcd import __version__
from rockcd.core.case_io import CaseFile, CaseFileError
from rockcd.core.config import CaseConfig
from rockcd.core.failure import lower_sweep_cap, sweep_cap_step
from rockcd.core.fclib.problem import (FORMAT, FORMAT_VERSION, FclibError, reduced_dofs, contact_matrix, delassus,
                                       inverse_mass_matrix)
from rockcd.core.files import atomic_h5
from rockcd.core.run import case_world
from rockcd.solver_ext import binding as B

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

    Uses the stored config and (already rotated) sample, builds the world with
    rockcd.core.run.case_world, as run_case does,
    lowers the sweep cap where the run did (rockcd.core.failure), and
    checks the replayed per-step statistics against the case file's.
    """
    step = int(step)
    with CaseFile(case_path) as cf:
        try:
            cfg = CaseConfig.from_dict(cf.config)
            sample = cf.sample()
            stored = {"sweeps": cf.dataset("solver_stats/sweeps", (None,), kind="i"),
                      "error": cf.dataset("solver_stats/error", (None,))}
        except KeyError as exc:
            raise CaseFileError(f"{cf.path}: damaged case file: {exc}") from None
        summary = cf.summary
        case_hash = cf.h5.attrs.get("case_hash", "")
    n_steps = len(stored["sweeps"])
    if not 1 <= step <= n_steps:
        raise FclibError(f"--step must lie in [1, {n_steps}] (the steps the case ran), got {step}")
    world, scene = case_world(cfg, sample)
    settings = world.settings
    try:
        stats = []
        done = 0
        k_fail = sweep_cap_step(cfg, summary)  # where the run lowered its sweep cap (rockcd.core.failure)
        if k_fail is not None and k_fail < step:
            _, st = world.advance(k_fail)
            stats.append(st)
            done = k_fail
            lower_sweep_cap(world, cfg)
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
    E, lam = reduced_dofs(rows["inv_mass"])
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

    with atomic_h5(out_path, what="FCLIB file") as f:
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
            for k in ("h", "tol", "max_sweeps", "min_sweeps", "shuffle", "acceleration"):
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

