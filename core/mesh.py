"""Rock samples: convex-cell tessellations of a disc (MODEL.md section 1).

Generated samples
-----------------
A disc of diameter ``d`` (a regular ``rim_segments``-gon inscribed in the
circle, with vertices at the top and bottom) is cut into a centroidal
Voronoi tessellation (CVT). Cells are elongated along the vertical axis ``y``
with aspect ratio ``eta`` by the affine-stretch trick:

    stretched = (sqrt(eta) x, y / sqrt(eta))     (area preserving)

maps the disc onto an ellipse, wide along x. An isotropic CVT is built there
(Lloyd iterations: Voronoi of the seeds, every region clipped to the
stretched rim polygon, each seed moved to its region's centroid), and the
cells are mapped back. The map is affine, so convexity and the exact sharing
of edges survive; a round cell in the ellipse becomes a cell of aspect ratio
``eta`` elongated along y in the disc. The clipping and the centroids are
computed in disc coordinates (centroids are affine covariant); only the
Voronoi diagram itself needs stretched coordinates.

Stopping rule: Lloyd stops at the first iteration whose largest seed move,
measured in the stretched (isotropic) frame, is below ``lloyd_tol * h`` with
``h = sqrt(A_rim / n_cells)`` the mean cell size, or after ``max_lloyd``
iterations (``params['lloyd_converged']`` says which).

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
import os
import tempfile
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Voronoi, cKDTree

from . import geometry as geo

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
DEFAULT_MAX_LLOYD = 1000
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
        num = self.apothem - a @ self.normals.T  # (m, N)
        den = d @ self.normals.T
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        t_hi = np.where(den > 0, t, np.inf).min(axis=1)
        t_lo = np.where(den < 0, t, -np.inf).max(axis=1)
        parallel_out = np.any((den == 0) & (num < 0), axis=1)
        t0 = np.maximum(t_lo, 0.0)
        t1 = np.minimum(t_hi, 1.0)
        t1 = np.where(parallel_out, t0, t1)
        return t0, t1


def _tessellate(seeds_s: np.ndarray, scale: np.ndarray, dom: _Domain, h: float):
    """Clipped Voronoi tessellation of the rim for seeds given in stretched coordinates.

    Returns (vertices, offsets, bonds, bond_ends) in disc coordinates; bonds
    sorted (i < j, lexicographic).
    """
    n = seeds_s.shape[0]
    # far dummy points bound every real region; their bisectors with real seeds
    # lie outside the (stretched) rim because they sit beyond 3x its radius
    rs = dom.R * float(scale.max())
    ang = np.arange(8) * (np.pi / 4)
    dummies = 8.0 * rs * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    vor = Voronoi(np.vstack([seeds_s, dummies]))
    rp = vor.ridge_points
    real = (rp[:, 0] < n) & (rp[:, 1] < n)
    rp = rp[real]
    rv = np.asarray([vor.ridge_vertices[i] for i in np.flatnonzero(real)], dtype=np.int64)
    vv = vor.vertices / scale  # Voronoi vertices in disc coordinates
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
    npts = pts.shape[0]

    # --- merge boundary points closer than _MERGE_REL * h (rim vertices win)
    bidx = np.arange(nvv, npts)
    pairs = cKDTree(pts[bidx]).query_pairs(_MERGE_REL * h, output_type="ndarray")
    rep = np.arange(npts)
    if pairs.size:
        m = bidx.size
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
        ncomp, lab = connected_components(g, directed=False)
        # representative: the rim vertex of the component if any, else its first point
        prio = np.where(bidx >= rim_base, 0, 1) * npts + bidx
        best = np.full(ncomp, np.iinfo(np.int64).max)
        np.minimum.at(best, lab, prio)
        rep[bidx] = best[lab] % npts
    ridge_ends = rep[ridge_ends]

    # --- rim vertices belong to the cell of their nearest seed (stretched metric)
    _, rim_cell = cKDTree(seeds_s).query(dom.rim * scale)
    rim_pt = rep[rim_base + np.arange(dom.N)]

    # --- (cell, point) incidences, unique, ordered by angle around the seed
    cells_of = np.concatenate([ridge_cells[:, 0], ridge_cells[:, 0], ridge_cells[:, 1], ridge_cells[:, 1], rim_cell])
    pts_of = np.concatenate([ridge_ends[:, 0], ridge_ends[:, 1], ridge_ends[:, 0], ridge_ends[:, 1], rim_pt])
    key = np.unique(cells_of.astype(np.int64) * npts + pts_of)
    cid = key // npts
    pid = key % npts
    seeds_o = seeds_s / scale
    rel = pts[pid] - seeds_o[cid]
    order = np.lexsort((np.arctan2(rel[:, 1], rel[:, 0]), cid))
    cid, pid = cid[order], pid[order]
    counts = np.bincount(cid, minlength=n)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    vertices = pts[pid]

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


def _cvt(n: int, eta: float, diameter: float, seed: int, rim_segments, lloyd_tol: float, max_lloyd: int):
    """One CVT sample with exactly n cells (the generator's workhorse)."""
    dom = _Domain(0.5 * diameter, rim_segments or _auto_rim_segments(diameter, n, eta))
    scale = np.array([math.sqrt(eta), 1.0 / math.sqrt(eta)])
    h = math.sqrt(dom.area / n)
    rng = np.random.default_rng(seed)
    seeds = _initial_seeds(rng, n, dom, scale)
    it, move = 0, np.inf
    while True:
        verts, offs, bonds, ends = _tessellate(seeds, scale, dom, h)
        if it >= max_lloyd:
            break
        _, cen, *_ = geo.ragged_moments(verts, offs)
        new = cen * scale
        move = float(np.sqrt(np.max(np.sum((new - seeds) ** 2, axis=1)))) / h
        seeds = new
        it += 1
        if move < lloyd_tol:
            verts, offs, bonds, ends = _tessellate(seeds, scale, dom, h)
            break
    convex = geo.ragged_is_convex(verts, offs, tol=1e-9)
    if not convex.all():  # pragma: no cover - would be a bug in the clipping
        bad = np.flatnonzero(~convex)
        raise RuntimeError(f"internal error: generated cells {bad[:5].tolist()} are not convex")
    lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    info = {
        "rim_segments": dom.N,
        "rim_area": dom.area,
        "lloyd_iterations": it,
        "lloyd_final_move": move,
        "lloyd_converged": bool(move < lloyd_tol),
    }
    return verts, offs, bonds, ends, lengths, info


def _make_sample(n, eta, diameter, seed, rim_segments, lloyd_tol, max_lloyd, extra):
    verts, offs, bonds, ends, lengths, info = _cvt(n, eta, diameter, seed, rim_segments, lloyd_tol, max_lloyd)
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
) -> Sample:
    """A CVT disc sample with cells elongated along y by ``eta`` (see the module docstring).

    Cell count:
      * ``n_cells`` given: exactly that many cells (any eta), no bond-length solve.
      * ``bond_length`` given (L_b target [m]): the count is solved so that the
        sample's L_b is within 1 % of it.
      * neither: eta = 1 gives ``n_ref_cells`` cells; eta > 1 solves the count so
        that L_b matches the eta = 1 sample of ``n_ref_cells`` cells (same seed,
        diameter), within 1 %.

    Lloyd stops when the largest seed move (stretched frame) is below
    ``lloyd_tol * h``, h = sqrt(rim area / n_cells), or after ``max_lloyd``
    iterations. ``rim_segments`` defaults to rim edges about half the cells'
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
    args = (diameter, seed, rim_segments, float(lloyd_tol), int(max_lloyd))

    if n_cells is not None:
        n = _check_count(n_cells, "n_cells")
        return _make_sample(n, eta, *args, {"n_cells_rule": "explicit"})

    if bond_length is None:
        n_ref = _check_count(n_ref_cells, "n_ref_cells")
        if eta == 1.0:
            return _make_sample(n_ref, eta, *args, {"n_cells_rule": "reference", "n_ref_cells": n_ref})
        ref = _make_sample(n_ref, 1.0, *args, {})
        target = ref.bond_total_length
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


def _solve_count(target, eta, args, extra, ref):
    """Cell count with L_b within 1 % of target: n <- n (L*/L(n))^2, then bracket on integers."""
    diameter = args[0]
    # first guess: L_b ~ c sqrt(n); c from the reference or from a hexagonal tiling
    if ref is not None:
        n = ref.n_cells
    else:
        # hexagons of area A/n: interior edge length per cell 3 * side, side = sqrt(2A/(3 sqrt3 n))
        area = math.pi * diameter**2 / 4
        c_hex = 3.0 * math.sqrt(2.0 * area / (3.0 * math.sqrt(3.0)))
        n = (target / c_hex) ** 2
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
