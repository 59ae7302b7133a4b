"""Rock samples: convex-cell tessellations of a disc (MODEL.md section 1).

Generated samples
-----------------
A disc of diameter ``d`` (a regular ``rim_segments``-gon inscribed in the
circle, with vertices at the top and bottom) is cut into a centroidal
Voronoi tessellation (CVT). Cells are elongated along the vertical axis ``y``
with aspect ratio ``eta`` by the affine-stretch trick:

    stretched = (sqrt(eta) x, y / sqrt(eta))     (area preserving)

maps the disc onto an ellipse, wide along x. An isotropic CVT is built there
(seeds: Voronoi regions clipped to the stretched rim polygon; a few Lloyd
steps -- each seed moved to its region's centroid -- then L-BFGS on the CVT
energy, whose stationary points are exactly Lloyd's fixed points, and Lloyd
again if its line search stalls; ``method='lloyd'`` runs plain Lloyd), and
the cells are mapped back. The map is affine, so convexity and the exact
sharing of edges survive; a round cell in the ellipse becomes a cell of
aspect ratio ``eta`` elongated along y in the disc. Clipping and centroids
are computed in disc coordinates (centroids are affine covariant); only the
Delaunay/Voronoi step needs stretched coordinates.

Stopping rule: stop at the first evaluation whose largest Lloyd move
``max_i |c_i - x_i|``, measured in the stretched (isotropic) frame, is below
``lloyd_tol * h`` with ``h = sqrt(A_rim / n_cells)`` the mean cell size, or
after ``max_lloyd`` evaluations (``params['lloyd_converged']`` says which).

Exact tiling: every interior edge is a Voronoi ridge clipped once to the rim
(Cyrus-Beck against the rim half-planes), and both cells take its end points
from one shared point table, so neighbours share edges with bit-identical
end points. Rim vertices go to the cell of their nearest seed. A ridge/rim
crossing closer than ``1e-3 h`` to a rim vertex (or to another crossing) is
merged into it, so no cell gets a vanishing rim edge.

Constant total bond length: for ``eta > 1`` the cell count is solved for so
that the total interface length ``L_b`` matches the ``eta = 1`` sample of
``n_ref_cells`` cells (same seed, same diameter) or an explicit
``bond_length``, within 1 %. ``L_b`` grows like ``sqrt(n)``, so each trial
updates ``n <- n (L_target / L_b(n))^2``; every trial is a full CVT.

User samples
------------
:func:`sample_from_cells` and :func:`load_json` turn any tessellation of
convex polygons into a :class:`Sample` (shared edges found within a
tolerance, T-junctions allowed).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay, cKDTree

from . import geometry as geo
from .h5util import json_safe, open_h5

__all__ = [
    "Sample",
    "SampleFileError",
    "generate_sample",
    "sample_from_cells",
    "load_json",
    "save_json",
    "save_sample",
    "load_sample",
    "load_any",
    "plot_sample",
    "plot_samples_grid",
    "FORMAT_VERSION",
]

FORMAT_VERSION = 1
ETA_MIN, ETA_MAX = 1.0, 10.0
N_CELLS_MIN, N_CELLS_MAX = 10, 200_000
DEFAULT_MAX_LLOYD = 3000
_MERGE_REL = 1e-3  # merge rim points closer than this fraction of the cell size
_BOND_REL_TOL = 0.01  # the bond-length solve's tolerance (relative)


class SampleFileError(ValueError):
    """A sample file (HDF5 or JSON) is missing, truncated, corrupt or malformed."""


def _readonly(a, dtype):
    a = np.ascontiguousarray(a, dtype=dtype).copy()
    a.flags.writeable = False
    return a


# ==========================================================================
# the sample


@dataclass(frozen=True, eq=False)
class Sample:
    """A disc tessellated into convex cells, with its bonds.

    Attributes (all arrays read-only):
        vertices: (nv, 2) float64 [m], the cells' vertices, cell after cell.
        offsets: (n_cells + 1,) int32; cell k is vertices[offsets[k]:offsets[k+1]],
            counter-clockwise and convex, in world coordinates.
        bonds: (nb, 2) int32, the two cells (i < j) sharing an edge.
        bond_ends: (nb, 2, 2) float64 [m], the shared edge's two end points
            (the bond's two contact points).
        bond_length: (nb,) float64 [m].
        diameter: float [m]; center: (2,) float64 [m].
        params: generation parameters (eta_target, n_cells, seed, ...).
    """

    vertices: np.ndarray
    offsets: np.ndarray
    bonds: np.ndarray
    bond_ends: np.ndarray
    bond_length: np.ndarray
    diameter: float
    center: np.ndarray
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "vertices", _readonly(self.vertices, np.float64).reshape(-1, 2))
        set_(self, "offsets", _readonly(self.offsets, np.int32))
        set_(self, "bonds", _readonly(self.bonds, np.int32).reshape(-1, 2))
        set_(self, "bond_ends", _readonly(self.bond_ends, np.float64).reshape(-1, 2, 2))
        set_(self, "bond_length", _readonly(self.bond_length, np.float64).reshape(-1))
        set_(self, "center", _readonly(self.center, np.float64).reshape(2))
        set_(self, "diameter", float(self.diameter))
        set_(self, "params", dict(self.params))
        if self.offsets[0] != 0 or self.offsets[-1] != self.vertices.shape[0]:
            raise ValueError("offsets must start at 0 and end at len(vertices)")
        if np.any(np.diff(self.offsets) < 3):
            raise ValueError("every cell needs at least 3 vertices")
        nb = self.bonds.shape[0]
        if self.bond_ends.shape[0] != nb or self.bond_length.shape[0] != nb:
            raise ValueError("bonds, bond_ends and bond_length must have the same length")

    # --- sizes and cells
    @property
    def n_cells(self) -> int:
        return int(self.offsets.size - 1)

    @property
    def n_bonds(self) -> int:
        return int(self.bonds.shape[0])

    def cell(self, k: int) -> np.ndarray:
        """Vertices (k_i, 2) of cell k (read-only view)."""
        if not -self.n_cells <= k < self.n_cells:
            raise IndexError(f"cell index {k} out of range for {self.n_cells} cells")
        k %= self.n_cells
        return self.vertices[self.offsets[k] : self.offsets[k + 1]]

    def cells(self) -> list:
        return [self.cell(k) for k in range(self.n_cells)]

    # --- measured geometry
    @cached_property
    def _moments(self):
        a, c, ixx, iyy, ixy = geo.ragged_moments(self.vertices, self.offsets)
        for arr in (a, c, ixx, iyy, ixy):
            arr.flags.writeable = False
        return a, c, ixx, iyy, ixy

    @property
    def areas(self) -> np.ndarray:
        """(n_cells,) cell areas [m^2]."""
        return self._moments[0]

    @property
    def centroids(self) -> np.ndarray:
        """(n_cells, 2) cell centroids [m]."""
        return self._moments[1]

    @property
    def second_moments(self):
        """(Ixx, Iyy, Ixy) per cell about its centroid [m^4]."""
        return self._moments[2:]

    @cached_property
    def eta_cells(self) -> np.ndarray:
        """(n_cells,) measured aspect ratio sqrt(lambda_max/lambda_min) of each cell."""
        r = geo.aspect_from_moments(*self.second_moments)
        r.flags.writeable = False
        return r

    @cached_property
    def orientation_cells(self) -> np.ndarray:
        """(n_cells,) angle [deg] of each cell's major axis from the vertical y axis, in (-90, 90]."""
        ixx, iyy, ixy = self.second_moments
        # tensor [[Iyy, Ixy], [Ixy, Ixx]] (x, y): major axis angle from x
        phi = 0.5 * np.arctan2(2 * ixy, iyy - ixx)
        th = np.degrees(phi) - 90.0
        th = np.where(th <= -90.0, th + 180.0, th)
        th.flags.writeable = False
        return th

    @property
    def eta_mean(self) -> float:
        return float(np.mean(self.eta_cells))

    @cached_property
    def eta_fabric(self) -> float:
        """Layering anisotropy of the whole sample: sqrt(lambda_max/lambda_min) of the
        mean over cells of the normalised second-moment tensors I_k / tr(I_k).

        Cell-shape noise in random directions averages out here, while it
        biases ``eta_mean`` upwards (a CVT cell is an irregular hexagon: its own
        axis ratio is about 1.08 even at eta = 1).
        """
        ixx, iyy, ixy = self.second_moments
        tr = ixx + iyy
        return float(geo.aspect_from_moments(np.mean(ixx / tr), np.mean(iyy / tr), np.mean(ixy / tr)))

    @property
    def bond_total_length(self) -> float:
        """L_b, total length of the cell-cell interfaces [m]."""
        return float(np.sum(self.bond_length))

    @property
    def Z0(self) -> float:
        """Coordination number 2 N_bonds / N_cells (all bonds intact)."""
        return 2.0 * self.n_bonds / self.n_cells

    @cached_property
    def neighbour_counts(self) -> np.ndarray:
        """(n_cells,) number of bonded neighbours of each cell."""
        c = np.bincount(self.bonds.ravel(), minlength=self.n_cells)
        c.flags.writeable = False
        return c

    @cached_property
    def boundary_cells(self) -> np.ndarray:
        """(n_cells,) bool: cells with at least one edge on the outer boundary."""
        nv = self.vertices.shape[0]
        nxt = np.arange(nv) + 1
        nxt[self.offsets[1:] - 1] = self.offsets[:-1]
        perim = np.add.reduceat(np.linalg.norm(self.vertices[nxt] - self.vertices, axis=1), self.offsets[:-1])
        shared = np.zeros(self.n_cells)
        np.add.at(shared, self.bonds[:, 0], self.bond_length)
        np.add.at(shared, self.bonds[:, 1], self.bond_length)
        b = (perim - shared) > 1e-9 * perim
        b.flags.writeable = False
        return b

    @property
    def area_total(self) -> float:
        return float(np.sum(self.areas))

    def mass_properties(self, density: float = 2700.0):
        """(mass (n,), centroid (n, 2), inertia about centroid (n,)) per unit thickness."""
        ixx, iyy, _ = self.second_moments
        return density * self.areas, self.centroids, density * (ixx + iyy)

    # --- transforms
    def rotated(self, theta_deg: float) -> "Sample":
        """A new sample rotated counter-clockwise by ``theta_deg`` about its center.

        The unrotated generated sample has its layering (cell elongation) along
        the vertical y axis, theta = 0; after ``rotated(theta)`` the layering
        direction is (-sin theta, cos theta), at angle theta from the vertical
        loading axis. ``params['theta_deg']`` accumulates the rotation.
        """
        theta_deg = float(theta_deg)
        if not math.isfinite(theta_deg):
            raise ValueError(f"theta_deg must be a finite angle in degrees, got {theta_deg!r}")
        ang = math.radians(theta_deg)
        params = dict(self.params)
        params["theta_deg"] = float(params.get("theta_deg", 0.0)) + theta_deg
        ends = geo.rotate(self.bond_ends.reshape(-1, 2), ang, self.center).reshape(-1, 2, 2)
        return Sample(
            vertices=geo.rotate(self.vertices, ang, self.center),
            offsets=self.offsets,
            bonds=self.bonds,
            bond_ends=ends,
            bond_length=self.bond_length,
            diameter=self.diameter,
            center=self.center,
            params=params,
        )

    def stats(self) -> dict:
        """The measured statistics (plain Python types, JSON-ready)."""
        eta = self.eta_cells
        nc = self.neighbour_counts
        inner = ~self.boundary_cells
        r_area = float(np.pi * self.diameter**2 / 4.0)
        d = {
            "n_cells": self.n_cells,
            "n_bonds": self.n_bonds,
            "eta_target": self.params.get("eta_target"),
            "eta_mean": float(np.mean(eta)),
            "eta_std": float(np.std(eta)),
            "eta_median": float(np.median(eta)),
            "eta_mean_interior": float(np.mean(eta[inner])) if inner.any() else float("nan"),
            "eta_fabric": self.eta_fabric,
            "L_b": self.bond_total_length,
            "Z0": self.Z0,
            "Z0_interior": float(np.mean(nc[inner])) if inner.any() else float("nan"),
            "n_boundary_cells": int(np.sum(~inner)),
            "bond_length_min": float(self.bond_length.min()) if self.n_bonds else 0.0,
            "area_total": self.area_total,
            "area_ratio_disc": self.area_total / r_area,
            "diameter": self.diameter,
            "seed": self.params.get("seed"),
            "theta_deg": float(self.params.get("theta_deg", 0.0)),
        }
        return d


# ==========================================================================
# argument checks


def _check_eta(eta) -> float:
    try:
        e = float(eta)
    except (TypeError, ValueError):
        raise ValueError(f"eta must be a number in [{ETA_MIN:g}, {ETA_MAX:g}], got {eta!r}") from None
    if not (ETA_MIN <= e <= ETA_MAX):
        raise ValueError(f"eta must be in [{ETA_MIN:g}, {ETA_MAX:g}], got {eta!r}")
    return e


def _check_diameter(diameter) -> float:
    try:
        d = float(diameter)
    except (TypeError, ValueError):
        raise ValueError(f"diameter must be a positive finite number [m], got {diameter!r}") from None
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"diameter must be a positive finite number [m], got {diameter!r}")
    return d


def _check_count(n, name: str) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) and not (
        isinstance(n, float) and n.is_integer()
    ):
        raise ValueError(f"{name} must be an integer in [{N_CELLS_MIN}, {N_CELLS_MAX}], got {n!r}")
    n = int(n)
    if not N_CELLS_MIN <= n <= N_CELLS_MAX:
        raise ValueError(f"{name} must be in [{N_CELLS_MIN}, {N_CELLS_MAX}], got {n}")
    return n


# ==========================================================================
# the CVT


def _auto_rim_segments(diameter: float, n_cells: int, eta: float) -> int:
    """Rim edges about half the cells' smallest dimension h / sqrt(eta); >= 64, multiple of 4."""
    h = math.sqrt(math.pi * diameter**2 / 4.0 / n_cells)
    n = math.ceil(math.pi * diameter / (0.5 * h / math.sqrt(eta)))
    return max(64, 4 * math.ceil(n / 4))


class _Domain:
    """The rim: a regular N-gon inscribed in the circle, vertex at the top, centred at 0."""

    def __init__(self, radius: float, n_seg: int):
        self.R = radius
        self.N = n_seg
        self.dphi = 2 * math.pi / n_seg
        self.phi0 = math.pi / 2
        k = np.arange(n_seg)
        ang = self.phi0 + k * self.dphi
        self.rim = radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        mid = ang + 0.5 * self.dphi
        self.normals = np.stack([np.cos(mid), np.sin(mid)], axis=1)
        self.apothem = radius * math.cos(0.5 * self.dphi)
        self.area = 0.5 * n_seg * radius**2 * math.sin(self.dphi)

    def inside(self, p: np.ndarray) -> np.ndarray:
        """Strictly-or-on inside flag for points (m, 2)."""
        phi = np.arctan2(p[:, 1], p[:, 0]) - self.phi0
        k = np.floor(phi / self.dphi).astype(np.int64) % self.N
        return np.einsum("ij,ij->i", p, self.normals[k]) <= self.apothem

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
    # one float sort key: cell index, then angle in [0, 2 pi] (resolution ~1e-10 rad at 2e5 cells)
    order = np.argsort(cid * 8.0 + (np.arctan2(rel[:, 1], rel[:, 0]) + np.pi), kind="stable")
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
    phi = 2 * np.pi * rng.random(n)
    p = np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)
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
        r = np.hypot(xo[:, 0], xo[:, 1])
        rmax = 0.995 * self.dom.apothem
        f = np.minimum(1.0, rmax / np.maximum(r, 1e-300))
        return xs * f[:, None]

    def evaluate(self, xs):
        """(energy, gradient (n, 2), centroids (n, 2) stretched, move / h) at seeds xs."""
        s = self.project(xs)
        v, o, _, _ = _tessellate(s, self.scale, self.dom, self.h, with_bonds=False)
        a, c, ixx, iyy, _ = geo.ragged_moments(v, o)
        d = c - s / self.scale
        sx2, sy2 = self.scale**2
        e = sx2 * (iyy + a * d[:, 0] ** 2) + sy2 * (ixx + a * d[:, 1] ** 2)
        cs = c * self.scale
        pen = 10.0 * self.a0
        grad = 2.0 * a[:, None] * (s - cs) + 2.0 * pen * (xs - s)
        energy = float(e.sum() + pen * np.sum((xs - s) ** 2))
        move = float(np.sqrt(np.max(np.sum((cs - xs) ** 2, axis=1)))) / self.h
        self.evaluations += 1
        self.last = (xs.copy(), move)
        return energy, grad, cs, move

    def fun(self, x):
        energy, grad, _, _ = self.evaluate(x.reshape(-1, 2))
        k = 1.0 / self.a0**2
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
    move = np.inf
    n_lloyd = 5 if method == "lbfgs" else max_lloyd

    def lloyd(x, steps):
        move = np.inf
        for _ in range(steps):
            if prob.evaluations >= max_lloyd:
                break
            _, _, cs, move = prob.evaluate(x)
            if move < lloyd_tol:
                break
            x = cs
        return x, move

    x, move = lloyd(x, n_lloyd)
    if method == "lbfgs":

        def stop(intermediate_result):
            xs, mv = prob.last
            if mv < lloyd_tol and np.array_equal(xs.ravel(), intermediate_result.x):
                raise StopIteration

        if move >= lloyd_tol and prob.evaluations < max_lloyd:
            budget = max_lloyd - prob.evaluations
            res = minimize(
                prob.fun,
                x.ravel(),
                jac=True,
                method="L-BFGS-B",
                callback=stop,
                options={"maxiter": budget, "maxfun": budget, "gtol": 0.0, "ftol": 0.0, "maxcor": 10},
            )
            x = prob.project(res.x.reshape(-1, 2))
            _, _, _, move = prob.evaluate(x)
            if move >= lloyd_tol:  # line search stalled on a kink of E: finish with Lloyd
                x, move = lloyd(x, max_lloyd)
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
    seed: int = 0,
    n_ref_cells: int = 400,
    rim_segments: int | None = None,
    lloyd_tol: float = 1e-4,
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

    Raises ValueError for eta outside [1, 10], n_cells outside [10, 200000],
    a non-positive or non-finite diameter, both n_cells and bond_length, or
    a bond length no admissible cell count can reach within 1 %.
    """
    eta = _check_eta(eta)
    diameter = _check_diameter(diameter)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    if not (isinstance(lloyd_tol, (int, float)) and math.isfinite(lloyd_tol) and 0 < lloyd_tol < 1):
        raise ValueError(f"lloyd_tol must be in (0, 1), got {lloyd_tol!r}")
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
        n = _check_count(n_cells, "n_cells")
        return _make_sample(n, eta, *args, {"n_cells_rule": "explicit"})

    if bond_length is None:
        n_ref = _check_count(n_ref_cells, "n_ref_cells")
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


# ==========================================================================
# samples a user brings


def _clean_polygon(k: int, c, tol: float) -> np.ndarray:
    """Cell k as a CCW convex (m, 2) array without repeated vertices, or ValueError naming k."""
    try:
        a = np.asarray(c, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"cell {k}: vertices must be a list of [x, y] number pairs") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"cell {k}: expected a list of [x, y] pairs, got an array of shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"cell {k}: vertices must be finite numbers (found NaN or inf)")
    # drop repeated vertices (also a closing copy of the first vertex)
    nxt = np.roll(a, -1, axis=0)
    a = a[np.linalg.norm(nxt - a, axis=1) > tol]
    if a.shape[0] < 3:
        raise ValueError(f"cell {k}: needs at least 3 distinct vertices")
    area = geo.polygon_area(a)
    size = float(np.max(np.ptp(a, axis=0)))
    if abs(area) <= tol * size:
        raise ValueError(f"cell {k}: has zero area")
    if area < 0:
        a = a[::-1].copy()
    if not geo.is_convex_ccw(a, tol=1e-9):
        raise ValueError(f"cell {k} is not convex")
    return a


def _pad(vertices, offsets):
    """Padded (n, K, 2) edge start and end points and the (n, K) valid-edge mask.

    Edge k of cell i runs from P[i, k] to Q[i, k]; padding repeats the last
    vertex (zero-length, invalid edges).
    """
    counts = np.diff(offsets)
    kmax = int(counts.max())
    k = np.arange(kmax)[None, :]
    j = np.minimum(k, counts[:, None] - 1)
    jn = np.where(k + 1 < counts[:, None], k + 1, 0)
    P = vertices[offsets[:-1, None] + j]
    Q = vertices[offsets[:-1, None] + jn]
    Q = np.where((k < counts[:, None])[..., None], Q, P)
    valid = k < counts[:, None]
    return P, Q, valid


def _candidate_pairs(P, valid, tol):
    """Cell pairs (i < j) whose bounding boxes overlap (inflated by tol)."""
    lo = np.where(valid[..., None], P, np.inf).min(axis=1)
    hi = np.where(valid[..., None], P, -np.inf).max(axis=1)
    cen = 0.5 * (lo + hi)
    rad = 0.5 * np.linalg.norm(hi - lo, axis=1)
    pairs = cKDTree(cen).query_pairs(2.0 * rad.max() + 2 * tol, output_type="ndarray").reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    i, j = pairs[:, 0], pairs[:, 1]
    ok = np.all((lo[i] <= hi[j] + tol) & (lo[j] <= hi[i] + tol), axis=1)
    pairs = pairs[ok]
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _check_overlaps(P, Q, valid, pairs, tol, chunk=20000):
    """Raise ValueError naming the first pair of cells whose interiors overlap by more than tol."""
    E = Q - P
    L = np.linalg.norm(E, axis=2)
    Lsafe = np.where(L > 0, L, 1.0)
    N = np.stack([E[..., 1], -E[..., 0]], axis=2) / Lsafe[..., None]  # outward normals (CCW)
    axis_ok = valid & (L > 0)
    for s in range(0, pairs.shape[0], chunk):
        i, j = pairs[s : s + chunk, 0], pairs[s : s + chunk, 1]
        ax = np.concatenate([N[i], N[j]], axis=1)  # (m, 2K, 2)
        aok = np.concatenate([axis_ok[i], axis_ok[j]], axis=1)
        pi = np.einsum("mkd,mad->mka", P[i], ax)
        pj = np.einsum("mkd,mad->mka", P[j], ax)
        depth = np.minimum(pi.max(1), pj.max(1)) - np.maximum(pi.min(1), pj.min(1))
        overlap = np.all(np.where(aok, depth > tol, True), axis=1)
        if overlap.any():
            f = int(np.flatnonzero(overlap)[0])
            raise ValueError(f"cells {int(i[f])} and {int(j[f])} overlap")


def _shared_edges(P, Q, valid, pairs, tol, chunk=20000):
    """Bonds from the overlaps of antiparallel collinear edges (T-junctions allowed).

    Returns (bonds (nb, 2), ends (nb, 2, 2)); one bond per cell pair (the shared
    boundary of two convex cells is one segment), end points taken from the
    cells' own vertices.
    """
    A, B = P, Q
    E = B - A
    L = np.linalg.norm(E, axis=2)
    U = E / np.where(L > 0, L, 1.0)[..., None]
    eok = valid & (L > tol)
    out_pair, out_lo, out_hi = [], [], []
    for s in range(0, pairs.shape[0], chunk):
        i, j = pairs[s : s + chunk, 0], pairs[s : s + chunk, 1]
        a, u, le = A[i][:, :, None, :], U[i][:, :, None, :], L[i][:, :, None]
        c, d = A[j][:, None, :, :], B[j][:, None, :, :]
        rc, rd = c - a, d - a
        dist_c = np.abs(u[..., 0] * rc[..., 1] - u[..., 1] * rc[..., 0])
        dist_d = np.abs(u[..., 0] * rd[..., 1] - u[..., 1] * rd[..., 0])
        sc = np.sum(u * rc, axis=-1)
        sd = np.sum(u * rd, axis=-1)
        smin, smax = np.minimum(sc, sd), np.maximum(sc, sd)
        lo = np.maximum(0.0, smin)
        hi = np.minimum(le, smax)
        hit = (
            eok[i][:, :, None]
            & eok[j][:, None, :]
            & (dist_c <= tol)
            & (dist_d <= tol)
            & (sd < sc)  # antiparallel
            & (hi - lo > tol)
        )
        m, ke, kf = np.nonzero(hit)
        if m.size == 0:
            continue
        # each end is a vertex: of edge e if e's end is the inner one, else of edge f
        am, bm = A[i[m], ke], B[i[m], ke]
        cm, dm = A[j[m], kf], B[j[m], kf]
        scm, sdm = sc[m, ke, kf], sd[m, ke, kf]
        lo_pt = np.where((sdm <= 0.0)[:, None], am, dm)  # sd < sc: f runs from high s (c) to low s (d)
        hi_pt = np.where((scm >= L[i[m], ke])[:, None], bm, cm)
        out_pair.append(s + m)
        out_lo.append(lo_pt)
        out_hi.append(hi_pt)
    if not out_pair:
        return np.zeros((0, 2), np.int32), np.zeros((0, 2, 2))
    pid = np.concatenate(out_pair)
    lo_pt = np.concatenate(out_lo)
    hi_pt = np.concatenate(out_hi)
    # one segment per cell pair: extremes along the first piece's direction
    uniq, first, inv = np.unique(pid, return_index=True, return_inverse=True)
    ends = np.stack([lo_pt[first], hi_pt[first]], axis=1)
    if uniq.size != pid.size:
        for g in np.flatnonzero(np.bincount(inv) > 1):
            sel = np.flatnonzero(inv == g)
            p = np.vstack([lo_pt[sel], hi_pt[sel]])
            u = ends[g, 1] - ends[g, 0]
            t = (p - ends[g, 0]) @ u
            ends[g] = [p[np.argmin(t)], p[np.argmax(t)]]
    return pairs[uniq].astype(np.int32), ends


def sample_from_cells(cells, diameter: float | None = None, tol: float | None = None, source: str = "cells") -> Sample:
    """A :class:`Sample` from a list of convex polygons [(k, 2) arrays, metres, either orientation].

    Cells are made CCW; a non-convex cell (ValueError naming its index) or two
    overlapping cells (ValueError naming both) are rejected. Bonds are the
    shared parts of antiparallel collinear edges within ``tol`` (default
    1e-6 x the sample size), so neighbours whose edges are split differently
    (T-junctions) are bonded along their common segment. ``diameter``
    defaults to the sample's vertical extent; the center is the middle of its
    bounding box.
    """
    if isinstance(cells, np.ndarray) and cells.ndim == 3:
        cells = list(cells)
    if not isinstance(cells, (list, tuple)) or len(cells) == 0:
        raise ValueError("cells must be a non-empty list of polygons")
    raw = []
    for k, c in enumerate(cells):
        try:
            a = np.asarray(c, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"cell {k}: vertices must be a list of [x, y] number pairs") from None
        if a.ndim != 2 or a.shape[1] != 2 or not np.all(np.isfinite(a)):
            raw.append(None)
        else:
            raw.append(a)
    good = [a for a in raw if a is not None and a.size]
    allv = np.vstack(good) if good else np.zeros((1, 2))
    size = float(np.max(np.ptp(allv, axis=0))) if good else 0.0
    if tol is None:
        tol = 1e-6 * size if size > 0 else 1e-9
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive length [m], got {tol!r}")
    polys = [_clean_polygon(k, c, tol) for k, c in enumerate(cells)]
    counts = np.array([p.shape[0] for p in polys])
    offsets = np.concatenate([[0], np.cumsum(counts)])
    vertices = np.vstack(polys)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    if diameter is None:
        diameter = float(hi[1] - lo[1])
    diameter = _check_diameter(diameter)
    bonds = np.zeros((0, 2), np.int32)
    ends = np.zeros((0, 2, 2))
    if len(polys) > 1:
        P, Q, valid = _pad(vertices, offsets)
        pairs = _candidate_pairs(P, valid, tol)
        _check_overlaps(P, Q, valid, pairs, tol)
        bonds, ends = _shared_edges(P, Q, valid, pairs, tol)
    lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    params = {
        "source": str(source),
        "n_cells": len(polys),
        "diameter": diameter,
        "tol": tol,
        "theta_deg": 0.0,
        "format_version": FORMAT_VERSION,
    }
    return Sample(vertices, offsets, bonds, ends, lengths, diameter, 0.5 * (lo + hi), params)


def load_json(path) -> Sample:
    """A sample from ``{"cells": [[[x, y], ...], ...], "diameter": optional}`` (metres)."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise SampleFileError(f"{p}: no such file") from None
    except OSError as e:
        raise SampleFileError(f"{p}: cannot read: {e}") from None
    try:
        data = json.loads(text, parse_constant=lambda c: float("nan"))
    except json.JSONDecodeError as e:
        raise SampleFileError(f"{p}: not valid JSON ({e})") from None
    if not isinstance(data, dict):
        raise SampleFileError(f'{p}: expected a JSON object {{"cells": [...]}}, got {type(data).__name__}')
    if "cells" not in data:
        raise SampleFileError(f'{p}: missing key "cells" (a list of polygons, each a list of [x, y])')
    cells = data["cells"]
    if not isinstance(cells, list) or not cells:
        raise SampleFileError(f'{p}: "cells" must be a non-empty list of polygons')
    for k, c in enumerate(cells):
        if not isinstance(c, list) or len(c) < 3:
            raise SampleFileError(f"{p}: cell {k} must be a list of at least 3 [x, y] pairs")
        for q in c:
            if not (isinstance(q, list) and len(q) == 2):
                raise SampleFileError(f"{p}: cell {k}: every vertex must be a pair [x, y], got {q!r}")
            for v in q:
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    raise SampleFileError(f"{p}: cell {k}: coordinates must be numbers, got {v!r}")
                if not math.isfinite(v):
                    raise SampleFileError(f"{p}: cell {k}: coordinates must be finite, got {v!r}")
    diameter = data.get("diameter")
    if diameter is not None and (isinstance(diameter, bool) or not isinstance(diameter, (int, float))):
        raise SampleFileError(f'{p}: "diameter" must be a number [m], got {diameter!r}')
    try:
        return sample_from_cells(cells, diameter=diameter, source=p.name)
    except ValueError as e:
        raise SampleFileError(f"{p}: {e}") from None


def save_json(sample: Sample, path) -> None:
    """Write the cells as ``{"cells": [...], "diameter": d}`` (atomic)."""
    data = {"cells": [c.tolist() for c in sample.cells()], "diameter": sample.diameter}

    from rockcd.core.atomic import write_bytes_atomic

    path = Path(path)
    d = path.parent if str(path.parent) else Path(".")
    if not d.is_dir():
        raise SampleFileError(f"{path}: directory {d} does not exist")
    write_bytes_atomic(path, json.dumps(data).encode(), "sample file")


# ==========================================================================
# HDF5

_DATASETS = {
    # name: (dtype, units, description)
    "cells/vertices": ("float64", "m", "cell vertices, cell after cell, CCW"),
    "cells/offsets": ("int32", "-", "cell k = vertices[offsets[k]:offsets[k+1]]"),
    "cells/area": ("float64", "m^2", "cell areas"),
    "cells/centroid": ("float64", "m", "cell centroids"),
    "cells/eta": ("float64", "-", "per-cell aspect ratio sqrt(lmax/lmin) of the second moment"),
    "bonds/cells": ("int32", "-", "the two bonded cells, i < j"),
    "bonds/ends": ("float64", "m", "end points of the shared edge (the two contact points)"),
    "bonds/length": ("float64", "m", "shared edge length"),
}


def _write_group(sample: Sample, g) -> None:
    st = sample.stats()
    data = {
        "cells/vertices": sample.vertices,
        "cells/offsets": sample.offsets,
        "cells/area": sample.areas,
        "cells/centroid": sample.centroids,
        "cells/eta": sample.eta_cells,
        "bonds/cells": sample.bonds,
        "bonds/ends": sample.bond_ends,
        "bonds/length": sample.bond_length,
    }
    for name, arr in data.items():
        dtype, units, desc = _DATASETS[name]
        ds = g.create_dataset(name, data=np.asarray(arr, dtype=dtype))
        ds.attrs["units"] = units
        ds.attrs["description"] = desc
    a = g.attrs
    a["format"] = "rockcd-sample"
    a["format_version"] = FORMAT_VERSION
    a["diameter"] = sample.diameter
    a["center"] = sample.center
    a["n_cells"] = sample.n_cells
    a["n_bonds"] = sample.n_bonds
    a["eta_mean"] = st["eta_mean"]
    a["eta_std"] = st["eta_std"]
    a["eta_fabric"] = st["eta_fabric"]
    a["L_b"] = st["L_b"]
    a["Z0"] = st["Z0"]
    a["eta_target"] = np.nan if sample.params.get("eta_target") is None else float(sample.params["eta_target"])
    a["seed"] = -1 if sample.params.get("seed") is None else int(sample.params["seed"])
    a["source"] = str(sample.params.get("source", ""))
    a["theta_deg"] = float(sample.params.get("theta_deg", 0.0))
    a["params_json"] = json.dumps({k: json_safe(v) for k, v in sample.params.items()})
    a["stats_json"] = json.dumps({k: json_safe(v) for k, v in st.items()})


def save_sample(sample: Sample, target) -> None:
    """Write the sample to an HDF5 file path (atomically) or into an open h5py.Group."""
    import h5py

    if isinstance(target, h5py.Group):
        _write_group(sample, target)
        return

    from rockcd.core.atomic import atomic_h5_file

    path = Path(target)
    d = path.parent if str(path.parent) else Path(".")
    if not d.is_dir():
        raise SampleFileError(f"{path}: directory {d} does not exist")
    with atomic_h5_file(path, "sample file") as f:   # in memory first: a full disk is a clean error
        _write_group(sample, f)


def _read_group(g, where: str) -> Sample:
    a = g.attrs
    if a.get("format") != "rockcd-sample":
        raise SampleFileError(f"{where}: not a rockcd sample (attribute format != 'rockcd-sample')")
    ver = int(a.get("format_version", -1))
    if ver != FORMAT_VERSION:
        raise SampleFileError(f"{where}: sample format version {ver}, this rockcd reads {FORMAT_VERSION}")
    arrs = {}
    for name in ("cells/vertices", "cells/offsets", "bonds/cells", "bonds/ends", "bonds/length"):
        if name not in g:
            raise SampleFileError(f"{where}: missing dataset '{name}'")
        try:
            arrs[name] = np.asarray(g[name][()])
        except (OSError, KeyError, ValueError) as e:
            raise SampleFileError(f"{where}: cannot read dataset '{name}': {e}") from None
    shapes = {
        "cells/vertices": (None, 2),
        "bonds/cells": (None, 2),
        "bonds/ends": (None, 2, 2),
        "cells/offsets": (None,),
        "bonds/length": (None,),
    }
    for name, shp in shapes.items():
        arr = arrs[name]
        if arr.ndim != len(shp) or any(s is not None and s != t for s, t in zip(shp, arr.shape)):
            raise SampleFileError(f"{where}: dataset '{name}' has shape {arr.shape}, expected {shp}")
    try:
        params = json.loads(a["params_json"])
    except (KeyError, TypeError, json.JSONDecodeError):
        raise SampleFileError(f"{where}: missing or corrupt attribute 'params_json'") from None
    try:
        return Sample(
            vertices=arrs["cells/vertices"],
            offsets=arrs["cells/offsets"],
            bonds=arrs["bonds/cells"],
            bond_ends=arrs["bonds/ends"],
            bond_length=arrs["bonds/length"],
            diameter=float(a["diameter"]),
            center=np.asarray(a["center"], dtype=np.float64),
            params=params,
        )
    except (KeyError, ValueError) as e:
        raise SampleFileError(f"{where}: inconsistent sample data: {e}") from None


def load_sample(source) -> Sample:
    """Read a sample written by :func:`save_sample` (a file path or an open h5py.Group)."""
    import h5py

    if isinstance(source, h5py.Group):
        return _read_group(source, f"{source.file.filename}:{source.name}")
    p = Path(source)
    f = open_h5(p, SampleFileError)
    try:
        with f:
            return _read_group(f, str(p))
    except OSError as e:
        raise SampleFileError(f"{p}: corrupt HDF5 file: {e}") from None


def load_any(path) -> Sample:
    """Load a sample from .h5/.hdf5 (rockcd format) or .json (cells) by its suffix."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf in (".h5", ".hdf5"):
        return load_sample(p)
    if suf == ".json":
        return load_json(p)
    raise SampleFileError(f"{p}: unknown sample file type '{suf}' (use .h5, .hdf5 or .json)")


# ==========================================================================
# pictures


def plot_sample(sample: Sample, ax=None, color_by: str | None = "eta", cmap: str = "viridis",
                edgecolor: str = "k", linewidth: float = 0.3, show_bonds: bool = False,
                colorbar: bool = False, title: str | None = None, vmin=None, vmax=None):
    """Draw the cells (matplotlib PolyCollection) and return the Axes.

    color_by: 'eta' (per-cell measured aspect ratio), 'area', or None (plain).
    Without ``ax`` a new Figure (no pyplot, no backend needed) is made.
    """
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure

    if color_by not in (None, "eta", "area"):
        raise ValueError(f"color_by must be 'eta', 'area' or None, got {color_by!r}")
    if ax is None:
        ax = Figure(figsize=(5, 5)).add_subplot()
    pc = PolyCollection(sample.cells(), edgecolors=edgecolor, linewidths=linewidth)
    if color_by is None:
        pc.set_facecolor("0.85")
    else:
        pc.set_array(sample.eta_cells if color_by == "eta" else sample.areas)
        pc.set_cmap(cmap)
        pc.set_clim(vmin, vmax)
    ax.add_collection(pc)
    if show_bonds and sample.n_bonds:
        ax.add_collection(LineCollection(sample.bond_ends, colors="r", linewidths=2 * linewidth))
    r = 0.55 * sample.diameter
    lo = sample.vertices.min(axis=0)
    hi = sample.vertices.max(axis=0)
    c = 0.5 * (lo + hi)
    r = max(r, 0.55 * float(np.max(hi - lo)))
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if colorbar and color_by is not None:
        ax.figure.colorbar(pc, ax=ax, shrink=0.7, label="cell aspect ratio" if color_by == "eta" else "area [m$^2$]")
    if title is not None:
        ax.set_title(title)
    return ax


def sample_title(sample: Sample) -> str:
    eta_t = sample.params.get("eta_target")
    head = f"$\\eta$ = {eta_t:g}" if eta_t is not None else str(sample.params.get("source", "sample"))
    return f"{head}\nmeasured {sample.eta_mean:.2f}, {sample.n_cells} cells"


def plot_samples_grid(samples, path, ncols: int | None = None, color_by: str | None = "eta", dpi: int = 150):
    """Side-by-side picture of several samples (the paper's figure 1), saved to ``path``.

    Each title gives the target eta, the measured mean eta and the cell count.
    Colours share one scale (per-cell aspect ratio). Returns the Figure.
    """
    from matplotlib.figure import Figure

    samples = list(samples)
    if not samples:
        raise ValueError("plot_samples_grid needs at least one sample")
    ncols = ncols or len(samples)
    nrows = math.ceil(len(samples) / ncols)
    fig = Figure(figsize=(2.6 * ncols, 3.2 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    vmax = max(float(s.eta_cells.max()) for s in samples)
    for ax, s in zip(axes, samples):
        plot_sample(s, ax=ax, color_by=color_by, vmin=1.0, vmax=vmax, title=sample_title(s))
    for ax in axes[len(samples):]:
        ax.set_axis_off()
    fig.savefig(path, dpi=dpi)
    return fig


def figure1_samples(etas=(1, 2, 3, 4, 5, 6), n_ref_cells: int = 400, seed: int = 0, diameter: float = 1.0):
    """The study's samples: eta = 1..6 with constant total bond length (reference: eta = 1, n_ref_cells)."""
    return [generate_sample(float(e), n_ref_cells=n_ref_cells, seed=seed, diameter=diameter) for e in etas]
