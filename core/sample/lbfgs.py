"""L-BFGS for the CVT energy, in numpy, with the same bits on every machine.

scipy's L-BFGS-B does its vector algebra in BLAS (ddot, daxpy, dpotrf):
OpenBLAS chooses those kernels by CPU, and they sum in other orders, with
or without FMA, so the same seed gave samples that differ from the 11th
digit on under two kernels of one machine, and between the Intel and the AMD
machine of issue 22 (docs/reproducibility.md). Here every
inner product is ``np.sum(a * b)``: an elementwise product, then numpy's
pairwise sum, whose order is fixed by numpy's source whatever the CPU; the
rest is elementwise arithmetic.

The method is the textbook one (Nocedal & Wright, Numerical Optimization,
2nd ed., algorithms 7.4 and 7.5): the two-loop recursion over the last
``memory`` steps, the initial inverse Hessian ``gamma I`` with
``gamma = s.y / y.y``, a pair skipped unless ``s.y > eps y.y`` (as L-BFGS-B);
the step is found by the weak Wolfe line search by bisection and doubling of
Lewis & Overton (Math. Program. 141, 2013), which needs no second
derivative and copes with the energy's kinks (a Voronoi topology change).
"""

from __future__ import annotations

from collections import deque

import numpy as np

C1, C2 = 1e-4, 0.9        # sufficient decrease, curvature (weak Wolfe)
MAX_TRIALS = 30           # function evaluations of one line search
_EPS = np.finfo(np.float64).eps


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """a . b in a fixed order (elementwise product, numpy's pairwise sum): no BLAS."""
    return float(np.sum(a * b))


def minimize(fun, x0: np.ndarray, *, max_evals: int, first_step: float, memory: int = 10, stop=None):
    """Minimise ``fun(x) -> (f, g)`` from ``x0`` (1-D) by L-BFGS.

    ``first_step`` scales the first direction (-first_step * g) and any
    restart; ``stop(x)``, called after every evaluation, ends the search at
    that point when it returns True. At most ``max_evals`` evaluations.
    Returns ``(x, status)``: the point where ``stop`` held ('stopped'), else
    the last accepted iterate, with 'budget' (evaluations used up) or
    'stalled' (a line search found no Wolfe step, or the gradient vanished).
    """
    x = np.array(x0, dtype=np.float64)
    f, g = fun(x)
    evals = 1
    if stop is not None and stop(x):
        return x, "stopped"
    pairs: deque = deque(maxlen=memory)   # (s, y, 1 / s.y) of the last steps, oldest first
    gamma = first_step
    while True:
        if evals >= max_evals:
            return x, "budget"
        d = -_inverse_hessian_times(g, pairs, gamma)
        gd = dot(g, d)
        if not gd < 0.0:                 # not a descent direction: forget the curvature pairs
            pairs.clear()
            gamma = first_step
            d = -gamma * g
            gd = dot(g, d)
            if not gd < 0.0:
                return x, "stalled"
        lo, hi, a = 0.0, np.inf, 1.0
        for _ in range(MAX_TRIALS):
            xt = x + a * d
            ft, gt = fun(xt)
            evals += 1
            if stop is not None and stop(xt):
                return xt, "stopped"
            if ft > f + C1 * a * gd:       # not enough decrease: step too long
                hi = a
            elif dot(gt, d) < C2 * gd:     # still descending steeply: step too short
                lo = a
            else:
                break
            if evals >= max_evals:
                return x, "budget"
            a = 0.5 * (lo + hi) if hi < np.inf else 2.0 * lo
        else:
            return x, "stalled"
        s, y = xt - x, gt - g
        sy, yy = dot(s, y), dot(y, y)
        if sy > _EPS * yy:
            pairs.append((s, y, 1.0 / sy))
            gamma = sy / yy
        x, f, g = xt, ft, gt


def _inverse_hessian_times(g, pairs, gamma):
    """H g by the two-loop recursion (H: the L-BFGS inverse Hessian, H0 = gamma I)."""
    q = g.copy()
    alpha = []
    for s, y, rho in reversed(pairs):
        a = rho * dot(s, q)
        alpha.append(a)
        q -= a * y
    r = gamma * q
    for (s, y, rho), a in zip(pairs, reversed(alpha)):
        b = rho * dot(y, r)
        r += (a - b) * s
    return r
