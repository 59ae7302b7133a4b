"""SceneBuilder: many polygons at once give what one at a time gives."""

import numpy as np
import pytest

from rockcd.core.geometry import polygon_area, polygon_centroid, polygon_mass_properties, polygon_second_moments
from rockcd.core.scene import SceneBuilder


def _square(cx, cy, s, cw=False):
    p = np.array([(cx, cy), (cx + s, cy), (cx + s, cy + s), (cx, cy + s)], float)
    return p[::-1] if cw else p


def test_square_mass_properties_hand_solved():
    # a 2 m square of density 3: mass 12 kg/m, inertia m (a^2 + b^2) / 12 = 8, centroid (2, 1)
    b = SceneBuilder()
    b.add_polygons(_square(1.0, 0.0, 2.0, cw=True), [0, 4], density=3.0)
    a = b.arrays()
    assert a.mass[0] == pytest.approx(12.0, rel=1e-14)
    assert a.inertia[0] == pytest.approx(8.0, rel=1e-14)
    assert a.pose[0, :2] == pytest.approx([2.0, 1.0], rel=1e-14)
    # vertices stored counter-clockwise about the centroid
    v = a.verts
    assert 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]) == pytest.approx(4.0)


def test_batch_equals_one_at_a_time_to_the_bit():
    rng = np.random.default_rng(3)
    polys = []
    for k in range(20):
        n = rng.integers(3, 12)
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.5, 1.5)
        p = np.c_[10 * k + r * np.cos(ang), -3 + r * np.sin(ang)]
        polys.append(p[::-1] if k % 3 == 0 else p)
    off = np.r_[0, np.cumsum([len(p) for p in polys])]
    one, many = SceneBuilder(), SceneBuilder()
    for p in polys:
        one.add_polygon(p, density=2500.0)
    idx = many.add_polygons(np.concatenate(polys), off, density=2500.0)
    assert idx.tolist() == list(range(20))
    a, b = one.arrays(), many.arrays()
    for f in ("mass", "inertia", "pose", "verts", "vert_offset"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    # the same bits as the separate area, centroid and second-moment functions
    for k, p in enumerate(polys):
        q = p[::-1] if polygon_area(p) < 0 else p
        ixx, iyy, _ = polygon_second_moments(q)
        assert b.mass[k] == 2500.0 * abs(polygon_area(q))
        assert b.inertia[k] == 2500.0 * (ixx + iyy)
        np.testing.assert_array_equal(b.pose[k, :2], polygon_centroid(q))
        assert polygon_mass_properties(q, 2500.0)[0] == b.mass[k]


def test_bad_polygons_named():
    b = SceneBuilder()
    b.add_box((0, 0), 1, 1)
    dart = np.array([(0, 0), (2, 1), (0, 2), (1, 1)], float)  # concave
    with pytest.raises(ValueError, match="body 2: polygon is not convex"):
        b.add_polygons(np.concatenate([_square(5, 5, 1), dart]), [0, 4, 8])
    with pytest.raises(ValueError, match="at least 3 vertices"):
        b.add_polygons(np.zeros((2, 2)), [0, 2])
    with pytest.raises(ValueError, match="finite"):
        b.add_polygons(np.array([(0, 0), (1, 0), (np.nan, 1)]), [0, 3])
    with pytest.raises(ValueError, match="offsets"):
        b.add_polygons(_square(0, 0, 1), [0, 3])
    with pytest.raises(ValueError, match="kind"):
        b.add_polygons(_square(0, 0, 1), [0, 4], kind="floating")
    assert b.n_bodies == 1  # nothing half-added
