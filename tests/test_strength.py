"""The two strengths of a run (docs/run.md, "Two strengths"): the offset rule for the yield
strength on curves solved by hand, and the yield load of a contact-dynamics run against the
limit-analysis loads of the same sample."""

import math

import numpy as np
import pytest

from rockcd.core.config import load_case
from rockcd.core.limit import limit_load
from rockcd.core.measure import yield_point
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.settings import ALERT_FRACTION


def _read(u, f, off):
    hit = yield_point(u, f, off)
    assert hit is not None
    k, F_y = hit
    return F_y, float(u[k])


def test_elastic_perfectly_plastic_curve_yields_at_its_plateau():
    # F = K u up to F0, then flat: the offset line K (u - u_off) meets the plateau at u = F0/K + u_off
    K, F0, off = 4e6, 2e4, 1e-3
    u = np.linspace(0.0, 0.02, 20001)
    f = np.minimum(K * u, F0)
    F_y, u_y = _read(u, f, off)
    assert F_y == pytest.approx(F0, rel=1e-3)
    assert u_y == pytest.approx(F0 / K + off, abs=1e-5)   # within ten rows of the 1 µm grid


def test_linear_hardening_curve_yields_where_the_offset_line_crosses_it():
    # F = K u up to F0 at u0 = F0/K, then F0 + H (u - u0): hand-solved crossing with K (u - u_off)
    K, H, F0, off = 2e6, 2e5, 1e4, 2e-3
    u0 = F0 / K
    u = np.linspace(0.0, 0.02, 20001)
    f = np.where(u < u0, K * u, F0 + H * (u - u0))
    u_star = (K * off + F0 - H * u0) / (K - H)
    F_y, u_y = _read(u, f, off)
    assert u_y == pytest.approx(u_star, abs=1e-5)
    assert F_y == pytest.approx(K * (u_star - off), rel=2e-3)


def test_rigid_plastic_curve_yields_one_offset_along_its_hardening_line():
    # rigid cells: the load jumps to F0 at once, then hardens by H per metre of travel;
    # the window over [u_off/2, 3 u_off/2] of a straight line is its value at u_off
    F0, H, off = 1.8e4, 1e5, 1e-3
    u = np.linspace(0.0, 0.03, 3001)
    f = F0 + H * u
    f[0] = 0.0
    F_y, u_y = _read(u, f, off)
    assert u_y == pytest.approx(off, abs=2e-5)
    assert F_y == pytest.approx(F0 + H * off, rel=1e-3)


def test_strong_hardening_after_first_flow_does_not_move_the_yield_point():
    # rigid first flow at F0, then the load quadruples by the end of the curve (a flattening disc):
    # the loading line is fixed by the first offset of travel, so the yield point stays at u_off
    F0, off = 1.8e4, 3e-3
    u = np.linspace(0.0, 0.04, 40001)
    for H in (1e5, 1e6, 2e6):
        f = F0 + H * u
        f[0] = 0.0
        F_y, u_y = _read(u, f, off)
        assert u_y == pytest.approx(off, abs=3e-6), H
        assert F_y == pytest.approx(F0 + H * off, rel=1e-3), H


def test_the_rule_does_not_depend_on_sampling_density_or_zero_mean_jitter():
    F0, H, off = 1.8e4, 1e5, 1e-3
    rng = np.random.default_rng(3)
    ref = F0 + H * off
    for n in (301, 3001, 30001):
        u = np.linspace(0.0, 0.03, n)
        f = F0 + H * u + 0.03 * F0 * rng.standard_normal(n) * (n > 301)
        f[0] = 0.0
        F_y, _ = _read(u, f, off)
        assert F_y == pytest.approx(ref, rel=0.01), n


def test_collapse_before_the_offset_gives_no_yield_and_bad_offsets_are_refused():
    u = np.linspace(0.0, 0.01, 101)
    f = np.full_like(u, 1e4)
    assert yield_point(u, f, 5e-3, upto=20) is None          # cut off at u = 2 mm < u_off


def test_the_yield_load_is_not_averaged_with_rows_after_the_collapse():
    # plastic at 1e4 N/m from the origin, then a collapse to 0 at row 40 (u = 4 mm): with
    # u_off = 3 mm the rule yields at the first row past 3 mm (row 31), whose 3 mm wide
    # averaging window reaches rows 40-46; read up to row 39 its mean must stay 1e4
    u = np.linspace(0.0, 0.01, 101)
    f = np.where(np.arange(101) < 40, 1e4, 0.0)
    k, F_y = yield_point(u, f, 3e-3, upto=39)
    assert k == 31 and F_y == pytest.approx(1e4, rel=1e-12)
    # without the cut-off the window (1.6, 4.6] mm takes in the collapse: 23 of its 30 rows carry the load
    k2, F2 = yield_point(u, f, 3e-3)
    assert k2 == 31 and F2 == pytest.approx(1e4 * 23 / 30, rel=1e-12)
    for bad in (0.0, -1e-3, math.nan):
        with pytest.raises(ValueError, match="yield offset"):
            yield_point(u, f, bad)


def test_first_flow_of_a_run_lies_between_the_limit_loads_of_its_contact_sets():
    # mu_wall = 0: every dissipative law is associated, so the converged CD flow load is the
    # rigid-plastic collapse load of the platen contacts it has; that set holds the single
    # extreme vertex of each platen and lies within the alert distance (plus the travel to
    # the yield point) of the platens: F_LA(point) <= F_y <= F_LA(alert set).
    cfg = load_case(None, ["sample.n_cells=40", "sample.exact_cells=true", "material.mu_wall=0",
                           "output.progress=false"])
    s = run_case(cfg, progress=False).summary
    sample = load_or_generate_sample(cfg)
    cell = math.sqrt(math.pi * 0.25 * cfg.sample.diameter ** 2 / s["n_cells"])
    low = limit_load(sample, cfg.material.cn, cfg.material.ct, 0.0, platen_tol=1e-6 * cfg.sample.diameter).F_LA
    high = limit_load(sample, cfg.material.cn, cfg.material.ct, 0.0,
                      platen_tol=ALERT_FRACTION * cell + s["disp_y"]).F_LA
    assert low > 0 and high > low
    assert 0.99 * low <= s["F_y"] <= 1.01 * high
    # and the two strengths are ordered as their definitions say
    assert s["F_y"] <= s["F_c"] and s["disp_y"] < s["disp_c"] and s["t_y"] < s["t_c"]
    assert s["Z_y"] >= s["Z_star"]
