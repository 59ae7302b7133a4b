"""Plane polygon geometry: areas, centroids, second moments, convexity.

Every function takes an ``(k, 2)`` array of vertices in order (closed
implicitly: the last vertex connects back to the first). Signs follow the
shoelace convention: a counter-clockwise (CCW) polygon has positive area.

Second moments of area are taken about the centroid, with the convention

    Ixx = integral of y^2 dA,   Iyy = integral of x^2 dA,   Ixy = integral of x y dA

(Ixy is the product of area, not its negative). The polar moment is
``Ixx + Iyy``; multiplied by a density it is the rotational inertia of a rigid
cell per unit thickness.

The ``ragged_*`` functions do the same for many polygons at once, stored as
one vertex array plus an ``offsets`` array (polygon ``k`` is
``vertices[offsets[k]:offsets[k + 1]]``), fully vectorised with
``numpy.add.reduceat``.

The shoelace sums are evaluated relative to a reference point inside each
polygon (its vertex mean) so that cells far from the origin keep full
precision.

Same bits on every machine: what feeds a sample's geometry (rotation,
:func:`cos_sin_turns`, :func:`pseudo_angle`) is written with IEEE-754's
correctly rounded operations only (+, -, *, /, sqrt, elementwise, and sums
in numpy's fixed order). No BLAS call (``@``, ``dot``: OpenBLAS picks its
kernels by CPU, and an FMA kernel rounds differently) and no libm
transcendental (``np.cos``, ``math.sin``, ``**``: glibc picks an FMA or an
SSE2 variant by CPU, numpy an SVML one on AVX-512), each of which gives
last-bit differences between machines (docs/reproducibility.md).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "polygon_area",
    "polygon_centroid",
    "polygon_second_moments",
    "polygon_mass_properties",
    "is_convex_ccw",
    "ensure_ccw",
    "cell_aspect_ratio",
    "rotate",
    "cos_sin_turns",
    "pseudo_angle",
    "ragged_moments",
    "ragged_aspect_ratio",
    "ragged_is_convex",
    "aspect_from_moments",
]


def _as_polygon(xy) -> np.ndarray:
    a = np.asarray(xy, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 3:
        raise ValueError(f"a polygon must be a (k, 2) array with k >= 3, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("polygon vertices must be finite numbers")
    return a


def _raw_moments(xy: np.ndarray):
    """(A, Sx, Sy, Jxx, Jyy, Jxy) about the vertex mean ``ref``; returns ref too."""
    ref = xy.mean(axis=0)
    p = xy - ref
    q = np.roll(p, -1, axis=0)
    x0, y0, x1, y1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    c = x0 * y1 - x1 * y0
    a = 0.5 * c.sum()
    sx = ((x0 + x1) * c).sum() / 6.0  # = A * Cx (relative to ref)
    sy = ((y0 + y1) * c).sum() / 6.0
    jyy = ((x0 * x0 + x0 * x1 + x1 * x1) * c).sum() / 12.0  # integral x^2
    jxx = ((y0 * y0 + y0 * y1 + y1 * y1) * c).sum() / 12.0  # integral y^2
    jxy = ((x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c).sum() / 24.0
    return ref, a, sx, sy, jxx, jyy, jxy


def polygon_area(xy) -> float:
    """Signed area (positive for a CCW polygon) [m^2]."""
    p = _as_polygon(xy)
    return float(_raw_moments(p)[1])


def polygon_centroid(xy) -> np.ndarray:
    """Centroid (2,) of the polygon's area (either orientation)."""
    p = _as_polygon(xy)
    ref, a, sx, sy, *_ = _raw_moments(p)
    if a == 0.0:
        raise ValueError("degenerate polygon: zero area, no centroid")
    return ref + np.array([sx / a, sy / a])


def polygon_second_moments(xy):
    """(Ixx, Iyy, Ixy) about the centroid [m^4], orientation-independent.

    Ixx = int y^2 dA, Iyy = int x^2 dA, Ixy = int x y dA (centroidal axes
    parallel to x, y).
    """
    p = _as_polygon(xy)
    _, a, sx, sy, jxx, jyy, jxy = _raw_moments(p)
    if a == 0.0:
        raise ValueError("degenerate polygon: zero area")
    s = np.sign(a)
    ixx = jxx - sy * sy / a
    iyy = jyy - sx * sx / a
    ixy = jxy - sx * sy / a
    return float(s * ixx), float(s * iyy), float(s * ixy)


def polygon_mass_properties(xy, density: float = 2700.0):
    """(mass, centroid (2,), rotational inertia about the centroid) per unit thickness.

    mass [kg/m] = density * |area|; inertia [kg m^2 / m] = density * (Ixx + Iyy).
    """
    # one pass of the shoelace sums; the same arithmetic as polygon_area,
    # polygon_centroid and polygon_second_moments
    p = _as_polygon(xy)
    ref, a, sx, sy, jxx, jyy, _ = _raw_moments(p)
    if a == 0.0:
        raise ValueError("degenerate polygon: zero area")
    s = np.sign(a)
    ixx = float(s * (jxx - sy * sy / a))
    iyy = float(s * (jyy - sx * sx / a))
    return density * abs(float(a)), ref + np.array([sx / a, sy / a]), density * (ixx + iyy)


def is_convex_ccw(xy, tol: float = 1e-12) -> bool:
    """True if the polygon is counter-clockwise and convex.

    ``tol`` is relative: a turn counts as clockwise only if its cross product
    is below ``-tol * L^2`` with L the polygon's size (bounding-box diagonal).
    Collinear vertices (straight angles) are accepted.
    """
    p = _as_polygon(xy)
    if polygon_area(p) <= 0.0:
        return False
    e = np.roll(p, -1, axis=0) - p
    cr = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    size2 = float(np.sum(np.ptp(p, axis=0) ** 2))
    if np.any(cr < -tol * size2):
        return False
    # a convex polygon winds exactly once: the edge directions turn by 2 pi
    ang = np.arctan2(e[:, 1], e[:, 0])
    turn = np.diff(np.concatenate([ang, ang[:1]]))
    turn = (turn + np.pi) % (2 * np.pi) - np.pi
    return bool(abs(turn.sum() - 2 * np.pi) < 1e-6)


def ensure_ccw(xy) -> np.ndarray:
    """A copy of the polygon in counter-clockwise order."""
    p = _as_polygon(xy).copy()
    return p[::-1].copy() if polygon_area(p) < 0 else p


def aspect_from_moments(ixx, iyy, ixy):
    """sqrt(lambda_max / lambda_min) of the 2x2 tensor [[Iyy, Ixy], [Ixy, Ixx]] (vectorised)."""
    ixx = np.asarray(ixx, dtype=np.float64)
    iyy = np.asarray(iyy, dtype=np.float64)
    ixy = np.asarray(ixy, dtype=np.float64)
    half_tr = 0.5 * (ixx + iyy)
    rad = np.hypot(0.5 * (ixx - iyy), ixy)
    lmin = half_tr - rad
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.sqrt((half_tr + rad) / lmin)
    return np.where(lmin > 0, r, np.inf)


def cell_aspect_ratio(xy) -> float:
    """Major/minor axis ratio sqrt(lambda_max/lambda_min) of the second-moment tensor.

    1 for any regular polygon; a/b for an a x b rectangle.
    """
    return float(aspect_from_moments(*polygon_second_moments(xy)))


# Taylor coefficients of sin(2 pi f) (odd powers of f) and cos(2 pi f) (even powers), |f| <= 1/8:
# the next terms are below 1e-19 (mpmath, 50 digits, rounded to double)
_SIN_TURN = (6.283185307179586, -41.34170224039976, 81.60524927607506, -76.70585975306139, 42.058693944897655,
             -15.09464257682299, 3.819952584848282, -0.7181223017785006, 0.10422916220813984,
             -0.012031585942120627)
_COS_TURN = (1.0, -19.739208802178716, 64.9393940226683, -85.45681720669373, 60.24464137187666,
             -26.4262567833744, 7.903536371318469, -1.714390711088672, 0.28200596845579123,
             -0.03638284114254567, 0.0037798342006800396)
TAU = 6.283185307179586   # 2 pi, rounded


def _horner(coefs, z):
    acc = np.full_like(z, coefs[-1])
    for c in coefs[-2::-1]:
        acc = acc * z + c
    return acc


def cos_sin_turns(t):
    """(cos 2 pi t, sin 2 pi t) for angles ``t`` in turns, the same bits on every machine.

    Only +, - and * (a Taylor polynomial on an eighth of a turn, reached by
    exact reductions), so no libm or SIMD variant can change a bit; within
    about 1 ulp of the true values, and exact (0 and +-1) at every quarter turn.
    """
    t = np.asarray(t, dtype=np.float64)
    r = t - np.rint(t)            # exact, in [-1/2, 1/2]
    q = np.rint(4.0 * r)          # quarter turns, -2..2
    f = r - 0.25 * q              # exact, in [-1/8, 1/8]
    z = f * f
    s = f * _horner(_SIN_TURN, z)
    c = _horner(_COS_TURN, z)
    k = q.astype(np.int64) % 4
    cos = np.choose(k, [c, -s, -c, s]) + 0.0   # + 0.0: no negative zeros
    sin = np.choose(k, [s, c, -s, -c]) + 0.0
    return cos, sin


def pseudo_angle(x, y):
    """A monotone stand-in for the polar angle of (x, y): in [0, 4), 0 along +x, 1 along +y, 2 along -x,
    3 along -y (the "diamond angle"); 0 at the origin. Only +, - and /: the same bits on every machine,
    where ``np.arctan2``'s last bit depends on the libm variant."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    d = np.abs(x) + np.abs(y)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = y / d                 # in [-1, 1]
    a = np.where(x >= 0, np.where(y >= 0, p, 4.0 + p), 2.0 - p)
    return np.where(d > 0, a, 0.0)


def rotate(xy, angle: float, center=(0.0, 0.0)) -> np.ndarray:
    """Points rotated counter-clockwise by ``angle`` [rad] about ``center``.

    Elementwise, with :func:`cos_sin_turns`: the same bits on every machine
    (a ``@`` here went through BLAS, whose kernels round differently by CPU).
    """
    p = np.asarray(xy, dtype=np.float64)
    c = np.asarray(center, dtype=np.float64)
    ca, sa = (float(v) for v in cos_sin_turns(float(angle) / TAU))
    d = p - c
    x, y = d[..., 0], d[..., 1]
    return np.stack([ca * x - sa * y, sa * x + ca * y], axis=-1) + c


# --------------------------------------------------------------------------
# many polygons at once (flat vertices + offsets)


def ragged_moments(vertices, offsets):
    """Per-polygon (area, centroid (n,2), Ixx, Iyy, Ixy) for a ragged polygon array.

    Areas are signed (CCW positive); the centroidal moments carry the same
    sign as the area, so CW input gives negated values: orient first.
    """
    v = np.asarray(vertices, dtype=np.float64)
    off = np.asarray(offsets, dtype=np.int64)
    counts = np.diff(off)
    if np.any(counts < 3):
        raise ValueError("every polygon needs at least 3 vertices")
    cid = np.repeat(np.arange(counts.size), counts)
    ref = np.add.reduceat(v, off[:-1], axis=0) / counts[:, None]
    p = v - ref[cid]
    # next vertex within the same polygon
    nxt = np.arange(v.shape[0]) + 1
    nxt[off[1:] - 1] = off[:-1]
    q = p[nxt]
    x0, y0, x1, y1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    c = x0 * y1 - x1 * y0
    terms = np.stack(
        [
            0.5 * c,
            (x0 + x1) * c / 6.0,
            (y0 + y1) * c / 6.0,
            (y0 * y0 + y0 * y1 + y1 * y1) * c / 12.0,
            (x0 * x0 + x0 * x1 + x1 * x1) * c / 12.0,
            (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c / 24.0,
        ],
        axis=1,
    )
    s = np.add.reduceat(terms, off[:-1], axis=0)
    a, sx, sy, jxx, jyy, jxy = s.T
    with np.errstate(divide="ignore", invalid="ignore"):
        cx, cy = sx / a, sy / a
    centroid = ref + np.stack([cx, cy], axis=1)
    ixx = jxx - sy * cy
    iyy = jyy - sx * cx
    ixy = jxy - sx * cy
    return a, centroid, ixx, iyy, ixy


def ragged_aspect_ratio(vertices, offsets) -> np.ndarray:
    """Per-polygon sqrt(lambda_max/lambda_min) (CCW polygons)."""
    _, _, ixx, iyy, ixy = ragged_moments(vertices, offsets)
    return aspect_from_moments(ixx, iyy, ixy)


def ragged_is_convex(vertices, offsets, tol: float = 1e-12) -> np.ndarray:
    """Per-polygon flag: CCW and convex (relative tolerance as in :func:`is_convex_ccw`)."""
    v = np.asarray(vertices, dtype=np.float64)
    off = np.asarray(offsets, dtype=np.int64)
    counts = np.diff(off)
    n = counts.size
    nxt = np.arange(v.shape[0]) + 1
    nxt[off[1:] - 1] = off[:-1]
    e = v[nxt] - v
    en = e[nxt]
    cr = e[:, 0] * en[:, 1] - e[:, 1] * en[:, 0]
    cid = np.repeat(np.arange(n), counts)
    lo = np.minimum.reduceat(v, off[:-1], axis=0)
    hi = np.maximum.reduceat(v, off[:-1], axis=0)
    size2 = np.sum((hi - lo) ** 2, axis=1)
    bad = np.zeros(n, dtype=bool)
    np.logical_or.at(bad, cid, cr < -tol * size2[cid])
    ang = np.arctan2(e[:, 1], e[:, 0])
    turn = (ang[nxt] - ang + np.pi) % (2 * np.pi) - np.pi
    winding = np.add.reduceat(turn, off[:-1])
    # no clockwise turn and a total turn of +2 pi: convex and CCW
    return ~bad & (np.abs(winding - 2 * np.pi) < 1e-6)
