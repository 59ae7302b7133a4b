"""Analytic checks of the polygon helpers (core/geometry.py)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rockcd.core import geometry as geo

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def rect(a, b, x0=0.0, y0=0.0):
    return np.array([[x0, y0], [x0 + a, y0], [x0 + a, y0 + b], [x0, y0 + b]])


def regular(n, r=1.0):
    t = 2 * np.pi * np.arange(n) / n
    return r * np.stack([np.cos(t), np.sin(t)], axis=1)


def test_unit_square_area_centroid_moments():
    assert geo.polygon_area(SQUARE) == pytest.approx(1.0)
    assert geo.polygon_area(SQUARE[::-1]) == pytest.approx(-1.0)
    np.testing.assert_allclose(geo.polygon_centroid(SQUARE), [0.5, 0.5])
    ixx, iyy, ixy = geo.polygon_second_moments(SQUARE)
    assert ixx == pytest.approx(1 / 12) and iyy == pytest.approx(1 / 12)
    assert ixy == pytest.approx(0.0, abs=1e-15)


def test_unit_square_mass_properties():
    m, c, inertia = geo.polygon_mass_properties(SQUARE, density=2700.0)
    assert m == pytest.approx(2700.0)
    np.testing.assert_allclose(c, [0.5, 0.5])
    assert inertia == pytest.approx(m / 6.0)  # (a^2 + b^2) m / 12


def test_rectangle_moments_and_aspect_ratio_exact():
    a, b = 3.0, 0.5
    r = rect(a, b, 10.0, -7.0)
    ixx, iyy, ixy = geo.polygon_second_moments(r)
    assert ixx == pytest.approx(a * b**3 / 12)
    assert iyy == pytest.approx(a**3 * b / 12)
    assert ixy == pytest.approx(0.0, abs=1e-12)
    assert geo.cell_aspect_ratio(r) == pytest.approx(a / b, rel=1e-12)


def test_triangle_centroid_and_product_moment():
    tri = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 3.0]])
    np.testing.assert_allclose(geo.polygon_centroid(tri), [2 / 3, 1.0])
    # right triangle legs b (x), h (y): Ixy about centroid = -b^2 h^2 / 72
    assert geo.polygon_second_moments(tri)[2] == pytest.approx(-(4 * 9) / 72)


@pytest.mark.parametrize("n", [3, 4, 6, 11])
def test_regular_polygon_is_isotropic(n):
    assert geo.cell_aspect_ratio(regular(n)) == pytest.approx(1.0, abs=1e-12)


@given(
    a=st.floats(0.1, 10), b=st.floats(0.1, 10), angle=st.floats(-7, 7),
    cx=st.floats(-100, 100), cy=st.floats(-100, 100),
)
@settings(max_examples=40, deadline=None)
def test_rotation_invariance(a, b, angle, cx, cy):
    r = rect(a, b, -a / 2, -b / 2)
    q = geo.rotate(r, angle, (cx, cy))
    assert geo.polygon_area(q) == pytest.approx(a * b, rel=1e-9)
    assert geo.cell_aspect_ratio(q) == pytest.approx(max(a, b) / min(a, b), rel=1e-8)
    ixx, iyy, _ = geo.polygon_second_moments(q)
    assert ixx + iyy == pytest.approx(a * b * (a * a + b * b) / 12, rel=1e-9)
    c = geo.polygon_centroid(q)
    np.testing.assert_allclose(c, geo.rotate(np.zeros((1, 2)), angle, (cx, cy))[0], atol=1e-9 * (1 + abs(cx) + abs(cy)))


def test_rotate_quarter_turn():
    np.testing.assert_allclose(geo.rotate([[1.0, 0.0]], math.pi / 2), [[0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(geo.rotate([[2.0, 1.0]], math.pi, (1.0, 1.0)), [[0.0, 1.0]], atol=1e-15)


def test_convexity_and_orientation():
    assert geo.is_convex_ccw(SQUARE)
    assert not geo.is_convex_ccw(SQUARE[::-1])
    dart = np.array([[0, 0], [2, 0], [1, 0.5], [2, 2], [0, 2]], dtype=float)
    assert not geo.is_convex_ccw(dart)
    assert geo.is_convex_ccw(np.array([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]], dtype=float))  # straight angle
    star = regular(5)[[0, 2, 4, 1, 3]]  # pentagram winds twice
    assert not geo.is_convex_ccw(star)
    np.testing.assert_array_equal(geo.ensure_ccw(SQUARE[::-1]), SQUARE[::-1][::-1])
    assert geo.polygon_area(geo.ensure_ccw(SQUARE[::-1])) > 0


def test_ragged_matches_single_polygon_functions():
    polys = [SQUARE, rect(3, 0.5, 2, 2), regular(7, 0.3) + 5, np.array([[0, 0], [2, 0], [0, 3]], float)]
    v = np.vstack(polys)
    off = np.concatenate([[0], np.cumsum([len(p) for p in polys])])
    a, c, ixx, iyy, ixy = geo.ragged_moments(v, off)
    for k, p in enumerate(polys):
        assert a[k] == pytest.approx(geo.polygon_area(p))
        np.testing.assert_allclose(c[k], geo.polygon_centroid(p))
        np.testing.assert_allclose([ixx[k], iyy[k], ixy[k]], geo.polygon_second_moments(p), atol=1e-14)
    np.testing.assert_allclose(geo.ragged_aspect_ratio(v, off), [geo.cell_aspect_ratio(p) for p in polys])
    assert geo.ragged_is_convex(v, off).all()
    v2 = np.vstack([polys[0][::-1]] + polys[1:])
    assert geo.ragged_is_convex(v2, off).tolist() == [False, True, True, True]


def test_bad_polygons_raise():
    with pytest.raises(ValueError, match="shape"):
        geo.polygon_area([[0, 0], [1, 1]])
    with pytest.raises(ValueError, match="finite"):
        geo.polygon_area([[0, 0], [1, np.nan], [0, 1]])
    with pytest.raises(ValueError, match="zero area"):
        geo.polygon_centroid([[0, 0], [1, 1], [2, 2]])


def test_cos_sin_turns_is_within_two_ulp_of_the_true_values():
    # reference: mpmath at 40 digits (math.cos(2 pi t) itself is off by the rounding of 2 pi t)
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    t = np.concatenate([np.random.default_rng(0).uniform(-3.0, 3.0, 2000), np.arange(0, 721) / 720])
    c, s = geo.cos_sin_turns(t)
    for ti, ci, si in zip(t, c, s):
        tc, ts = mpmath.cos(2 * mpmath.pi * mpmath.mpf(ti)), mpmath.sin(2 * mpmath.pi * mpmath.mpf(ti))
        assert abs(ci - float(tc)) <= 2 * np.spacing(max(abs(float(tc)), 0.125))
        assert abs(si - float(ts)) <= 2 * np.spacing(max(abs(float(ts)), 0.125))


def test_cos_sin_turns_is_exact_at_quarter_turns():
    c, s = geo.cos_sin_turns(np.array([0.0, 0.25, 0.5, 0.75, 1.0, -0.25, 3.5]))
    assert c.tolist() == [1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0]
    assert s.tolist() == [0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0]
    assert not np.signbit(c[[1, 3, 5]]).any() and not np.signbit(s[[0, 2, 4, 6]]).any()   # no -0.0


def test_pseudo_angle_orders_points_as_the_polar_angle():
    p = np.random.default_rng(1).normal(size=(5000, 2))
    a = geo.pseudo_angle(p[:, 0], p[:, 1])
    assert a.min() >= 0.0 and a.max() < 4.0
    polar = np.mod(np.arctan2(p[:, 1], p[:, 0]), 2 * np.pi)
    np.testing.assert_array_equal(np.argsort(a), np.argsort(polar))
    axes = geo.pseudo_angle([1.0, 0.0, -1.0, 0.0, 0.0], [0.0, 2.0, 0.0, -3.0, 0.0])
    assert axes.tolist() == [0.0, 1.0, 2.0, 3.0, 0.0]


def test_rotate_by_a_quarter_turn_is_exact():
    p = np.random.default_rng(2).normal(size=(50, 2))
    q = geo.rotate(p, math.pi / 2)
    np.testing.assert_array_equal(q, np.stack([-p[:, 1], p[:, 0]], axis=1))
