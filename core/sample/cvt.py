"""Generated samples: the centroidal Voronoi tessellation of a stretched disc (see rockcd.core.sample).

The same seed gives the same sample, bit for bit, on every x86-64 machine
(docs/reproducibility.md): whatever feeds the geometry is IEEE-754's
correctly rounded arithmetic (+, -, *, /, sqrt), sums in numpy's fixed
order, integer work and sorting, Qhull and the KD-tree (scipy's own compiled
code, no CPU dispatch). No BLAS (the L-BFGS is rockcd.core.sample.lbfgs, not
scipy's), no libm transcendental (cos and sin by geometry.cos_sin_turns,
angular order by geometry.pseudo_angle) and no ``**`` on floats (glibc's pow).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay, cKDTree

from rockcd.core import geometry as geo
from rockcd.core.interrupt import checkpoint
from rockcd.core.sample import lbfgs
from rockcd.core.sample.checks import (DEFAULT_LLOYD_TOL, DEFAULT_N_REF_CELLS, DEFAULT_SEED, N_CELLS_MAX,
                                       N_CELLS_MIN, check_count, check_diameter, check_eta, check_lloyd_tol,
                                       check_seed)
from rockcd.core.sample.model import FORMAT_VERSION, Sample

DEFAULT_MAX_LLOYD = 3000
_MERGE_REL = 1e-3  # merge rim points closer than this fraction of the cell size
_BOND_REL_TOL = 0.01  # the bond-length solve's tolerance (relative)


# ==========================================================================
# the CVT


def _auto_rim_segments(diameter: float, n_cells: int, eta: float) -> int:
    """Rim edges about half the cells' smallest dimension h / sqrt(eta); >= 64, multiple of 4."""
    h = math.sqrt(math.pi * diameter * diameter / 4.0 / n_cells)
    n = math.ceil(math.pi * diameter / (0.5 * h / math.sqrt(eta)))
    return max(64, 4 * math.ceil(n / 4))


class _Domain:
    """The rim: a regular N-gon inscribed in the circle, vertex at the top, centred at 0.

    Vertex k at a quarter turn plus k/N turns (CCW), edge k from vertex k to k+1.
    """

    def __init__(self, radius: float, n_seg: int):
        self.R = radius
        self.N = n_seg
        k = np.arange(n_seg)
        # angles in turns, each one division of integers: vertex k at 1/4 + k/N, edge k's normal at 1/4 + (k + 1/2)/N
        self.rim = radius * np.stack(geo.cos_sin_turns((n_seg + 4 * k) / (4 * n_seg)), axis=1)
        self.normals = np.stack(geo.cos_sin_turns((n_seg + 4 * k + 2) / (4 * n_seg)), axis=1)
        c_half, _ = geo.cos_sin_turns(0.5 / n_seg)
        _, s_full = geo.cos_sin_turns(1.0 / n_seg)
        self.apothem = radius * float(c_half)
        self.area = 0.5 * n_seg * radius * radius * float(s_full)
        # each vertex's pseudo-angle counted from vertex 0 (the top, pseudo-angle 1): increasing in k
        self._sector_start = self._from_top(geo.pseudo_angle(self.rim[:, 0], self.rim[:, 1]))

    @staticmethod
    def _from_top(a):
        return np.where(a >= 1.0, a - 1.0, a + 3.0)

    def inside(self, p: np.ndarray) -> np.ndarray:
        """Strictly-or-on inside flag for points (m, 2): against the edge of the rim sector they lie in."""
        a = self._from_top(geo.pseudo_angle(p[:, 0], p[:, 1]))
        k = np.searchsorted(self._sector_start, a, side="right") - 1
        n = self.normals[k]
        return p[:, 0] * n[:, 0] + p[:, 1] * n[:, 1] <= self.apothem

    def clip_segments(self, a: np.ndarray, b: np.ndarray):
        """Cyrus-Beck: parameters (t0, t1) of segments a + t (b - a) inside the rim."""
        d = b - a
        nx, ny = self.normals[:, 0], self.normals[:, 1]
        # (m, N) by broadcasting, not matmul: BLAS threads only cost time here
        num = self.apothem - (a[:, :1] * nx + a[:, 1:] * ny)
        den = d[:, :1] * nx + d[:, 1:] * ny
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        t_hi = np.where(den > 0, t, np.inf).min(axis=1)
        t_lo = np.where(den < 0, t, -np.inf).max(axis=1)
        parallel_out = np.any((den == 0) & (num < 0), axis=1)
        t0 = np.maximum(t_lo, 0.0)
        t1 = np.minimum(t_hi, 1.0)
        t1 = np.where(parallel_out, t0, t1)
        return t0, t1


def _circumcenters(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Circumcentres (nt, 2) of triangles tri (nt, 3) of points p, relative to the first vertex."""
    a = p[tri[:, 0]]
    b = p[tri[:, 1]] - a
    c = p[tri[:, 2]] - a
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    b2 = np.sum(b * b, axis=1)
    c2 = np.sum(c * c, axis=1)
    ux = (c[:, 1] * b2 - b[:, 1] * c2) / d
    uy = (b[:, 0] * c2 - c[:, 0] * b2) / d
    return a + np.stack([ux, uy], axis=1)


def _merge_close_points(pts, ridge_ends, rim_pt, nvv, rim_base, eps):
    """Fuse points closer than eps: short ridges collapse, near rim points fuse.

    The survivor of a group is a rim vertex if it has one, else a crossing,
    else an interior vertex (lowest index), so the rim polygon never moves.
    Returns the remapped (ridge_ends, rim_pt).
    """
    npts = pts.shape[0]
    rl = np.linalg.norm(pts[ridge_ends[:, 1]] - pts[ridge_ends[:, 0]], axis=1)
    short = ridge_ends[rl < eps]
    bidx = np.arange(nvv, npts)
    bpairs = cKDTree(pts[bidx]).query_pairs(eps, output_type="ndarray").reshape(-1, 2) + nvv
    pairs = np.vstack([short, bpairs])
    if not pairs.size:
        return ridge_ends, rim_pt
    rep = np.arange(npts)
    used, inv = np.unique(pairs, return_inverse=True)
    inv = inv.reshape(-1, 2)
    m = used.size
    g = coo_matrix((np.ones(inv.shape[0]), (inv[:, 0], inv[:, 1])), shape=(m, m))
    ncomp, lab = connected_components(g, directed=False)
    kind = np.where(used >= rim_base, 0, np.where(used >= nvv, 1, 2))
    prio = kind * npts + used
    best = np.full(ncomp, np.iinfo(np.int64).max)
    np.minimum.at(best, lab, prio)
    rep[used] = best[lab] % npts
    return rep[ridge_ends], rep[rim_pt]


def _tessellate(seeds_s: np.ndarray, scale: np.ndarray, dom: _Domain, h: float, with_bonds: bool = True):
    """Clipped Voronoi tessellation of the rim for seeds given in stretched coordinates.

    The Voronoi diagram is read off the Delaunay triangulation (vertices =
    circumcentres, ridges = duals of the Delaunay edges, rays for hull edges). Returns (vertices,
    offsets, bonds, bond_ends) in disc coordinates; bonds sorted (i < j,
    lexicographic).
    """
    n = seeds_s.shape[0]
    dt = Delaunay(seeds_s)
    simp = dt.simplices
    nbr = dt.neighbors
    nt = simp.shape[0]
    # Delaunay edge (t, k) = the side of triangle t opposite its vertex k
    t = np.repeat(np.arange(nt), 3)
    k = np.tile(np.arange(3), nt)
    tn = nbr.ravel()
    va = simp[t, (k + 1) % 3]
    vb = simp[t, (k + 2) % 3]
    cc = _circumcenters(seeds_s, simp)
    # interior edges: the ridge joins the circumcentres of the two triangles
    sel = tn > t
    # hull edges: the ridge is a ray from the circumcentre, outward normal to the
    # edge; cut it at a far point (always outside the rim) that clipping removes
    hull = tn == -1
    th = t[hull]
    ha, hb, hc = seeds_s[va[hull]], seeds_s[vb[hull]], seeds_s[simp[th, k[hull]]]
    e = hb - ha
    nrm = np.stack([e[:, 1], -e[:, 0]], axis=1)
    nrm *= np.where(np.sum(nrm * (ha - hc), axis=1) > 0, 1.0, -1.0)[:, None]
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    reach = np.linalg.norm(cc[th], axis=1) + 4.0 * dom.R * float(scale.max())
    far = cc[th] + reach[:, None] * nrm
    rp = np.concatenate([np.stack([va[sel], vb[sel]], axis=1), np.stack([va[hull], vb[hull]], axis=1)])
    rv = np.concatenate([np.stack([t[sel], tn[sel]], axis=1), np.stack([th, nt + np.arange(th.size)], axis=1)])
    vv = np.vstack([cc, far]) / scale  # Voronoi vertices (and far ray ends) in disc coordinates
    nvv = vv.shape[0]
    ins = dom.inside(vv)

    # --- ridges: keep inside ones, clip the others once (shared by both cells)
    both_in = ins[rv[:, 0]] & ins[rv[:, 1]]
    cand = np.flatnonzero(~both_in)
    pa, pb = vv[rv[cand, 0]], vv[rv[cand, 1]]
    t0, t1 = dom.clip_segments(pa, pb)
    seg_len = (t1 - t0) * np.linalg.norm(pb - pa, axis=1)
    keep_c = seg_len > 1e-12 * h
    cand, t0, t1, pa, pb = cand[keep_c], t0[keep_c], t1[keep_c], pa[keep_c], pb[keep_c]
    e0 = rv[cand, 0].copy()
    e1 = rv[cand, 1].copy()
    out0 = ~ins[e0]
    out1 = ~ins[e1]
    xa = pa[out0] + t0[out0, None] * (pb[out0] - pa[out0])
    xb = pa[out1] + t1[out1, None] * (pb[out1] - pa[out1])
    nxa = xa.shape[0]
    e0[out0] = nvv + np.arange(nxa)
    e1[out1] = nvv + nxa + np.arange(xb.shape[0])
    crossings = np.vstack([xa, xb])
    ncr = crossings.shape[0]
    ridge_ends = rv.copy()
    ridge_ends[cand] = np.stack([e0, e1], axis=1)
    kept = both_in.copy()
    kept[cand] = True
    ridge_ends = ridge_ends[kept]
    ridge_cells = rp[kept]

    rim_base = nvv + ncr
    pts = np.vstack([vv, crossings, dom.rim])
    seeds_o = seeds_s / scale
    _, rim_cell = cKDTree(seeds_s).query(dom.rim * scale)  # rim vertex -> nearest seed's cell
    rim_pt = rim_base + np.arange(dom.N)

    if with_bonds:
        ridge_ends, rim_pt = _merge_close_points(pts, ridge_ends, rim_pt, nvv, rim_base, _MERGE_REL * h)

    # --- (cell, point) incidences. Walking a cell CCW, every ridge starts at one
    # of its two ends, so each ridge gives each of its cells one vertex (its CCW
    # start); a ridge ending on the rim also gives its end crossing; the rim
    # vertices in the cell's region close the chain.
    p0, p1 = pts[ridge_ends[:, 0]], pts[ridge_ends[:, 1]]
    rc0, rc1 = ridge_cells[:, 0], ridge_cells[:, 1]
    d = p1 - p0
    w = seeds_o[rc0] - p0
    left = d[:, 0] * w[:, 1] - d[:, 1] * w[:, 0] > 0  # cell rc0 lies left of p0 -> p1
    start0 = np.where(left, ridge_ends[:, 0], ridge_ends[:, 1])  # CCW start for rc0
    start1 = np.where(left, ridge_ends[:, 1], ridge_ends[:, 0])  # CCW start for rc1
    end0, end1 = start1, start0
    on_rim0 = end0 >= nvv
    on_rim1 = end1 >= nvv
    cid = np.concatenate([rc0, rc1, rc0[on_rim0], rc1[on_rim1], rim_cell])
    pid = np.concatenate([start0, start1, end0[on_rim0], end1[on_rim1], rim_pt])
    rel = pts[pid] - seeds_o[cid]
    # one float sort key: cell index, then angle about the seed as a pseudo-angle in [0, 4) (arctan2's
    # order, the same bits everywhere; resolution ~2e-10 rad at 1e5 cells); 25 times faster than a lexsort
    order = np.argsort(cid * 8.0 + geo.pseudo_angle(rel[:, 0], rel[:, 1]), kind="stable")
    cid, pid = cid[order], pid[order]
    # a crossing that starts one ridge and ends another, or a merged point, repeats
    dup = np.zeros(cid.size, dtype=bool)
    dup[1:] = (cid[1:] == cid[:-1]) & (pid[1:] == pid[:-1])
    if dup.any():
        cid, pid = cid[~dup], pid[~dup]
    counts = np.bincount(cid, minlength=n)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    vertices = pts[pid]
    if not with_bonds:
        return vertices, offsets, None, None

    # --- bonds: kept ridges that did not collapse in the merge
    ok = ridge_ends[:, 0] != ridge_ends[:, 1]
    bc = np.sort(ridge_cells[ok], axis=1)
    be = ridge_ends[ok]
    o = np.lexsort((bc[:, 1], bc[:, 0]))
    bc, be = bc[o], be[o]
    ends = pts[be]
    return vertices, offsets, bc, ends


def _initial_seeds(rng, n: int, dom: _Domain, scale: np.ndarray) -> np.ndarray:
    """n points uniform in the disc (inside the rim), in stretched coordinates."""
    r = 0.999 * dom.apothem * np.sqrt(rng.random(n))
    c, s = geo.cos_sin_turns(rng.random(n))   # a uniform angle, in turns
    p = np.stack([r * c, r * s], axis=1)
    return p * scale


class _CVTEnergy:
    """CVT energy of the seeds (stretched frame) and its gradient, with the Lloyd move.

    E = sum_i int_{V_i} |p - x_i|^2 dA (stretched coordinates), dE/dx_i =
    2 A_i (x_i - c_i): Lloyd's fixed points (x_i = c_i) are E's critical
    points, so a quasi-Newton descent on E and Lloyd's iteration converge to
    the same kind of tessellation. Seeds that a line search pushes out of
    the disc are pulled back radially (to 0.995 of the rim's apothem) and
    pay a quadratic penalty, so E stays continuous.
    """

    def __init__(self, n, scale, dom, h):
        self.n, self.scale, self.dom, self.h = n, scale, dom, h
        self.a0 = dom.area / n
        self.evaluations = 0
        self.last = None

    def project(self, xs):
        xo = xs / self.scale
        r = np.sqrt(xo[:, 0] * xo[:, 0] + xo[:, 1] * xo[:, 1])
        rmax = 0.995 * self.dom.apothem
        f = np.minimum(1.0, rmax / np.maximum(r, 1e-300))
        return xs * f[:, None]

    def evaluate(self, xs):
        """(energy, gradient (n, 2), centroids (n, 2) stretched, move / h) at seeds xs."""
        checkpoint()   # Ctrl-C stops a long generation between evaluations (rockcd.core.interrupt)
        s = self.project(xs)
        v, o, _, _ = _tessellate(s, self.scale, self.dom, self.h, with_bonds=False)
        a, c, ixx, iyy, _ = geo.ragged_moments(v, o)
        d = c - s / self.scale
        sx2, sy2 = self.scale * self.scale
        e = sx2 * (iyy + a * d[:, 0] * d[:, 0]) + sy2 * (ixx + a * d[:, 1] * d[:, 1])
        cs = c * self.scale
        pen = 10.0 * self.a0
        grad = 2.0 * a[:, None] * (s - cs) + 2.0 * pen * (xs - s)
        out = xs - s
        dm = cs - xs
        energy = float(e.sum() + pen * np.sum(out * out))
        move = float(np.sqrt(np.max(np.sum(dm * dm, axis=1)))) / self.h
        self.evaluations += 1
        self.last = (xs.copy(), move)
        return energy, grad, cs, move

    def fun(self, x):
        energy, grad, _, _ = self.evaluate(x.reshape(-1, 2))
        k = 1.0 / (self.a0 * self.a0)
        return energy * k, grad.ravel() * k


def _cvt(n: int, eta: float, diameter: float, seed: int, rim_segments, lloyd_tol: float, max_lloyd: int, method: str):
    """One CVT sample with exactly n cells (the generator's workhorse).

    ``max_lloyd`` bounds the number of tessellations (Lloyd steps plus
    quasi-Newton evaluations). ``method='lbfgs'``: 5 Lloyd steps, then
    L-BFGS on the CVT energy, then Lloyd again if its line search stalls;
    ``method='lloyd'``: plain Lloyd. Both stop by the same rule.
    """
    dom = _Domain(0.5 * diameter, rim_segments or _auto_rim_segments(diameter, n, eta))
    scale = np.array([math.sqrt(eta), 1.0 / math.sqrt(eta)])
    h = math.sqrt(dom.area / n)
    rng = np.random.default_rng(seed)
    x = _initial_seeds(rng, n, dom, scale)
    prob = _CVTEnergy(n, scale, dom, h)
    n_lloyd = 5 if method == "lbfgs" else max_lloyd

    def lloyd(x, steps, move):
        """Lloyd steps from x until the rule holds or the budget is spent; (x, the last move measured)."""
        for _ in range(steps):
            if prob.evaluations >= max_lloyd:
                break
            _, _, cs, move = prob.evaluate(x)
            if move < lloyd_tol:
                break
            x = cs
        return x, move

    x, move = lloyd(x, n_lloyd, np.inf)
    if method == "lbfgs" and move >= lloyd_tol and prob.evaluations < max_lloyd:
        # L-BFGS from the last Lloyd point; its first direction, -a0/2 times the gradient, is a Lloyd step
        xf, status = lbfgs.minimize(prob.fun, x.ravel(), max_evals=max_lloyd - prob.evaluations,
                                    first_step=0.5 * prob.a0, stop=lambda _: prob.last[1] < lloyd_tol)
        x = prob.project(xf.reshape(-1, 2))
        if status == "stopped":
            move = prob.last[1]
        else:
            _, _, cs, move = prob.evaluate(x)
            if move >= lloyd_tol:  # line search stalled on a kink of E, or no budget left: finish with Lloyd
                x, move = lloyd(cs, max_lloyd, move)
    verts, offs, bonds, ends = _tessellate(x, scale, dom, h)
    convex = geo.ragged_is_convex(verts, offs, tol=1e-9)
    if not convex.all():  # pragma: no cover - would be a bug in the clipping
        bad = np.flatnonzero(~convex)
        raise RuntimeError(f"internal error: generated cells {bad[:5].tolist()} are not convex")
    lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    info = {
        "rim_segments": dom.N,
        "rim_area": dom.area,
        "cvt_method": method,
        "lloyd_iterations": prob.evaluations,
        "lloyd_final_move": move,
        "lloyd_converged": bool(move < lloyd_tol),
    }
    return verts, offs, bonds, ends, lengths, info


def _make_sample(n, eta, diameter, seed, rim_segments, lloyd_tol, max_lloyd, method, extra):
    verts, offs, bonds, ends, lengths, info = _cvt(n, eta, diameter, seed, rim_segments, lloyd_tol, max_lloyd, method)
    params = {
        "source": "generated",
        "eta_target": float(eta),
        "n_cells": int(n),
        "seed": int(seed),
        "diameter": float(diameter),
        "lloyd_tol": float(lloyd_tol),
        "max_lloyd": int(max_lloyd),
        "theta_deg": 0.0,
        "format_version": FORMAT_VERSION,
    }
    params.update(info)
    params.update(extra)
    return Sample(verts, offs, bonds, ends, lengths, diameter, np.zeros(2), params)


def generate_sample(
    eta: float = 1.0,
    n_cells: int | None = None,
    bond_length: float | None = None,
    diameter: float = 1.0,
    seed: int = DEFAULT_SEED,
    n_ref_cells: int = DEFAULT_N_REF_CELLS,
    rim_segments: int | None = None,
    lloyd_tol: float = DEFAULT_LLOYD_TOL,
    max_lloyd: int = DEFAULT_MAX_LLOYD,
    method: str = "lbfgs",
) -> Sample:
    """A CVT disc sample with cells elongated along y by ``eta`` (see the module docstring).

    Cell count:
      * ``n_cells`` given: exactly that many cells (any eta), no bond-length solve.
      * ``bond_length`` given (L_b target [m]): the count is solved so that the
        sample's L_b is within 1 % of it.
      * neither: eta = 1 gives ``n_ref_cells`` cells; eta > 1 solves the count so
        that L_b matches the eta = 1 sample of ``n_ref_cells`` cells (same seed,
        diameter), within 1 %.

    The CVT stops when the largest Lloyd move (stretched frame) is below
    ``lloyd_tol * h``, h = sqrt(rim area / n_cells), or after ``max_lloyd``
    evaluations; ``method`` is 'lbfgs' (Lloyd accelerated by L-BFGS on the CVT
    energy, default) or 'lloyd' (plain Lloyd). ``rim_segments`` defaults to rim edges about half the cells'
    smallest dimension (>= 64 segments, rim area within 0.2 % of the disc).

    Raises ValueError for eta, n_cells, seed or lloyd_tol outside the bounds of the
    config schema (sample.eta in [1, 10], sample.n_cells in [10, 100000], ...),
    a non-positive or non-finite diameter, both n_cells and bond_length, or
    a bond length no admissible cell count can reach within 1 %.
    """
    eta = check_eta(eta)
    diameter = check_diameter(diameter)
    seed = check_seed(seed)
    lloyd_tol = check_lloyd_tol(lloyd_tol)
    if isinstance(max_lloyd, bool) or not isinstance(max_lloyd, (int, np.integer)) or max_lloyd < 0:
        raise ValueError(f"max_lloyd must be a non-negative integer, got {max_lloyd!r}")
    if rim_segments is not None:
        if isinstance(rim_segments, bool) or not isinstance(rim_segments, (int, np.integer)) or rim_segments < 40:
            raise ValueError(
                f"rim_segments must be an integer >= 40 (keeps the rim area within 0.5 %), got {rim_segments!r}"
            )
        rim_segments = int(rim_segments)
    if n_cells is not None and bond_length is not None:
        raise ValueError("give n_cells or bond_length, not both")
    if method not in ("lbfgs", "lloyd"):
        raise ValueError(f"method must be 'lbfgs' or 'lloyd', got {method!r}")
    args = (diameter, seed, rim_segments, float(lloyd_tol), int(max_lloyd), method)

    if n_cells is not None:
        n = check_count(n_cells, "n_cells")
        return _make_sample(n, eta, *args, {"n_cells_rule": "explicit"})

    if bond_length is None:
        n_ref = check_count(n_ref_cells, "n_ref_cells")
        if eta == 1.0:
            return _make_sample(n_ref, eta, *args, {"n_cells_rule": "reference", "n_ref_cells": n_ref})
        target, n_ref_built = _reference(n_ref, args)
        ref = n_ref_built
        extra = {"n_cells_rule": "bond_length_of_reference", "n_ref_cells": n_ref}
    else:
        try:
            target = float(bond_length)
        except (TypeError, ValueError):
            raise ValueError(f"bond_length must be a positive number [m], got {bond_length!r}") from None
        if not (math.isfinite(target) and target > 0):
            raise ValueError(f"bond_length must be a positive finite number [m], got {bond_length!r}")
        ref = None
        extra = {"n_cells_rule": "bond_length"}
    extra["bond_length_target"] = target
    return _solve_count(target, eta, args, extra, ref)


@lru_cache(maxsize=32)
def _reference(n_ref, args):
    """(L_b, n_cells) of the eta = 1 reference sample (cached: every eta of a study shares it)."""
    s = _make_sample(n_ref, 1.0, *args, {})
    return s.bond_total_length, s.n_cells


def _ETA_COUNT_FACTOR(eta):
    """First guess of n(eta) / n(1) at equal L_b: a hexagon stretched by eta has its
    interface length per unit area multiplied by about (1 + eta) / (2 sqrt(eta))."""
    return (2.0 * math.sqrt(eta) / (1.0 + eta)) ** 2


def _solve_count(target, eta, args, extra, ref):
    """Cell count with L_b within 1 % of target: n <- n (L*/L(n))^2, then bracket on integers."""
    diameter = args[0]
    # first guess: L_b ~ c sqrt(n); c from the reference or from a hexagonal tiling
    if ref is not None:  # the reference's count scaled by the L_b ~ sqrt(n) law at this eta
        n = ref * _ETA_COUNT_FACTOR(eta)
    else:
        # hexagons of area A/n: interior edge length per cell 3 * side, side = sqrt(2A/(3 sqrt3 n))
        area = math.pi * diameter**2 / 4
        c_hex = 3.0 * math.sqrt(2.0 * area / (3.0 * math.sqrt(3.0)))
        n = (target / c_hex) ** 2 * _ETA_COUNT_FACTOR(eta)
    if not (0.5 * N_CELLS_MIN <= n <= 1.5 * N_CELLS_MAX):
        raise ValueError(
            f"bond_length: L_b = {target:.6g} m at eta={eta:g}, diameter={diameter:g} m needs about "
            f"{n:.3g} cells, outside the allowed [{N_CELLS_MIN}, {N_CELLS_MAX}]"
        )
    lo_ok = hi_ok = None
    tried: dict[int, Sample] = {}

    def trial(k):
        if k not in tried:
            tried[k] = _make_sample(k, eta, *args, extra)
        return tried[k]

    def err(s):
        return s.bond_total_length / target - 1.0

    n = int(round(n))
    for _ in range(12):
        n = min(max(n, N_CELLS_MIN), N_CELLS_MAX)
        s = trial(n)
        e = err(s)
        if abs(e) <= _BOND_REL_TOL:
            s.params["bond_length_error"] = e
            s.params["bond_length_trials"] = len(tried)
            return s
        if e < 0:
            lo_ok = n if lo_ok is None else max(lo_ok, n)
            if n == N_CELLS_MAX:
                break
        else:
            hi_ok = n if hi_ok is None else min(hi_ok, n)
            if n == N_CELLS_MIN:
                break
        new = int(round(n / (1.0 + e) ** 2))
        if lo_ok is not None and hi_ok is not None:
            if hi_ok - lo_ok <= 1:
                break
            new = min(max(new, lo_ok + 1), hi_ok - 1)
        if new == n:
            new = n + (1 if e < 0 else -1)
        n = new
    best = min(tried.values(), key=lambda s: abs(err(s)))
    raise ValueError(
        f"bond_length: no cell count in [{N_CELLS_MIN}, {N_CELLS_MAX}] gives L_b within 1 % of "
        f"{target:.6g} m at eta={eta:g}, diameter={diameter:g} m (closest: {best.n_cells} cells, "
        f"L_b = {best.bond_total_length:.6g} m)"
    )




def figure1_samples(etas=(1, 2, 3, 4, 5, 6), n_ref_cells: int = DEFAULT_N_REF_CELLS, seed: int = DEFAULT_SEED,
                    diameter: float = 1.0):
    """The study's samples: eta = 1..6 with constant total bond length (reference: eta = 1, n_ref_cells)."""
    return [generate_sample(float(e), n_ref_cells=n_ref_cells, seed=seed, diameter=diameter) for e in etas]
