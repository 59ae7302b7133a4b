"""Samples a user brings: any tessellation of convex polygons, shared edges found within a tolerance."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from rockcd.core import geometry as geo
from rockcd.core.sample.checks import DIAMETER_TOL, check_diameter
from rockcd.core.sample.model import FORMAT_VERSION, Sample, check_coordinates


def _cell_array(k: int, c) -> np.ndarray:
    """Cell k's vertices as an (m, 2) float array of finite coordinates within MAX_COORD, or ValueError naming k."""
    try:
        a = np.asarray(c, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"cell {k}: vertices must be a list of [x, y] number pairs") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"cell {k}: expected a list of [x, y] pairs, got an array of shape {a.shape}")
    check_coordinates(a, f"cell {k}")
    return a


def _too_thin(k: int, a: np.ndarray, tol: float) -> ValueError:
    """The error for cell k, whose distinct vertices merge within tol or whose area is at most tol x its
    length: what it measures, and the bound it misses."""
    length = float(np.max(np.linalg.norm(a[:, None, :] - a[None, :, :], axis=2)))
    area = abs(geo.polygon_area(a))
    width = area / length if length > 0 else 0.0
    bound = ("the matching tolerance {:.3g} m (within which vertices merge and edges are matched; 1e-6 of the "
             "sample's size by default)").format(tol)
    if length <= tol:
        return ValueError(f"cell {k}: {length:.3g} m across, no larger than {bound}")
    if width == 0.0:
        return ValueError(f"cell {k}: has zero area (its vertices lie on one line, {length:.3g} m long)")
    return ValueError(f"cell {k}: a sliver {length:.3g} m long and {width:.3g} m wide (area {area:.3g} m^2, aspect "
                      f"ratio {length / width:.3g}); a cell must be wider than {bound}")


def _clean_polygon(k: int, a: np.ndarray, tol: float) -> np.ndarray:
    """Cell k (an array from _cell_array) as a CCW convex (m, 2) array without repeated vertices, or ValueError
    naming k."""
    if np.unique(a, axis=0).shape[0] < 3:
        raise ValueError(f"cell {k}: needs at least 3 distinct vertices, got {np.unique(a, axis=0).shape[0]}")
    # drop repeated vertices (also a closing copy of the first vertex)
    nxt = np.roll(a, -1, axis=0)
    merged = a[np.linalg.norm(nxt - a, axis=1) > tol]
    if merged.shape[0] < 3:   # distinct vertices, within tol of each other: a sliver (or a speck)
        raise _too_thin(k, a, tol)
    a = merged
    area = geo.polygon_area(a)
    size = float(np.max(np.ptp(a, axis=0)))
    if abs(area) <= tol * size:
        raise _too_thin(k, a, tol)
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
    defaults to the sample's vertical extent, and a given one must agree with
    it within DIAMETER_TOL; the center is the middle of its bounding box.
    """
    if isinstance(cells, np.ndarray) and cells.ndim == 3:
        cells = list(cells)
    if not isinstance(cells, (list, tuple)) or len(cells) == 0:
        raise ValueError("cells must be a non-empty list of polygons")
    raw = [_cell_array(k, c) for k, c in enumerate(cells)]   # checked before they size the tolerance
    good = [a for a in raw if a.size]
    allv = np.vstack(good) if good else np.zeros((1, 2))
    size = float(np.max(np.ptp(allv, axis=0))) if good else 0.0
    if tol is None:
        tol = 1e-6 * size if size > 0 else 1e-9
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive length [m], got {tol!r}")
    polys = [_clean_polygon(k, a, tol) for k, a in enumerate(raw)]
    counts = np.array([p.shape[0] for p in polys])
    offsets = np.concatenate([[0], np.cumsum(counts)])
    vertices = np.vstack(polys)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    span = float(hi[1] - lo[1])
    if diameter is None:
        diameter = span
    diameter = check_diameter(diameter)
    if abs(diameter - span) > DIAMETER_TOL * span:
        raise ValueError(f"diameter: the declared {diameter:.6g} m differs from the cells' vertical extent "
                         f"{span:.6g} m by more than {DIAMETER_TOL:.0%}: a strength 2 F / (pi d) would be read on the "
                         "wrong d; give the cells' diameter (or none, to take theirs)")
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


