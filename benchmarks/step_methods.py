"""Step methods against NSGS on one exported step: a globalised semismooth Newton on the natural map (Siconos' NSN
family), the same with PCG on the changed set, APGD (Nesterov's accelerated projected gradient), and NSGS with an
aggregation coarse correction (tnn-amg)

    rockcd export-fclib case.h5 --step N --out step.h5 --include-bonds
    OPENBLAS_NUM_THREADS=1 python benchmarks/step_methods.py step.h5 [more steps ...] --case case.h5 \
        [--methods nsn apgd tnn-amg] [--eps 1e-3 3e-3] [--fallback 10] [--max-iter 200] [--pre 0 20] [--pcg 30] \
        [--adaptive] [--sweeps momentum none] [--nu 30] [--cg-its 0 10] [--kappa 1e-2] [--levels 1]

The problem is the step's whole local problem with rockcd's own laws (the /rockcd group: every row, cohesive
bond points included), u = W r + q, laws on u - b. Its residual is the natural map of those laws,
F(r) = rockcd.core.fclib.solve.law_residual(r, W r + q) (per row, scaled by 1 / W_cc: zero exactly when every law
holds); the error reported is max |F| / max |r|, the `law_residual` of `rockcd solve-fclib`.

- NSGS: `solve_fclib(laws="rockcd", start="warm", acceleration="momentum")` at the run's own tol (the step as the
  run solved it: its law residual is the target), then at tol / 10 and / 100.
- NSN: from the same warm start, a generalised-Jacobian Newton step on F, the rows at a bound fixed on it and the
  rows inside solved from (W_II + eps diag W_II) d_I = -(diag W_II F_I + W_IO d_O) (W_II is singular on a
  hyperstatic disc: eps is a proximal term on the direction only, the residual is the exact one), through the
  bodies' space (Woodbury: one sparse LU of the (3 N)-square matrix Lambda^-1 + H_I (eps D_I)^-1 H_I^T per
  iteration, Lambda the bodies' inverse masses; SuperLU in symmetric mode on minimum degree of A^T + A,
  2.5 x faster here than its default); then an Armijo backtracking on theta = |F|^2 / 2. A friction
  bound's dependence on r_n is lagged in the direction (the line search is on the exact merit). It stops at the
  NSGS target residual, at --max-iter iterations (50), or when no step length down to 2^-30 decreases theta
  (with --fallback K: K NSGS sweeps from the iterate instead, and on).
- APGD: see `apgd` (one product with W an iteration, about the cost of a sweep: its iterations compare with
  NSGS's sweeps).
- tnn-amg: see `tnn_amg` (NSGS sweeps called --nu at a time, a truncated Newton correction after each, its
  bodies' system solved by CG with a two-level smoothed-aggregation preconditioner; --cg-its 0 gives the same
  sweeping without the correction, the baseline to compare it with).

NSGS's time here is that of `solve-fclib` on the assembled W, 3-4 x slower a sweep than a run's own body-based
sweep; with --case the row also gives the run's time for the step, estimated as its sweeps x the case's wall
time per sweep (`run_step_s_est`): compare NSN's time with that.

Prints one JSON line per method and step (iterations or sweeps, time, residual reached, rows that changed
state per iteration) and appends the rows to benchmarks/results/step_methods.csv. docs/solver.md, "Measured and
removed", gives the measurement.
"""

from __future__ import annotations

import argparse
import json
import time

import h5py
import numpy as np
from scipy import sparse
from scipy.sparse.linalg import LinearOperator, cg, eigsh, splu

from _results import RESULTS, append_rows, machine
from rockcd.core.fclib.problem import reduced_dofs, contact_matrix
from rockcd.core.fclib.read import read_fclib
from rockcd.core.fclib.solve import law_residual, solve_fclib
from rockcd.solver_ext import binding as B

MAX_ITER = 50  # default of --max-iter
ARMIJO = 1e-4


def _factor(K):
    """SuperLU of the SPD bodies' matrix, in symmetric mode on minimum degree of A^T + A."""
    return splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))


class Step:
    """One exported step's whole problem with rockcd's laws, and its bodies' space."""

    def __init__(self, path: str):
        p = read_fclib(path)
        x = p.rockcd
        if x is None or not x["attrs"].get("include_bonds"):
            raise SystemExit(f"{path}: export the step with --include-bonds (the whole problem, rockcd's laws)")
        self.path, self.x = path, x
        self.W, self.q = x["W"], x["q"].astype(float)
        self.law, self.b = x["law"].astype(float), x["target"].astype(float)
        self.w = self.W.diagonal().reshape(-1, 2)
        inv_mass = x["inv_mass"]
        H = contact_matrix({"jac": x["jac"], "bodies": x["bodies"]}, len(inv_mass))
        E, lam = reduced_dofs(inv_mass)
        self.Hr = (E.T @ H).tocsc()              # reduced body coordinates x contact rows: W = Hr^T diag(lam) Hr
        self.lam = lam
        self.r0 = x["start"].astype(float).reshape(-1)

    def residual(self, r):
        u = self.W @ r + self.q
        F = law_residual(r, u, law=self.law, target=self.b, wdiag=self.w)
        return F, u

    def error(self, r, F) -> float:
        return float(np.abs(F).max() / max(np.abs(r).max(), 1e-300))


def _direction_rows(s: Step, r, u, F):
    """The generalised-Jacobian split of a Newton step on the natural map: (inside, d, I, rhs). Rows at a
    bound are put onto it (d = -F, a lagged friction bound); the rows inside, I, are left to the bodies'
    system with its right-hand side rhs = -(diag W_II F_I + W_IO d_O)."""
    A, T0, muT = s.law[:, 0], s.law[:, 1], s.law[:, 2]
    R, U = r.reshape(-1, 2), u.reshape(-1, 2)
    zn = R[:, 0] + A - (U[:, 0] - s.b[:, 0]) / s.w[:, 0]
    T = T0 + muT * np.maximum(R[:, 0], 0.0)
    y = R[:, 1] - (U[:, 1] - s.b[:, 1]) / s.w[:, 1]
    inside = np.column_stack([zn > 0.0, np.abs(y) < T]).reshape(-1)
    Ff = F.reshape(-1)
    d = np.zeros_like(r)
    out = ~inside
    d[out] = -Ff[out]
    I = np.flatnonzero(inside)
    rhs = -(s.w.reshape(-1)[I] * Ff[I]) - (s.W[I][:, out] @ d[out]) if I.size else np.zeros(0)
    return inside, d, I, rhs


def _bodies_system(s: Step, I, D, rhs):
    """(W_II + diag D) d_I = rhs through the bodies' space (Woodbury): (HI, K, y1, g) with K the SPD matrix
    Lambda^-1 + H_I D^-1 H_I^T; then d_I = y1 - H_I^T K^-1 g / D."""
    HI = s.Hr[:, I]
    K = (sparse.diags(1.0 / s.lam) + HI @ sparse.diags(1.0 / D) @ HI.T).tocsc()
    y1 = rhs / D
    return HI, K, y1, HI @ y1


def newton(s: Step, target: float, eps: float, max_iter: int = MAX_ITER, adaptive: bool = False,
           fallback: int = 0, pcg: int = 0, pre: int = 0) -> dict:
    """NSN from the warm start. adaptive: the proximal term shrinks with the residual (eps * error / error_0,
    Levenberg-Marquardt's choice for non-isolated solutions); fallback: on a failed line search, that many
    NSGS sweeps (momentum) from the iterate instead of stopping (counted in the row); pcg > 0: the bodies'
    system is factored once and later iterations solve theirs by conjugate gradients preconditioned by that
    factorization (their matrix differs from it by the rows that changed state), refactored when CG needs more
    than pcg iterations; pre: that many NSGS sweeps (momentum) from the warm start before the first Newton
    iteration (timed and counted)."""
    t0 = time.perf_counter()
    r = s.r0.copy()
    if pre:
        r, _, _ = B.solve_local_problem(s.W, s.q, r0=r, tol=1e-300, max_sweeps=pre, min_sweeps=pre,
                                        acceleration="momentum", law=s.law, target=s.b)
    F, u = s.residual(r)
    theta = 0.5 * float(np.sum(F * F))
    wflat = s.w.reshape(-1)
    prev_in = None
    changes, lengths, factor_s = [], [], 0.0
    it, why = 0, "max_iter"
    start_error = s.error(r, F)
    sweeps = pre
    lu, n_factor, cg_its, refactor = None, 0, 0, True
    while it < max_iter:
        if s.error(r, F) <= target:
            why = "target"
            break
        inside, d, I, rhs = _direction_rows(s, r, u, F)
        if prev_in is not None:
            changes.append(int(np.count_nonzero(inside != prev_in)))
        prev_in = inside
        if I.size:
            e_k = eps * min(1.0, s.error(r, F) / start_error) if adaptive else eps
            D = e_k * wflat[I]                   # the proximal term eps diag(W_II)
            tf = time.perf_counter()
            HI, K, y1, g = _bodies_system(s, I, D, rhs)
            if pcg == 0 or refactor:
                lu = _factor(K)
                n_factor += 1
                z = lu.solve(g)
                refactor = False
            else:
                its = [0]
                z, info = cg(K, g, rtol=1e-10, maxiter=pcg, M=LinearOperator(K.shape, lu.solve),
                             callback=lambda _: its.__setitem__(0, its[0] + 1))
                cg_its += its[0]
                if info != 0:                    # not converged within pcg iterations: factor this one
                    lu = _factor(K)
                    n_factor += 1
                    z = lu.solve(g)
            d[I] = y1 - (HI.T @ z) / D
            factor_s += time.perf_counter() - tf
        t, ok = 1.0, False
        while t >= 2.0 ** -30:
            rn = r + t * d
            Fn, un = s.residual(rn)
            th = 0.5 * float(np.sum(Fn * Fn))
            if th <= (1.0 - 2.0 * ARMIJO * t) * theta:
                ok = True
                break
            t *= 0.5
        it += 1
        if not ok and fallback:
            r, _, _ = B.solve_local_problem(s.W, s.q, r0=r, tol=1e-300, max_sweeps=fallback, min_sweeps=fallback,
                                            acceleration="momentum", law=s.law, target=s.b)
            sweeps += fallback
            F, u = s.residual(r)
            theta = 0.5 * float(np.sum(F * F))
            continue
        if not ok:
            why = "stalled"
            break
        lengths.append(t)
        r, F, u, theta = rn, Fn, un, th
    wall = time.perf_counter() - t0
    name = (f"nsn eps={eps:g}" + (" adaptive" if adaptive else "") + (f" fallback={fallback}" if fallback else "")
            + (f" pcg={pcg}" if pcg else "") + (f" pre={pre}" if pre else ""))
    return {"method": name, "iterations": it, "nsgs_sweeps": sweeps, "factorizations": n_factor,
            "cg_iterations": cg_its, "stop": why, "time_s": round(wall, 4),
            # factor_s: the bodies' system's linear algebra (assembly, factorization or CG, solves)
            "factor_s": round(factor_s, 4), "start_residual": start_error, "law_residual": s.error(r, F),
            "median_step_length": float(np.median(lengths)) if lengths else None,
            "median_state_changes": float(np.median(changes)) if changes else None,
            "rows": int(r.size)}


def apgd(s: Step, target: float, max_iter: int) -> dict:
    """APGD (Nesterov's accelerated projected gradient with adaptive step and restart, as in Project Chrono) on
    1/2 r.W r + (q - b).r over rockcd's bounds, from the warm start, in the variables x = sqrt(diag W) r (a
    Jacobi scaling). The bounds: r_n >= -A, |r_t| <= T0 + mu_T max(r_n, 0), the friction bound taken at the
    projected r_n (Coulomb is not a convex set's projection; on the few frictional rows this is a lag). One
    product with W an iteration (W y carried by linearity), plus one per backtrack and those of the first step
    length's eigenvalue estimate; the law residual is read every 10 iterations."""
    t0 = time.perf_counter()
    d = s.W.diagonal()
    sq = np.sqrt(np.where(d > 0, d, 1.0))
    A, T0, muT = s.law[:, 0], s.law[:, 1], s.law[:, 2]
    c = s.q - s.b.reshape(-1)

    def proj(x):
        r = (x / sq).reshape(-1, 2)
        rn = np.maximum(r[:, 0], -A)
        T = T0 + muT * np.maximum(rn, 0.0)
        rt = np.clip(r[:, 1], -T, T)
        return (np.column_stack([rn, rt]).reshape(-1)) * sq

    def grad_obj(x, Wr):          # gradient in x and the objective, from W r with r = x / sq
        r = x / sq
        return (Wr + c) / sq, 0.5 * float(r @ Wr) + float(c @ r)

    x = proj(s.r0 * sq)
    Wx = s.W @ (x / sq)
    y, Wy = x.copy(), Wx.copy()
    Ws = sparse.diags(1.0 / sq) @ s.W @ sparse.diags(1.0 / sq)
    n_eig = [0]

    def ws_matvec(v):
        n_eig[0] += 1
        return Ws @ v

    # the first step length 1 / L; the products the estimate takes are counted with the iterations'
    # (from a fixed start vector: ARPACK's random one made the iteration counts differ from run to run)
    L = float(eigsh(LinearOperator(Ws.shape, ws_matvec, dtype=float), k=1, return_eigenvectors=False,
                    tol=1e-2, v0=np.ones(Ws.shape[0]))[0])
    th, products, restarts, it, why = 1.0, 1 + n_eig[0], 0, 0, "max_iter"
    F, _ = s.residual(x / sq)
    start_error = s.error(x / sq, F)
    while it < max_iter:
        g, fy = grad_obj(y, Wy)
        while True:
            xn = proj(y - g / L)
            Wxn = s.W @ (xn / sq)
            products += 1
            _, fx = grad_obj(xn, Wxn)
            dx = xn - y
            if fx <= fy + float(g @ dx) + 0.5 * L * float(dx @ dx) + 1e-14 * abs(fy):
                break
            L *= 2.0
        thn = 0.5 * (-th * th + th * np.sqrt(th * th + 4.0))
        beta = th * (1.0 - th) / (th * th + thn)
        if float(g @ (xn - x)) > 0.0:             # the gradient restart of O'Donoghue and Candes
            y, Wy, thn = xn.copy(), Wxn.copy(), 1.0
            restarts += 1
        else:
            y = xn + beta * (xn - x)
            Wy = Wxn + beta * (Wxn - Wx)
        x, Wx, th = xn, Wxn, thn
        L *= 0.9
        it += 1
        if it % 10 == 0:
            F, _ = s.residual(x / sq)
            if s.error(x / sq, F) <= target:
                why = "target"
                break
    r = x / sq
    F, _ = s.residual(r)
    return {"method": "apgd", "iterations": it, "products": products, "restarts": restarts, "stop": why,
            "time_s": round(time.perf_counter() - t0, 4), "start_residual": start_error,
            "law_residual": s.error(r, F), "rows": int(r.size)}


def aggregates(pairs: np.ndarray, n: int, levels: int = 1) -> np.ndarray:
    """Plain aggregation of the n bodies on the graph of the rows' body pairs (Vanek's two passes: a root
    whose neighbours are all free takes them; a body left over joins a neighbour's aggregate, else its
    own), repeated ``levels`` times on the aggregates' graph. Returns each body's aggregate (0 .. n_agg-1)."""
    agg = np.arange(n)
    for _ in range(levels):
        m = int(agg.max()) + 1
        a, b = agg[pairs[:, 0]], agg[pairs[:, 1]]
        keep = a != b
        G = sparse.coo_matrix((np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(m, m)).tocsr()
        G = ((G + G.T) > 0).tocsr()
        lab = np.full(m, -1)
        k = 0
        for i in range(m):                     # pass 1: roots with free neighbourhoods
            nb = G.indices[G.indptr[i]:G.indptr[i + 1]]
            if lab[i] < 0 and np.all(lab[nb] < 0):
                lab[i] = k
                lab[nb] = k
                k += 1
        for i in np.flatnonzero(lab < 0):      # pass 2: the rest join a neighbour's aggregate
            nb = G.indices[G.indptr[i]:G.indptr[i + 1]]
            got = lab[nb][lab[nb] >= 0]
            if got.size:
                lab[i] = got[0]
            else:
                lab[i] = k
                k += 1
        agg = lab[agg]
    return agg


class TwoLevel:
    """A symmetric two-level preconditioner for the bodies' SPD matrix K: damped Jacobi before and after a
    Galerkin coarse solve on smoothed aggregation (P = (I - 4/(3 rho) D^-1 K) P0, P0 piecewise constant on
    each aggregate per body coordinate, mapped to the reduced coordinates). Counts its products with K."""

    def __init__(self, K, P0):
        self.K = K
        self.dinv = 1.0 / K.diagonal()
        DK = sparse.diags(self.dinv) @ K
        v = np.ones(K.shape[0])
        for _ in range(15):                    # rho(D^-1 K) by power iteration
            v = DK @ v
            v /= np.linalg.norm(v)
        rho = float(v @ (DK @ v))
        self.omega = 1.0 / rho
        P = (P0 - (4.0 / (3.0 * rho)) * (DK @ P0)).tocsc()
        self.P = P
        Kc = (P.T @ K @ P).tocsc()
        self.coarse = _factor(Kc + sparse.identity(Kc.shape[0]) * 1e-14 * abs(Kc.diagonal()).max())
        self.products = 0

    def apply(self, g):
        x = self.omega * self.dinv * g
        r = g - self.K @ x
        x = x + self.P @ self.coarse.solve(self.P.T @ r)
        r = g - self.K @ x
        self.products += 2
        return x + self.omega * self.dinv * r


def tnn_amg(s: Step, target: float, nu: int, kappa: float, cg_its: int, levels: int, max_cycles: int,
            acceleration: str = "momentum") -> dict:
    """NSGS with a truncated Newton correction every ``nu`` sweeps (TNNMG's shape), the correction's linear
    system solved inexactly by ``cg_its`` iterations of CG preconditioned by a two-level aggregation
    (TwoLevel) instead of a direct solve: the coarse correction docs/solver.md listed as untried. The
    direction is newton()'s with the proximal term kappa diag W_II; Armijo on |F|^2 / 2, the correction
    skipped when no step length decreases it. Sweeps on the assembled W are timed apart from the linear
    algebra (la_s: K's assembly, the preconditioner's setup, CG)."""
    t0 = time.perf_counter()
    nb = s.Hr.shape[0]
    # the aggregates, over the full body coordinates, mapped to the reduced ones (E^T P0)
    inv_mass = s.x["inv_mass"]
    E, _ = reduced_dofs(inv_mass)
    agg = aggregates(np.asarray(s.x["bodies"]), len(inv_mass), levels)
    n_agg = int(agg.max()) + 1
    rows_ = np.arange(3 * len(inv_mass))
    P0full = sparse.csr_matrix((np.ones(rows_.size), (rows_, 3 * agg[rows_ // 3] + rows_ % 3)),
                               shape=(3 * len(inv_mass), 3 * n_agg))
    P0 = (E.T @ P0full).tocsr()
    P0 = P0[:, np.flatnonzero(np.asarray(abs(P0).sum(axis=0)).ravel() > 0)]
    wflat = s.w.reshape(-1)
    r = s.r0.copy()
    sweeps, cycles, accepted, products, cg_total, la_s, sweep_s = 0, 0, 0, 0, 0, 0.0, 0.0
    F, u = s.residual(r)
    start_error = s.error(r, F)
    why = "max_cycles"
    while cycles < max_cycles:
        ts = time.perf_counter()
        r, _, _ = B.solve_local_problem(s.W, s.q, r0=r, tol=1e-300, max_sweeps=nu, min_sweeps=nu,
                                        acceleration=acceleration, law=s.law, target=s.b)
        sweep_s += time.perf_counter() - ts
        sweeps += nu
        F, u = s.residual(r)
        if s.error(r, F) <= target:
            why = "target"
            break
        cycles += 1
        if cg_its == 0:                        # the baseline: the same sweeps, called nu at a time, no correction
            continue
        tl = time.perf_counter()
        _, d, I, rhs = _direction_rows(s, r, u, F)
        if I.size:
            D = kappa * wflat[I]
            HI, K, y1, g = _bodies_system(s, I, D, rhs)
            K = K.tocsr()
            pre = TwoLevel(K, P0)
            its = [0]
            z, _ = cg(K, g, rtol=1e-12, maxiter=cg_its, M=LinearOperator(K.shape, pre.apply),
                      callback=lambda _: its.__setitem__(0, its[0] + 1))
            products += pre.products + its[0] + 1
            cg_total += its[0]
            d[I] = y1 - (HI.T @ z) / D
        theta = 0.5 * float(np.sum(F * F))
        t = 1.0
        while t >= 2.0 ** -10:
            rn = r + t * d
            Fn, un = s.residual(rn)
            if 0.5 * float(np.sum(Fn * Fn)) <= (1.0 - 2.0 * ARMIJO * t) * theta:
                r, F, u = rn, Fn, un
                accepted += 1
                break
            t *= 0.5
        la_s += time.perf_counter() - tl
        if s.error(r, F) <= target:
            why = "target"
            break
    name = f"tnn-amg nu={nu} kappa={kappa:g} cg={cg_its} levels={levels}" + (
        "" if acceleration == "momentum" else f" sweeps={acceleration}")
    return {"method": name, "iterations": sweeps,
            "nsgs_sweeps": sweeps, "corrections": cycles if cg_its else 0, "accepted": accepted, "cg_iterations": cg_total,
            "K_products": products, "aggregates": n_agg, "stop": why, "time_s": round(time.perf_counter() - t0, 4),
            "sweep_s": round(sweep_s, 4), "la_s": round(la_s, 4), "start_residual": start_error,
            "law_residual": s.error(r, F), "rows": int(r.size), "dofs": nb}


def nsgs(s: Step, tol: float) -> dict:
    res = solve_fclib(s.path, tol=tol, max_sweeps=200000, laws="rockcd", start="warm", acceleration="momentum")
    rep = res.report
    return {"method": f"nsgs momentum tol={tol:.3g}", "iterations": rep["sweeps"],
            "stop": "converged" if rep["converged"] else "cap", "time_s": round(rep["time_s"], 4),
            "law_residual": rep["law_residual"], "rows": int(len(s.q))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("steps", nargs="+")
    ap.add_argument("--eps", type=float, nargs="+", default=[1e-3], help="the proximal term(s), one NSN run each")
    ap.add_argument("--max-iter", type=int, default=MAX_ITER)
    ap.add_argument("--adaptive", action="store_true", help="the proximal term shrinks with the residual")
    ap.add_argument("--fallback", type=int, default=0, help="NSGS sweeps on a failed line search (0: stop)")
    ap.add_argument("--pcg", type=int, default=0, help="CG iterations preconditioned by the last factorization "
                    "before refactoring (0: a factorization every iteration)")
    ap.add_argument("--pre", type=int, nargs="+", default=[0], help="NSGS sweeps before the first Newton iteration")
    ap.add_argument("--target-scale", type=float, default=1.0, help="NSN's target: this times the law residual "
                    "NSGS reaches at the run's tol (0.05: about that of NSGS at tol / 10)")
    ap.add_argument("--no-reference", action="store_true", help="skip the tighter NSGS solves")
    ap.add_argument("--case", nargs="+", default=[], help="the case file(s) the steps came from, in the same order "
                    "(or one for all): the run's own time for the step is estimated as its sweeps x the case's "
                    "wall time per sweep (the assembled-W NSGS of solve-fclib is slower than a run's sweep)")
    ap.add_argument("--methods", nargs="+", choices=("nsn", "apgd", "tnn-amg"), default=["nsn"])
    ap.add_argument("--nu", type=int, nargs="+", default=[10], help="tnn-amg: NSGS sweeps between corrections")
    ap.add_argument("--kappa", type=float, nargs="+", default=[1e-2], help="tnn-amg: the proximal term")
    ap.add_argument("--cg-its", type=int, nargs="+", default=[10], help="tnn-amg: CG iterations a correction "
                    "(0: no correction, the sweeps alone called nu at a time: the baseline)")
    ap.add_argument("--sweeps", nargs="+", choices=("momentum", "none"), default=["momentum"],
                    help="tnn-amg: the NSGS between corrections (none: plain Gauss-Seidel, which keeps no state "
                    "across calls; momentum restarts its extrapolation at each call)")
    ap.add_argument("--levels", type=int, nargs="+", default=[1], help="tnn-amg: aggregation passes (aggregates "
                    "of about 7, 50, ... cells)")
    ap.add_argument("--apgd-factor", type=float, default=20.0,
                    help="APGD's iteration cap and tnn-amg's sweep cap: this times the sweeps NSGS took at the run's tol")
    ap.add_argument("--no-csv", action="store_true")
    a = ap.parse_args()
    rows = []
    for k, path in enumerate(a.steps):
        s = Step(path)
        attrs = s.x["attrs"]
        tol = float(attrs["tol"])
        base = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "file": path,
                "step": attrs.get("step"), "n_cells": int(np.count_nonzero(s.lam > 0) // 3),
                "run_sweeps": attrs.get("sweeps")}
        if a.case:
            with h5py.File(a.case[min(k, len(a.case) - 1)], "r") as f:
                summ = f["summary"].attrs
                per_sweep = float(summ["wall_s"]) / float(summ["sweeps"])
                base["run_step_s_est"] = round(float(attrs["sweeps"]) * per_sweep, 4)
        ref = nsgs(s, tol)
        target = ref["law_residual"] * a.target_scale
        tight = [] if a.no_reference else [nsgs(s, tol / 10), nsgs(s, tol / 100)]
        runs = [newton(s, target, e, a.max_iter, a.adaptive, a.fallback, a.pcg, pre)
                for e in a.eps for pre in a.pre] if "nsn" in a.methods else []
        if "apgd" in a.methods:
            runs.append(apgd(s, target, int(a.apgd_factor * ref["iterations"])))
        if "tnn-amg" in a.methods:
            cap = int(a.apgd_factor * ref["iterations"])
            runs += [tnn_amg(s, target, nu, kap, its, lev, max(cap // nu, 1), acc) for acc in a.sweeps
                     for nu in a.nu for kap in a.kappa for its in a.cg_its for lev in a.levels]
        for row in [ref] + tight + runs:
            row = {**base, "target_residual": target, **row}
            rows.append(row)
            print(json.dumps(row), flush=True)
    if not a.no_csv:
        append_rows(RESULTS / "step_methods.csv", rows)


if __name__ == "__main__":
    main()
