"""Solving an FCLIB file with rockcd's NSGS on the assembled W (rcd_solve_local_problem)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from rockcd.core.fclib.problem import QUAD_NORM, FclibError
from rockcd.core.fclib.read import read_fclib
from rockcd.solver_ext import binding as B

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


def natural_map_error(r, u, q, mu) -> float:
    """Siconos' fc2d error of an FCLIB (Signorini-Coulomb) solution, rho = 1:

    ||r - P_K(r - (u + mu |u_t| e_n))|| / max(||r||, ||u||, ||q||), K the
    Coulomb cones |r_t| <= mu r_n (de Saxce's modified velocity), so that the
    number compares with Siconos' directly. r, u, q (2n,); mu (n,).
    """
    r = np.asarray(r, float).reshape(-1, 2)
    u = np.asarray(u, float).reshape(-1, 2)
    mu = np.asarray(mu, float)
    x = r - np.column_stack([u[:, 0] + mu * np.abs(u[:, 1]), u[:, 1]])
    xn, at = x[:, 0], np.abs(x[:, 1])
    inside = at <= mu * xn
    polar = mu * at <= -xn
    t = (xn + mu * at) / (1.0 + mu * mu)          # the projection onto the cone's edge
    pn = np.where(inside, xn, np.where(polar, 0.0, t))
    pt = np.where(inside, x[:, 1], np.where(polar, 0.0, mu * t * np.sign(x[:, 1])))
    num = float(np.linalg.norm(r - np.column_stack([pn, pt])))
    den = max(float(np.linalg.norm(r)), float(np.linalg.norm(u)), float(np.linalg.norm(q)), 1e-300)
    return num / den


def _rel(a, b) -> float:
    scale = max(float(np.linalg.norm(b)), 1e-300)
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / scale)


NATURAL_CHUNK = 10  # sweeps between two tests of the natural-map error (natural_tol)


ACCELERATIONS = ("none", "momentum")  # of the assembled NSGS: a run's solver.acceleration


def solve_fclib(path, tol: float = 1e-8, max_sweeps: int = 10000, laws: str = "fclib",
                start: str = "zero", natural_tol: float | None = None, acceleration: str = "none") -> "SolveResult":
    """Solve an FCLIB file with rockcd's NSGS on the assembled W (rcd_solve_local_problem).

    laws: 'fclib' solves /fclib_local (Signorini-Coulomb, mu); 'rockcd' solves
    the whole step with rockcd's own laws from /rockcd (cohesive bond points
    included). start: 'zero' or 'warm' (rockcd's warm start of that step, from
    /rockcd). The report names the error norm and, when the file holds
    rockcd's solution, gives the distance to it (relative Euclidean, r and u).
    natural_tol (laws 'fclib' only): stop on Siconos' natural-map error
    instead of the Quad norm, tested every NATURAL_CHUNK sweeps (with momentum,
    its sequence restarts at each chunk). acceleration: 'none' (plain NSGS) or
    'momentum', the rule of a run's solver.acceleration (a step exported from a
    run, solved from its warm start with its laws, tol, sweep cap and
    acceleration, repeats its sweeps).
    """
    if acceleration not in ACCELERATIONS:
        raise FclibError(f"acceleration must be one of {', '.join(ACCELERATIONS)} for the assembled NSGS, "
                         f"got {acceleration!r}")
    if natural_tol is not None and not (natural_tol > 0):
        raise FclibError(f"natural_tol must be > 0, got {natural_tol!r}")
    if natural_tol is not None and laws != "fclib":
        raise FclibError("natural_tol: the natural-map error is defined for the FCLIB laws only (laws='fclib')")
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
    nat = None
    if natural_tol is None:
        r, u, st = B.solve_local_problem(W, q, r0=r0, tol=tol, max_sweeps=max_sweeps, acceleration=acceleration,
                                         **kw)
    else:  # the same iterates in chunks (the sweep's state is r alone), tested between them
        r, done = (np.zeros(len(q)) if r0 is None else r0), 0
        while True:
            n = min(NATURAL_CHUNK, max_sweeps - done)
            r, u, st = B.solve_local_problem(W, q, r0=r, tol=1e-300, max_sweeps=n, min_sweeps=n,
                                             acceleration=acceleration, **kw)
            done += n
            nat = natural_map_error(r, u, q, p.mu)
            if nat <= natural_tol or done >= max_sweeps:
                break
        st = {"sweeps": done, "converged": nat <= natural_tol, "error": st["error"]}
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
        "stop": "quad" if natural_tol is None else "natural", "acceleration": acceleration,
    }
    if laws == "fclib":
        rep["natural_error"] = natural_map_error(r, u, q, p.mu) if nat is None else nat
        rep["natural_norm"] = "||r - P_K(r - (u + mu|u_t| e_n))|| / max(||r||, ||u||, ||q||) (Siconos fc2d)"
        if natural_tol is not None:
            rep["natural_tol"] = float(natural_tol)
    if ref is not None and "r" in ref:
        rep["dist_r"] = _rel(r, ref["r"])
        rep["dist_u"] = _rel(u, ref["u"]) if "u" in ref else None
        rep["distance_norm"] = "||x - x_rockcd||_2 / ||x_rockcd||_2, x_rockcd = rockcd's solution of that step"
    if x is not None:
        a = x["attrs"]
        rep["rockcd_sweeps"] = a.get("sweeps")
        rep["rockcd_error"] = a.get("error")
        rep["rockcd_tol"] = a.get("tol")
        code = a.get("acceleration")  # absent from files written before it was recorded
        rep["rockcd_acceleration"] = None if code is None else B.ACCELERATION_NAMES.get(int(code), f"code {int(code)}")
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
        f"acceleration {rep.get('acceleration', 'none')}  "
        f"error {rep['error']:.3e} (tol {rep['tol']:.1e})  time {rep['time_s'] * 1e3:.2f} ms",
        f"  error norm: {rep['norm']}",
        f"  law residual {rep['law_residual']:.2e} ({rep['law_residual_norm']})",
    ]
    if "natural_error" in rep:
        stop = f", the stopping test (tol {rep['natural_tol']:.1e})" if rep.get("stop") == "natural" else ""
        lines.append(f"  natural-map error {rep['natural_error']:.3e}{stop} ({rep['natural_norm']})")
    if "dist_r" in rep:
        du = rep.get("dist_u")
        lines.append(f"  distance to rockcd's solution: r {rep['dist_r']:.3e}, u "
                     f"{'n/a' if du is None else f'{du:.3e}'} ({rep['distance_norm']})")
    if rep.get("rockcd_sweeps") is not None:
        acc = rep.get("rockcd_acceleration")
        lines.append(f"  rockcd at that step: {rep['rockcd_sweeps']} sweeps, error {rep['rockcd_error']:.3e} "
                     f"(tol {rep['rockcd_tol']:.1e}" + (f", acceleration {acc})" if acc else ")"))
    return "\n".join(lines)

