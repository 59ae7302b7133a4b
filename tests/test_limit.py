"""Limit analysis (rockcd.core.limit, ``rockcd limit``): hand-solved scenes and the default sample.

Conventions of the hand calculations: forces per unit thickness; the bottom
platen is the line y = y_min, the top one y = y_max of the sample's vertices;
a platen pushes on a touching vertex with a normal force N >= 0 and a
friction force |Q| <= mu_w N; a bond point carries a normal force f_n >= -C_n s
(tension negative) and the bond a shear force |T| <= C_t l along its edge.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from rockcd.cli.limit import limit
from rockcd.core import geometry as geo
from rockcd.core.limit import LimitAnalysisError, active_points, limit_load, limit_map, platen_contacts
from rockcd.core.config import ConfigError
from rockcd.core.sample import Sample, generate_sample, save_sample

CN = 1e4


def make_sample(cells, bonds=(), bond_ends=(), diameter=None, center=None):
    cells = [np.asarray(c, dtype=float) for c in cells]
    verts = np.concatenate(cells)
    offsets = np.concatenate(([0], np.cumsum([len(c) for c in cells])))
    ends = np.asarray(bond_ends, dtype=float).reshape(-1, 2, 2)
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    return Sample(vertices=verts, offsets=offsets, bonds=np.asarray(bonds, dtype=np.int32).reshape(-1, 2),
                  bond_ends=ends, bond_length=np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1),
                  diameter=float(diameter if diameter is not None else np.max(hi - lo)),
                  center=center if center is not None else 0.5 * (lo + hi), params={})


# The lever: a base cell resting on the bottom platen along its whole bottom
# face, and a top cell bonded to it along the edge A = (0, 1) -- B = (1, 1)
# (l = 1, s = 1/2), whose only contact with the top platen is its apex
# (1 + a, 2): the load acts at lever arm a beyond B, height 1 above the bond.
LEVER_A = 2.0
BASE = [(0, 0), (4, 0), (4, 1), (1, 1), (0, 1)]
TOP = [(0, 1), (1, 1), (1 + LEVER_A, 2), (0, 1.5)]


def lever(angle_deg=0.0):
    cells = [BASE, TOP]
    if angle_deg:
        c = np.array([2.0, 1.0])
        cells = [geo.rotate(np.asarray(x, float), math.radians(angle_deg), c) for x in cells]
        ends = geo.rotate(np.array([(0.0, 1.0), (1.0, 1.0)]), math.radians(angle_deg), c)
        return make_sample(cells, [(0, 1)], [ends], diameter=2.0, center=c)
    return make_sample(cells, [(0, 1)], [[(0, 1), (1, 1)]], diameter=2.0, center=(2.0, 1.0))


def test_lever_frictionless_platen_tension_cutoff():
    """Top cell, mu_w = 0: platen force (0, -P) at the apex (1 + a, 2).

    Moment about B (1, 1): -f_A * 1 - a P = 0, so f_A = -a P (tension at A);
    y: f_A + f_B = P, so f_B = (1 + a) P (compression); x: T = 0. The cut-off
    a P <= C_n s gives F = C_n s / a = 1e4 * 0.5 / 2 = 2500 N/m. The base
    passes the vertical load to its bottom corners (x = 3 lies in [0, 4]).
    Mechanism: the top cell turns about B, opening A; F * 1 = C_n s * opening.
    """
    r = limit_load(lever(), CN, CN, 0.0)
    s = 0.5
    assert r.status == "optimal"
    assert r.F_LA == pytest.approx(CN * s / LEVER_A, rel=1e-8)
    # sigma = 2 F / (pi d) with the hand-solved F = 2500 N/m, d = 2 m: 2500 / (pi 1e4) C_n = C_n / (4 pi)
    assert r.sigma_LA_over_Cn == pytest.approx(1.0 / (4.0 * math.pi), rel=1e-8)
    fA, fB = r.bond_forces[0, :, 0]
    assert fA == pytest.approx(-CN * s, rel=1e-8)
    assert fB == pytest.approx((1 + LEVER_A) * r.F_LA, rel=1e-8)
    assert r.bond_forces[0, :, 1] == pytest.approx([0, 0], abs=1e-6 * r.F_LA)
    assert r.at_tension[0].tolist() == [True, False]
    # contacts: the apex on top, the base's two bottom corners
    assert r.top["points"].tolist() == [[1 + LEVER_A, 2.0]]
    assert sorted(r.bottom["points"][:, 0].tolist()) == [0.0, 4.0]
    assert r.top["forces"][0, 0] == pytest.approx(r.F_LA)
    assert r.bottom["forces"][:, 0].sum() == pytest.approx(r.F_LA)
    # mechanism: apex moves down with the platen, A opens, no slip; virtual work
    om = r.velocities[1, 2] - r.velocities[0, 2]
    assert om == pytest.approx(-1.0 / LEVER_A, rel=1e-6)
    opening, slipping = active_points(r)
    assert opening[0].tolist() == [True, False] and not slipping.any()
    assert r.D_tension == pytest.approx(r.F_LA, rel=1e-8)
    assert r.D_shear == pytest.approx(0.0, abs=1e-8 * r.F_LA)


def test_lever_platen_friction_relieves_the_lever():
    """Same lever, mu_w = 0.5: the platen force is (Q, -P), |Q| <= mu_w P.

    Moment about B: -f_A - a P - 1 * Q = 0, so f_A = -(a P + Q); the LP takes
    Q = -mu_w P (friction pulling the apex back towards the bond), so the
    cut-off reads P (a - mu_w) <= C_n s: F = 5000 / 1.5 = 3333.3 N/m. The bond
    shear is T = Q, |T| = 1667 <= C_t l = 1e4. Global x equilibrium needs the
    bottom friction mu_w P, exactly what the bottom contacts offer.
    """
    mu = 0.5
    r = limit_load(lever(), CN, CN, mu)
    assert r.F_LA == pytest.approx(CN * 0.5 / (LEVER_A - mu), rel=1e-7)
    assert r.top["forces"][0, 1] == pytest.approx(-mu * r.F_LA, rel=1e-6)
    assert r.bond_forces[0, :, 1].sum() == pytest.approx(-mu * r.F_LA, rel=1e-6)
    assert abs(r.bottom["forces"][:, 1].sum()) == pytest.approx(mu * r.F_LA, rel=1e-6)
    assert r.D_tension + r.D_shear == pytest.approx(r.F_LA, rel=1e-7)


def test_lever_shear_bound():
    """mu_w = 0.5, C_t = 0.1 C_n: now the bond's shear bound caps the friction.

    |Q| = |T| <= C_t l = 1000 < mu_w P, so Q = -1000 and the cut-off gives
    a P - C_t l = C_n s: F = (5000 + 1000) / 2 = 3000 N/m (mu_w F = 1500 > 1000,
    consistent). Both bounds are active: the mechanism opens A and slips.
    """
    ct = 0.1 * CN
    r = limit_load(lever(), CN, ct, 0.5)
    assert r.F_LA == pytest.approx((CN * 0.5 + ct * 1.0) / LEVER_A, rel=1e-7)
    assert abs(r.bond_forces[0, :, 1].sum()) == pytest.approx(ct * 1.0, rel=1e-7)
    assert r.at_shear[0].all() and r.at_tension[0, 0]
    assert r.D_shear > 0 and r.D_tension > 0
    assert r.D_tension + r.D_shear == pytest.approx(r.F_LA, rel=1e-7)


def test_rotation_picks_the_new_extreme_vertices():
    """The lever built tilted by 30 deg and turned back by theta = -30 deg is the
    lever again (F = C_n s / a); unrotated-and-tilted, its platens touch other
    vertices, and a 2 x 1 pair of squares turned by 45 deg touches each platen
    at one corner only."""
    r = limit_load(lever(30.0), CN, CN, 0.0, theta_deg=-30.0)
    assert r.F_LA == pytest.approx(CN * 0.5 / LEVER_A, rel=1e-6)
    assert r.top["points"][0] == pytest.approx([1 + LEVER_A, 2.0], abs=1e-12)
    pair = make_sample([[(0, 0), (1, 0), (1, 1), (0, 1)], [(1, 0), (2, 0), (2, 1), (1, 1)]],
                       [(0, 1)], [[(1, 0), (1, 1)]], diameter=2.0, center=(1.0, 0.5))
    (top, bottom), _, _ = platen_contacts(pair)
    assert top.size == 4 and bottom.size == 4           # flat faces: every corner touches
    (top, bottom), y0, y1 = platen_contacts(pair.rotated(45.0))
    assert top.size == 1 and bottom.size == 1
    assert y1 - y0 == pytest.approx(3 / math.sqrt(2))   # the 2 x 1 rectangle's corners
    assert limit_load(pair, CN, CN, 0.5, theta_deg=45.0).F_LA == pytest.approx(
        limit_load(pair.rotated(45.0), CN, CN, 0.5).F_LA, rel=1e-9)


def test_unbonded_block_on_the_platen_tips_or_wedges():
    """One unbonded cell (0,0) (1,0) (2,1) (0,0.5): bottom contacts at x = 0 and
    x = 1, the top platen at the apex (2, 1), overhanging the footprint.

    Moment about (1, 0): -(P + Q) - N_0 = 0, so N_0 = -(P + Q) >= 0 needs
    Q <= -P, i.e. mu_w >= 1 (= tan 45 deg, the slope from the apex to the
    corner). With mu_w = 0.5 the block tips at any load: F = 0. With
    mu_w = 1.5 the load passes straight to the corner along a friction-
    admissible line at any size: the LP is unbounded, a clean error.
    """
    block = make_sample([[(0, 0), (1, 0), (2, 1), (0, 0.5)]], diameter=2.0)
    r = limit_load(block, CN, CN, 0.5)
    assert r.status == "optimal"
    assert r.F_LA == pytest.approx(0.0, abs=1e-9 * CN)
    with pytest.raises(LimitAnalysisError, match="unbounded"):
        limit_load(block, CN, CN, 1.5)


def test_compression_column_is_unbounded():
    """Two unit squares side by side: flat faces on both platens carry any load
    in pure compression (no tension or shear needed): unbounded, a clean error
    that names the LP status."""
    pair = make_sample([[(0, 0), (1, 0), (1, 1), (0, 1)], [(1, 0), (2, 0), (2, 1), (1, 1)]],
                       [(0, 1)], [[(1, 0), (1, 1)]], diameter=2.0)
    with pytest.raises(LimitAnalysisError, match=r"unbounded \(.*\)"):
        limit_load(pair, CN, CN, 0.5)


def test_bad_arguments():
    with pytest.raises(ValueError, match="cn"):
        limit_load(lever(), 0.0, CN, 0.5)
    with pytest.raises(ValueError, match="mu_wall"):
        limit_load(lever(), CN, CN, -1.0)
    with pytest.raises(ValueError, match="platen_tol"):
        limit_load(lever(), CN, CN, 0.5, platen_tol=float("nan"))


# ==========================================================================
# the default 400-cell sample


@pytest.fixture(scope="module")
def sample400(default_sample):
    assert (default_sample.n_cells, default_sample.params["eta_target"]) == (400, 1.0)
    return default_sample


@pytest.fixture(scope="module")
def base400(sample400):
    return limit_load(sample400, CN, CN, 0.5)


# The properties of the limit load itself (homogeneity, monotonicity, the commands' plumbing) hold on any
# sample: a 100-cell one, whose LP takes a tenth of the default's (0.07 s against 0.6 s)
@pytest.fixture(scope="module")
def sample100():
    return generate_sample(eta=1.0, n_cells=100, seed=1)


@pytest.fixture(scope="module")
def base100(sample100):
    return limit_load(sample100, CN, CN, 0.5)


def _equilibrium_residual(r):
    """Force and moment residual of every cell, summed here cell by cell and
    bond by bond (independent of the vectorised assembly)."""
    smp = r.sample
    res = np.zeros((smp.n_cells, 3))
    c = smp.centroids

    def add(k, p, f):
        res[k, :2] += f
        res[k, 2] += (p[0] - c[k, 0]) * f[1] - (p[1] - c[k, 1]) * f[0]

    for b, (i, j) in enumerate(smp.bonds):
        n = r.bond_normals[b]
        t = np.array([-n[1], n[0]])
        for p in range(2):
            f = r.bond_forces[b, p, 0] * n + r.bond_forces[b, p, 1] * t
            add(j, smp.bond_ends[b, p], f)
            add(i, smp.bond_ends[b, p], -f)
    for side, sgn in (("top", -1.0), ("bottom", 1.0)):
        for k, p, (fn, ft) in zip(getattr(r, side)["cells"], getattr(r, side)["points"], getattr(r, side)["forces"]):
            add(k, p, np.array([ft, sgn * fn]))
    return res


def test_default_sample_finite_admissible_and_dual(base400):
    r = base400
    assert r.status == "optimal"
    assert math.isfinite(r.F_LA) and r.F_LA > 0
    assert 0.3 < r.sigma_LA_over_Cn < 3.0
    s = 0.5 * r.sample.bond_length[:, None]
    tol = 1e-7 * CN * r.sample.diameter
    assert np.all(r.bond_forces[..., 0] >= -CN * s - tol)
    assert np.all(np.abs(r.bond_forces[..., 1]) <= CN * s + tol)
    for side in (r.top, r.bottom):
        assert np.all(side["forces"][:, 0] >= -tol)
        assert np.all(np.abs(side["forces"][:, 1]) <= 0.5 * side["forces"][:, 0] + tol)
    assert np.abs(_equilibrium_residual(r)).max() < 1e-6 * r.F_LA
    assert r.bottom["forces"][:, 0].sum() == pytest.approx(r.F_LA, rel=1e-7)
    # strong duality: the platen's unit-speed work is the mechanism's dissipation
    assert r.D_tension + r.D_shear == pytest.approx(r.F_LA, rel=1e-6)
    assert np.all(r.bond_rates[..., 0] >= -1e-7)                  # bonds only open
    assert r.velocities.shape == (r.n_cells, 3)


def test_sample_scaling(sample100, base100):
    """Homogeneous in the cohesions: F(2 C_n, 2 C_t) = 2 F; non-decreasing in each."""
    f = base100.F_LA
    f2 = limit_load(sample100, 2 * CN, 2 * CN, 0.5).F_LA
    assert f2 == pytest.approx(2 * f, rel=1e-6)
    assert limit_load(sample100, 2 * CN, CN, 0.5).F_LA >= f * (1 - 1e-7)
    assert limit_load(sample100, CN, 2 * CN, 0.5).F_LA >= f * (1 - 1e-7)
    assert limit_load(sample100, 3 * CN, 3 * CN, 0.5).F_LA >= f2


def test_bond_friction_hull_is_stronger(sample100, base100):
    """mu_bond widens every point's admissible set, so F can only grow."""
    r = limit_load(sample100, CN, CN, 0.5, mu_bond=0.5)
    assert r.F_LA >= base100.F_LA
    assert r.D_tension + r.D_shear == pytest.approx(r.F_LA, rel=1e-6)


def test_limit_map(sample100, base100):
    df = limit_map([1.0], [0.0, 90.0], samples={1.0: sample100})
    assert list(df.columns[:5]) == ["eta", "theta", "F_LA", "sigma_LA_over_Cn", "time_s"]
    assert len(df) == 2 and (df["F_LA"] > 0).all() and (df["status"] == "optimal").all()
    assert df["F_LA"].iloc[0] == pytest.approx(base100.F_LA, rel=1e-9)
    # generated as a case makes its sample: eta = 1 with n_cells cells, eta > 1 with the same total bond length
    small = limit_map([1.0, 2.0], [30.0], n_cells=30, seed=2)
    assert small["n_cells"].tolist() == [30, generate_sample(eta=2.0, n_ref_cells=30, seed=2).n_cells]
    assert small["n_cells"].iloc[1] < 30
    assert small["F_LA"].iloc[0] == pytest.approx(
        limit_load(generate_sample(eta=1.0, n_cells=30, seed=2), CN, CN, 0.5, theta_deg=30.0).F_LA, rel=1e-9)
    with pytest.raises(ConfigError, match="loading.theta"):       # the case schema checks its inputs
        limit_map([1.0], [120.0], n_cells=30, seed=2)


# ==========================================================================
# the command


def test_cli_json_png_and_sample_file(tmp_path, sample100, base100):
    path = tmp_path / "s.h5"
    save_sample(sample100, path)
    png = tmp_path / "mech.png"
    res = CliRunner().invoke(limit, ["--sample", str(path), "--theta", "30", "--json", "--png", str(png)])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output.strip().splitlines()[-1])
    assert {"F_LA", "sigma_LA_over_Cn", "n_cells", "n_bonds", "time_s", "status"} <= set(d)
    assert d["n_cells"] == 100 and d["status"] == "optimal"
    assert d["F_LA"] == pytest.approx(limit_load(sample100, CN, CN, 0.5, theta_deg=30).F_LA, rel=1e-9)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # --set goes through the case schema
    res2 = CliRunner().invoke(limit, ["--sample", str(path), "--set", "material.cn=2e4",
                                      "--set", "material.ct=2e4", "--json"])
    assert res2.exit_code == 0, res2.output
    d2 = json.loads(res2.output.strip().splitlines()[-1])
    assert d2["F_LA"] == pytest.approx(2 * base100.F_LA, rel=1e-6)


def test_limit_load_for_is_limit_load_of_the_case_at_its_theta(sample100):
    from rockcd.core.config import CaseConfig
    from rockcd.core.limit import limit_load_for

    for theta in (0.0, 30.0):
        cfg = CaseConfig.from_dict({"material": {"cn": CN, "ct": CN, "mu_wall": 0.5}, "loading": {"theta": theta}})
        r = limit_load_for(sample100, cfg)
        ref = limit_load(sample100, CN, CN, 0.5, theta_deg=theta)
        assert r.F_LA == ref.F_LA and r.theta_deg == ref.theta_deg == theta
        assert np.array_equal(r.sample.vertices, ref.sample.vertices)


def test_cli_generated_text():
    res = CliRunner().invoke(limit, ["--eta", "1", "--seed", "3", "--cells", "40"])
    assert res.exit_code == 0, res.output
    assert "F_LA" in res.output and "sigma_LA / C_n" in res.output


@pytest.mark.parametrize("content", [b"", b"not an hdf5 file"])
def test_cli_bad_sample_file(tmp_path, content):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(content)
    res = CliRunner().invoke(limit, ["--sample", str(bad)])
    assert res.exit_code != 0
    assert "Traceback" not in res.output and "Error" in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)


def test_cli_bad_setting():
    res = CliRunner().invoke(limit, ["--cells", "40", "--set", "material.mu_wall=-1"])
    assert res.exit_code != 0 and "mu_wall" in res.output
